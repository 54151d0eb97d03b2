#pragma once
// A CSV file read line by line through a fixed buffer, so that a map of millions of rows is
// checked and summarized in bounded memory. Each line comes with its number and the byte offset
// just past it, which is where a resumed map truncates and continues.
#include <cstdint>
#include <cstdio>
#include <string>
#include <vector>

namespace stiffmap::io {

class CsvReader {
 public:
  // Throws ReadError naming the file when it cannot be opened.
  explicit CsvReader(const std::string& path);
  ~CsvReader();
  CsvReader(const CsvReader&) = delete;
  CsvReader& operator=(const CsvReader&) = delete;

  // The next line split at commas; false at the end of the file. A last line without its
  // newline is returned with terminated() false (a torn write).
  bool next(std::vector<std::string>& cells);
  std::size_t line() const { return line_; }       // 1-based number of the line last read
  std::uint64_t end() const { return end_; }       // byte offset just past it (and its newline)
  bool terminated() const { return terminated_; }  // it ended with '\n'
  const std::string& text() const { return text_; }
  const std::string& path() const { return path_; }

 private:
  bool fill();

  std::string path_;
  std::FILE* file_ = nullptr;
  std::vector<char> buffer_;
  std::size_t begin_ = 0, size_ = 0;
  bool eof_ = false;
  std::string text_;
  std::size_t line_ = 0;
  std::uint64_t end_ = 0;
  bool terminated_ = true;
};

}  // namespace stiffmap::io
