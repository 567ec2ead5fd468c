#include "oakink/core/files.hpp"

#include <fcntl.h>
#include <sys/mman.h>
#include <sys/stat.h>
#include <unistd.h>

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
  std::uintmax_t size = 0;
  if (fs::is_regular_file(st)) {
    size = fs::file_size(path, ec);
    if (ec) size = 0;
    if (size > max_bytes)
      throw IOError(what + " '" + path + "' is " + std::to_string(size) + " bytes, more than the " +
                    std::to_string(max_bytes) + " this reader takes");
  }
  std::FILE* f = std::fopen(path.c_str(), "rb");
  if (!f) throw IOError("cannot open " + what + " '" + path + "': " + std::strerror(errno));
  std::string bytes;
  bytes.reserve(std::size_t(size));  // one allocation, no copies as it grows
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

MappedFile::MappedFile(const std::string& path, const std::string& what) {
  namespace fs = std::filesystem;
  std::error_code ec;
  const fs::file_status st = fs::status(path, ec);
  if (ec || !fs::exists(st)) throw IOError(what + " '" + path + "' does not exist");
  if (fs::is_directory(st)) throw IOError(what + " '" + path + "' is a directory, not a file");
  if (!fs::is_regular_file(st)) throw IOError(what + " '" + path + "' is not a regular file");
  const int fd = ::open(path.c_str(), O_RDONLY | O_CLOEXEC);
  if (fd < 0) throw IOError("cannot open " + what + " '" + path + "': " + std::strerror(errno));
  struct stat sb {};
  if (::fstat(fd, &sb) != 0) {
    const int e = errno;
    ::close(fd);
    throw IOError("cannot read " + what + " '" + path + "': " + std::strerror(e));
  }
  size_ = std::size_t(sb.st_size);
  if (size_ > 0) {
    void* p = ::mmap(nullptr, size_, PROT_READ, MAP_PRIVATE | MAP_POPULATE, fd, 0);
    if (p == MAP_FAILED) {
      const int e = errno;
      ::close(fd);
      throw IOError("cannot map " + what + " '" + path + "': " + std::strerror(e));
    }
    data_ = static_cast<const std::uint8_t*>(p);
  }
  ::close(fd);  // the mapping stays valid
}

MappedFile::~MappedFile() {
  if (data_) ::munmap(const_cast<std::uint8_t*>(data_), size_);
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
