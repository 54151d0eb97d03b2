#pragma once
// Results as bytes, for the ranks of an MPI run (jobs/ranks.hpp): sizes as 64-bit words, doubles
// as their bits, so that a number arrives exactly as it left.
#include <cstddef>
#include <cstdint>
#include <cstring>
#include <stdexcept>
#include <string>

namespace stiffmap::io {

class ByteWriter {
 public:
  void u64(std::uint64_t v) { raw(&v, sizeof v); }
  void f64(double v) { raw(&v, sizeof v); }
  void text(const std::string& s) {
    u64(s.size());
    bytes_ += s;
  }
  // An empty vector's data() may be null, which memcpy and append must not see.
  void raw(const void* p, std::size_t n) {
    if (n > 0) bytes_.append(static_cast<const char*>(p), n);
  }
  std::string& bytes() { return bytes_; }

 private:
  std::string bytes_;
};

class ByteReader {
 public:
  explicit ByteReader(const std::string& bytes) : bytes_(bytes) {}
  std::uint64_t u64() {
    std::uint64_t v;
    raw(&v, sizeof v);
    return v;
  }
  double f64() {
    double v;
    raw(&v, sizeof v);
    return v;
  }
  std::string text() {
    const std::uint64_t n = u64();
    need(n);
    std::string s = bytes_.substr(at_, n);
    at_ += n;
    return s;
  }
  void raw(void* p, std::size_t n) {
    need(n);
    if (n == 0) return;
    std::memcpy(p, bytes_.data() + at_, n);
    at_ += n;
  }

 private:
  void need(std::size_t n) const {
    if (n > bytes_.size() - at_)
      throw std::runtime_error("a message from another rank is cut short (" +
                               std::to_string(bytes_.size()) + " bytes)");
  }
  const std::string& bytes_;
  std::size_t at_ = 0;
};

}  // namespace stiffmap::io
