#include "oakink/core/files.hpp"

#include <filesystem>
#include <fstream>

#include "oakink/core/errors.hpp"

namespace oakink {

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
