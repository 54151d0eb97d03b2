#pragma once
#include <string>

namespace stiffmap::io {

// Writes `content` to `path` whole or not at all: a temporary file in the same folder,
// flushed, then renamed over `path`; with `durable`, the file and the folder are synced to disk
// (fsync) before it returns. Throws std::runtime_error naming the path.
void write_file_atomically(const std::string& path, const std::string& content,
                           bool durable = true);

std::string read_file(const std::string& path);

// The output folder of a job, created if missing. Throws std::invalid_argument naming the
// option, the path and the reason (empty, a file, not creatable, not writable).
void make_output_dir(const std::string& path, const std::string& option = "--out");

}  // namespace stiffmap::io
