#include "oakink/core/files.hpp"

#include <cerrno>
#include <cstdio>
#include <cstring>
#include <filesystem>
#include <fstream>

#include "oakink/core/errors.hpp"

namespace oakink {

std::string read_file(const std::string& path, const std::string& what, std::uint64_t max_bytes) {
  namespace fs = std::filesystem;
  std::error_code ec;
  const fs::file_status st = fs::status(path, ec);
  if (ec && ec != std::errc::no_such_file_or_directory && ec != std::errc::not_a_directory)
    throw IOError("cannot access " + what + " '" + path + "': " + ec.message());
  if (ec || !fs::exists(st)) throw IOError(what + " '" + path + "' does not exist");
  if (fs::is_directory(st)) throw IOError(what + " '" + path + "' is a directory, not a file");
  if (!fs::is_regular_file(st) && !fs::is_fifo(st) && !fs::is_character_file(st))
    throw IOError(what + " '" + path + "' is not a regular file");
  if (fs::is_regular_file(st)) {
    const auto size = fs::file_size(path, ec);
    if (!ec && size > max_bytes)
      throw IOError(what + " '" + path + "' is " + std::to_string(size) + " bytes, more than the " +
                    std::to_string(max_bytes) + " this reader takes");
  }
  std::FILE* f = std::fopen(path.c_str(), "rb");
  if (!f) throw IOError("cannot open " + what + " '" + path + "': " + std::strerror(errno));
  std::string bytes;
  char buf[1 << 16];
  std::size_t n;
  while ((n = std::fread(buf, 1, sizeof buf, f)) > 0) {
    bytes.append(buf, n);
    if (bytes.size() > max_bytes) {
      std::fclose(f);
      throw IOError(what + " '" + path + "' is larger than the " + std::to_string(max_bytes) + " bytes this reader takes");
    }
  }
  const bool failed = std::ferror(f) != 0;
  std::fclose(f);
  if (failed) throw IOError("error while reading " + what + " '" + path + "'");
  return bytes;
}

void write_file_atomic(const std::string& path, std::string_view bytes) {
  const std::string tmp = path + ".tmp";
  std::error_code ec;
  {
    std::ofstream out(tmp, std::ios::binary | std::ios::trunc);
    if (!out) throw IOError(tmp + ": cannot open the file for writing");
    out.write(bytes.data(), std::streamsize(bytes.size()));
    out.close();
    if (!out) {
      std::filesystem::remove(tmp, ec);
      throw IOError(tmp + ": write error (disk full?)");
    }
  }
  std::filesystem::rename(tmp, path, ec);
  if (ec) {
    std::error_code ignored;
    std::filesystem::remove(tmp, ignored);
    throw IOError(path + ": cannot rename " + tmp + " into place: " + ec.message());
  }
}

}  // namespace oakink
