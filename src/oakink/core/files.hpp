#pragma once
// Writing whole files so that a reader (or a run killed half-way) never sees half of one.
#include <string>
#include <string_view>

namespace oakink {

// Writes `bytes` to path.tmp, then renames it onto `path` (atomic on one file system). Throws
// IOError naming the file (cannot open, write error such as a full disk, cannot rename); the
// .tmp file is removed when the write fails.
void write_file_atomic(const std::string& path, std::string_view bytes);

}  // namespace oakink
