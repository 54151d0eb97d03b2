#include "io/files.hpp"

#include <fcntl.h>
#include <unistd.h>

#include <cerrno>
#include <cstdio>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <stdexcept>

namespace stiffmap::io {

void write_file_atomically(const std::string& path, const std::string& content, bool durable) {
  namespace fs = std::filesystem;
  const fs::path target(path);
  std::string name = ".";
  name += target.filename().string();
  name += ".tmp.";
  name += std::to_string(::getpid());
  const fs::path tmp = target.parent_path() / name;
  {
    std::FILE* f = std::fopen(tmp.c_str(), "wb");
    if (!f) throw std::runtime_error("cannot write " + tmp.string() + ": " + std::strerror(errno));
    const bool ok = std::fwrite(content.data(), 1, content.size(), f) == content.size() &&
                    std::fflush(f) == 0 && (!durable || ::fsync(::fileno(f)) == 0);
    std::fclose(f);
    if (!ok) {
      fs::remove(tmp);
      throw std::runtime_error("cannot write " + tmp.string() + ": " + std::strerror(errno));
    }
  }
  std::error_code ec;
  fs::rename(tmp, target, ec);
  if (ec) {
    fs::remove(tmp);
    throw std::runtime_error("cannot rename " + tmp.string() + " to " + path + ": " + ec.message());
  }
  if (!durable) return;
  // The rename itself is durable only once the folder is synced.
  const std::string folder = target.has_parent_path() ? target.parent_path().string() : ".";
  const int d = ::open(folder.c_str(), O_RDONLY | O_DIRECTORY | O_CLOEXEC);
  if (d >= 0) {
    ::fsync(d);
    ::close(d);
  }
}

void make_output_dir(const std::string& path, const std::string& option) {
  namespace fs = std::filesystem;
  const std::string what = option + " \"" + path + "\": ";
  if (path.empty()) throw std::invalid_argument(what + "no folder named; give one, e.g. results");
  std::error_code ec;
  if (fs::exists(path, ec) && !fs::is_directory(path, ec))
    throw std::invalid_argument(what + "is a file, not a folder; choose another " + option);
  fs::create_directories(path, ec);
  if (ec)
    throw std::invalid_argument(what + "cannot create the folder: " + ec.message() +
                                "; choose another " + option);
  if (::access(path.c_str(), W_OK | X_OK) != 0)
    throw std::invalid_argument(what + "cannot write into the folder: " + std::strerror(errno));
}

std::string read_file(const std::string& path) {
  std::ifstream in(path, std::ios::binary);
  if (!in) throw std::runtime_error("cannot read " + path);
  // One read into a string of the file's size: streaming a 7 MB map.csv through an ostringstream
  // grows and copies its buffer a dozen times (~6 % of `stiffmap render`).
  std::string text;
  in.seekg(0, std::ios::end);
  const std::streamoff size = in.tellg();
  in.seekg(0, std::ios::beg);
  if (size > 0) {
    text.resize(static_cast<std::size_t>(size));
    in.read(text.data(), size);
    text.resize(static_cast<std::size_t>(in.gcount()));
  }
  // Anything appended since tellg (or a stream without a size) is read as well.
  in.clear();
  char buf[4096];
  while (in.read(buf, sizeof buf) || in.gcount() > 0)
    text.append(buf, static_cast<std::size_t>(in.gcount()));
  return text;
}

}  // namespace stiffmap::io
