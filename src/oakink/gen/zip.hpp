#pragma once
// A small strict reader of ZIP archives held in memory, for the two ZIP-based formats the
// generation module reads: numpy .npz (np.savez / np.savez_compressed) and PyTorch's
// torch.save files (PyTorch >= 1.6). Reads the central directory (ZIP64 included, as numpy
// writes every member with force_zip64), members stored (method 0) or deflated (method 8,
// zlib), and checks each member's CRC-32. Encrypted members, other methods, multi-disk
// archives and inconsistent headers throw oakink::IOError naming the archive and member.
#include <cstdint>
#include <string>
#include <vector>

namespace oakink::gen {

struct ZipEntry {
  std::string name;
  std::uint16_t method = 0;            // 0 stored, 8 deflated
  std::uint32_t crc32 = 0;
  std::uint64_t compressed_size = 0;   // bytes in the archive
  std::uint64_t size = 0;              // bytes once extracted
  std::uint64_t data_offset = 0;       // offset of the member's data in the archive
};

class ZipArchive {
 public:
  // Takes the archive's bytes; `source` names it in messages (usually the path). Parses the
  // central directory at once. Throws IOError.
  ZipArchive(std::vector<std::uint8_t> bytes, std::string source);
  // Reads a whole file. Throws IOError naming the path when it cannot be read.
  static ZipArchive open(const std::string& path);

  const std::vector<ZipEntry>& entries() const { return entries_; }
  // The entry of that name, or nullptr.
  const ZipEntry* find(const std::string& name) const;
  // The extracted bytes of an entry, CRC-checked. Throws IOError.
  std::vector<std::uint8_t> read(const ZipEntry& entry) const;
  const std::string& source() const { return source_; }

 private:
  std::vector<std::uint8_t> bytes_;
  std::string source_;
  std::vector<ZipEntry> entries_;
};

// The whole content of a file. Throws IOError naming the path when it cannot be read.
std::vector<std::uint8_t> read_file_bytes(const std::string& path);
// True when the bytes start like a ZIP archive (a local file header, "PK\3\4").
bool looks_like_zip(const std::vector<std::uint8_t>& bytes);

}  // namespace oakink::gen
