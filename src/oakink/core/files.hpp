#pragma once
// Reading whole files with one set of clear errors, and writing them so that a reader (or a
// run killed half-way) never sees half of one.
#include <cstdint>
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

// Writes `bytes` to path.tmp, then renames it onto `path` (atomic on one file system). Throws
// IOError naming the file (cannot open, write error such as a full disk, cannot rename); the
// .tmp file is removed when the write fails.
void write_file_atomic(const std::string& path, std::string_view bytes);

}  // namespace oakink
