#pragma once
#include <string>

namespace stiffmap::io {

// Writes `content` to `path` whole or not at all: a temporary file in the same folder,
// flushed, then renamed over `path`. Throws std::runtime_error naming the path.
void write_file_atomically(const std::string& path, const std::string& content);

std::string read_file(const std::string& path);

}  // namespace stiffmap::io
