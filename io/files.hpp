#pragma once
#include <cstdint>
#include <stdexcept>
#include <string>

namespace stiffmap::io {

// Writes `content` to `path` whole or not at all: a temporary file in the same folder,
// flushed, then renamed over `path`; with `durable`, the file and the folder are synced to disk
// (fsync) before it returns. Throws std::runtime_error naming the path.
void write_file_atomically(const std::string& path, const std::string& content,
                           bool durable = true);

// Why a file cannot be read, as a phrase after its name: "is a folder", "no such file",
// "cannot read it: Input/output error", …
struct FileError : std::runtime_error {
  using std::runtime_error::runtime_error;
};

// Opens `path` for reading if it is a regular file, and returns the descriptor. A folder, FIFO
// (without blocking on it), socket or device, a missing or unopenable file throws FileError.
int open_regular_file(const std::string& path);
// The whole regular file at `path` (opened as above); more than `max_bytes`, or a read error
// after open (/proc/self/mem), throws FileError.
std::string read_regular_file(const std::string& path, std::uint64_t max_bytes);

// read_regular_file with a cap of kMaxReadBytes; throws std::runtime_error "PATH: cause".
inline constexpr std::uint64_t kMaxReadBytes = 256u << 20;
std::string read_file(const std::string& path);

// The output folder of a job, created if missing. Throws std::invalid_argument naming the
// option, the path and the reason (empty, a file, not creatable, not writable).
// That a file can be created at `path` (its folder exists and takes a new file), tried with a
// file of no name (O_TMPFILE) where the file system allows, else one created and removed. Throws
// std::invalid_argument naming the option, the path and the cause.
void check_file_creatable(const std::string& path, const std::string& option);

// A file a job appends to or replaces in its folder must be a regular file or absent: a FIFO
// would block the job, a folder fail it after the folder was changed. Throws
// std::invalid_argument naming the option, the file and the fix.
void check_regular_or_absent(const std::string& path, const std::string& option = "--out");

void make_output_dir(const std::string& path, const std::string& option = "--out");

}  // namespace stiffmap::io
