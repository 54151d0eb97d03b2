#include "io/files.hpp"

#include <fcntl.h>
#include <sys/stat.h>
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

void check_file_creatable(const std::string& path, const std::string& option) {
  namespace fs = std::filesystem;
  const fs::path target(path);
  const std::string folder = target.has_parent_path() ? target.parent_path().string() : ".";
  const std::string what = option + " " + path + ": ";
  std::error_code ec;
  if (!fs::is_directory(folder, ec))
    throw std::invalid_argument(what + "the folder " + folder +
                                " does not exist (create it first)");
  int fd = ::open(folder.c_str(), O_TMPFILE | O_WRONLY | O_CLOEXEC, 0600);
  if (fd < 0 && (errno == EOPNOTSUPP || errno == EISDIR || errno == EINVAL)) {
    std::string name = ".";
    name += target.filename().string();
    name += ".probe.";
    name += std::to_string(::getpid());
    const fs::path probe = fs::path(folder) / name;
    fd = ::open(probe.c_str(), O_WRONLY | O_CREAT | O_EXCL | O_CLOEXEC, 0600);
    if (fd >= 0) ::unlink(probe.c_str());
  }
  if (fd < 0)
    throw std::invalid_argument(what + "cannot create a file in " + folder + ": " +
                                std::strerror(errno) + "; choose another " + option);
  ::close(fd);
}

void check_regular_or_absent(const std::string& path, const std::string& option) {
  struct stat st {};
  if (::stat(path.c_str(), &st) != 0 || S_ISREG(st.st_mode)) return;
  throw std::invalid_argument(
      option + ": " + path + " " +
      (S_ISDIR(st.st_mode) ? "is a folder" : "is not a regular file (a FIFO, socket or device)") +
      "; remove it or choose another " + option);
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

int open_regular_file(const std::string& path) {
  struct stat st {};
  // Looked at before opening, so that a device is never opened; checked again on the descriptor.
  if (::stat(path.c_str(), &st) != 0) {
    if (errno == ENOENT || errno == ENOTDIR) throw FileError("no such file");
    throw FileError(std::string("cannot look at it: ") + std::strerror(errno));
  }
  const auto check = [](const struct stat& s) {
    if (S_ISDIR(s.st_mode)) throw FileError("is a folder");
    if (!S_ISREG(s.st_mode)) throw FileError("is not a regular file (a FIFO, socket or device)");
  };
  check(st);
  const int fd = ::open(path.c_str(), O_RDONLY | O_NONBLOCK | O_NOCTTY | O_CLOEXEC);
  if (fd < 0) {
    if (errno == ENXIO) throw FileError("is not a regular file (a FIFO, socket or device)");
    throw FileError(std::string("cannot open it: ") + std::strerror(errno));
  }
  try {
    if (::fstat(fd, &st) != 0)
      throw FileError(std::string("cannot look at it: ") + std::strerror(errno));
    check(st);
    const int flags = ::fcntl(fd, F_GETFL);
    if (flags < 0 || ::fcntl(fd, F_SETFL, flags & ~O_NONBLOCK) != 0)
      throw FileError(std::string("cannot open it: ") + std::strerror(errno));
  } catch (...) {
    ::close(fd);
    throw;
  }
  return fd;
}

std::string read_regular_file(const std::string& path, std::uint64_t max_bytes) {
  const int fd = open_regular_file(path);
  struct stat st {};
  std::string text;
  // One read into a string of the file's size when it has one (a 7 MB map.csv through a growing
  // buffer is copied a dozen times); /proc files say 0 and are read on to their end.
  if (::fstat(fd, &st) == 0 && st.st_size > 0 &&
      static_cast<std::uint64_t>(st.st_size) <= max_bytes)
    text.reserve(static_cast<std::size_t>(st.st_size));
  char buf[65536];
  for (;;) {
    const ssize_t n = ::read(fd, buf, sizeof buf);
    if (n < 0 && errno == EINTR) continue;
    if (n < 0) {
      const int err = errno;
      ::close(fd);
      throw FileError(std::string("cannot read it: ") + std::strerror(err));
    }
    if (n == 0) break;
    if (text.size() + static_cast<std::size_t>(n) > max_bytes) {
      ::close(fd);
      throw FileError("is larger than " + std::to_string(max_bytes >> 20) + " MiB");
    }
    text.append(buf, static_cast<std::size_t>(n));
  }
  ::close(fd);
  return text;
}

std::string read_file(const std::string& path) {
  try {
    return read_regular_file(path, kMaxReadBytes);
  } catch (const FileError& e) {
    throw std::runtime_error(path + ": " + e.what());
  }
}

}  // namespace stiffmap::io
