#include "io/csv_reader.hpp"

#include <unistd.h>

#include <cerrno>
#include <cstring>

#include "io/columns.hpp"
#include "io/files.hpp"

namespace stiffmap::io {

CsvReader::CsvReader(const std::string& path) : path_(path), buffer_(1 << 20) {
  int fd = -1;
  try {
    fd = open_regular_file(path);
  } catch (const FileError& e) {
    throw ReadError(path + ": " + e.what());
  }
  file_ = ::fdopen(fd, "rb");
  if (!file_) {
    const int err = errno;
    ::close(fd);
    throw ReadError("cannot read " + path + ": " + std::strerror(err));
  }
}

CsvReader::~CsvReader() {
  if (file_) std::fclose(file_);
}

bool CsvReader::fill() {
  if (eof_) return false;
  if (begin_ > 0) {
    std::memmove(buffer_.data(), buffer_.data() + begin_, size_ - begin_);
    size_ -= begin_;
    begin_ = 0;
  }
  if (size_ == buffer_.size()) buffer_.resize(buffer_.size() * 2);  // a line longer than 1 MB
  const std::size_t n = std::fread(buffer_.data() + size_, 1, buffer_.size() - size_, file_);
  if (n == 0) {
    if (std::ferror(file_)) throw ReadError("cannot read " + path_ + ": " + std::strerror(errno));
    eof_ = true;
    return false;
  }
  size_ += n;
  return true;
}

bool CsvReader::next(std::vector<std::string>& cells) {
  const void* nl = nullptr;
  std::size_t scanned = 0;  // bytes after begin_ known to hold no newline
  while (!(nl = std::memchr(buffer_.data() + begin_ + scanned, '\n', size_ - begin_ - scanned))) {
    scanned = size_ - begin_;
    if (!fill()) break;
  }
  if (!nl && size_ == begin_) return false;
  const char* a = buffer_.data() + begin_;
  const std::size_t len =
      nl ? static_cast<std::size_t>(static_cast<const char*>(nl) - a) : size_ - begin_;
  terminated_ = nl != nullptr;
  text_.assign(a, len);
  begin_ += len + (terminated_ ? 1 : 0);
  end_ += len + (terminated_ ? 1 : 0);
  ++line_;
  std::size_t n = 0;  // cells reused line after line: no allocation once they have grown
  for (std::size_t c = 0;; ++n) {
    const std::size_t b = text_.find(',', c);
    const std::size_t w = b == std::string::npos ? std::string::npos : b - c;
    if (n < cells.size())
      cells[n].assign(text_, c, w);
    else
      cells.emplace_back(text_, c, w);
    if (b == std::string::npos) break;
    c = b + 1;
  }
  cells.resize(n + 1);
  return true;
}

}  // namespace stiffmap::io
