#include "io/append_file.hpp"

#include <fcntl.h>
#include <sys/stat.h>
#include <unistd.h>

#include <cerrno>
#include <cstring>
#include <stdexcept>

namespace stiffmap::io {
namespace {
constexpr std::size_t kBuffer = 1 << 20;
}

AppendFile::AppendFile(const std::string& path, bool truncate, std::uint64_t keep) : path_(path) {
  // Non-blocking until it is known to be a regular file: opening a FIFO would wait for a reader.
  fd_ = ::open(path.c_str(), O_WRONLY | O_CREAT | O_CLOEXEC | O_NONBLOCK | O_NOCTTY, 0644);
  if (fd_ < 0) throw std::runtime_error("cannot write " + path + ": " + std::strerror(errno));
  struct stat st {};
  const int flags = ::fcntl(fd_, F_GETFL);
  if (::fstat(fd_, &st) != 0 || !S_ISREG(st.st_mode) || flags < 0 ||
      ::fcntl(fd_, F_SETFL, flags & ~O_NONBLOCK) != 0 || (truncate && ::ftruncate(fd_, 0) != 0)) {
    const std::string cause = S_ISREG(st.st_mode) ? std::strerror(errno)
                                                  : "not a regular file (a FIFO, socket or device)";
    ::close(fd_);
    throw std::runtime_error("cannot write " + path + ": " + cause);
  }
  if (!truncate) {
    if (::ftruncate(fd_, static_cast<off_t>(keep)) != 0 ||
        ::lseek(fd_, static_cast<off_t>(keep), SEEK_SET) < 0) {
      const std::string cause = std::strerror(errno);
      ::close(fd_);
      throw std::runtime_error("cannot cut " + path + " to " + std::to_string(keep) +
                               " bytes: " + cause);
    }
    size_ = keep;
  }
  buffer_.reserve(kBuffer);
}

AppendFile::~AppendFile() {
  try {
    write_buffer();
  } catch (...) {
  }
  if (fd_ >= 0) ::close(fd_);
}

void AppendFile::write_buffer() {
  std::size_t done = 0;
  while (done < buffer_.size()) {
    const ssize_t n = ::write(fd_, buffer_.data() + done, buffer_.size() - done);
    if (n < 0) {
      if (errno == EINTR) continue;
      throw std::runtime_error("cannot write " + path_ + ": " + std::strerror(errno));
    }
    done += static_cast<std::size_t>(n);
  }
  buffer_.clear();
}

void AppendFile::append(const std::string& text) {
  buffer_ += text;
  size_ += text.size();
  if (buffer_.size() >= kBuffer) write_buffer();
}

void AppendFile::sync() {
  write_buffer();
  if (::fsync(fd_) != 0)
    throw std::runtime_error("cannot sync " + path_ + ": " + std::strerror(errno));
}

}  // namespace stiffmap::io
