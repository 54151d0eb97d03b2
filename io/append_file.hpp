#pragma once
// A file that grows by appends and is made durable at checkpoints: what a streaming map writes
// map.csv and timings.csv with. Data reaches the kernel when the buffer fills or at sync();
// sync() also fsyncs, so a power loss keeps everything up to the last sync.
#include <cstdint>
#include <string>

namespace stiffmap::io {

class AppendFile {
 public:
  // Opens `path` for appending: created or emptied (keep = 0), or cut to its first `keep`
  // bytes (a resumed map). Throws std::runtime_error naming the path and the cause.
  AppendFile(const std::string& path, bool truncate, std::uint64_t keep = 0);
  ~AppendFile();
  AppendFile(const AppendFile&) = delete;
  AppendFile& operator=(const AppendFile&) = delete;

  void append(const std::string& text);
  void sync();  // write the buffer, then fsync
  std::uint64_t size() const { return size_; }

 private:
  void write_buffer();

  std::string path_;
  int fd_ = -1;
  std::string buffer_;
  std::uint64_t size_ = 0;
};

}  // namespace stiffmap::io
