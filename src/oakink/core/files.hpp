#pragma once
// Reading whole files with one set of clear errors, and writing them so that a reader (or a
// run killed half-way) never sees half of one.
#include <cstdint>
#include <span>
#include <string>
#include <string_view>

namespace oakink {

// The whole file. `what` names it in messages ("mesh file", "sidecar", ...). Throws IOError
// naming the file when it does not exist, is a directory (or another non-file), cannot be
// opened or read, or is larger than max_bytes (default 16 GiB): every reader of outside
// input goes through here, so none answers a directory with std::bad_alloc or a raw stream
// error.
std::string read_file(const std::string& path, const std::string& what = "file",
                      std::uint64_t max_bytes = std::uint64_t(1) << 34);

// A regular file mapped read-only into memory (POSIX mmap), for large inputs read in place
// (an .npz of predictions: no copy, no allocation of its size). The same checks and messages
// as read_file. An empty file maps to an empty span.
class MappedFile {
 public:
  explicit MappedFile(const std::string& path, const std::string& what = "file");
  ~MappedFile();
  MappedFile(const MappedFile&) = delete;
  MappedFile& operator=(const MappedFile&) = delete;
  std::span<const std::uint8_t> bytes() const { return {data_, size_}; }

 private:
  const std::uint8_t* data_ = nullptr;
  std::size_t size_ = 0;
};

// Writes `bytes` to path.tmp, then renames it onto `path` (atomic on one file system). Throws
// IOError naming the file (cannot open, write error such as a full disk, cannot rename); the
// .tmp file is removed when the write fails.
void write_file_atomic(const std::string& path, std::string_view bytes);

}  // namespace oakink
