#pragma once
// A small strict reader of ZIP archives held in memory, for the two ZIP-based formats oakink
// reads: numpy .npz (np.savez / np.savez_compressed: BPS bases in gen, predictions in image)
// and PyTorch's torch.save files (PyTorch >= 1.6, gen's state dicts); and a writer of stored
// (uncompressed) archives, for the state dicts gen writes (write_state_dict). Reads the central directory (ZIP64 included, as numpy
// writes every member with force_zip64), members stored (method 0) or deflated (method 8,
// zlib), and checks each member's CRC-32. Encrypted members, other methods, multi-disk
// archives and inconsistent headers throw oakink::IOError naming the archive and member.
#include <cstdint>
#include <memory>
#include <span>
#include <string>
#include <vector>

namespace oakink {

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
  // Maps the file instead of reading it (MappedFile): members are then read in place.
  static ZipArchive map(const std::string& path);

  const std::vector<ZipEntry>& entries() const { return entries_; }
  // The entry of that name, or nullptr.
  const ZipEntry* find(const std::string& name) const;
  // The extracted bytes of an entry, CRC-checked. Throws IOError.
  std::vector<std::uint8_t> read(const ZipEntry& entry) const;
  // The bytes of a stored (method 0) entry in place, CRC-checked, valid while the archive
  // lives. Throws IOError for a deflated entry (use read) or a failed check.
  std::span<const std::uint8_t> stored_view(const ZipEntry& entry) const;
  const std::string& source() const { return source_; }

 private:
  ZipArchive(std::shared_ptr<const void> owner, std::span<const std::uint8_t> bytes, std::string source);
  void parse_directory();
  std::shared_ptr<const void> owner_;  // what holds the bytes: a vector or a MappedFile
  std::span<const std::uint8_t> bytes_;
  std::string source_;
  std::vector<ZipEntry> entries_;
};

// Builds a ZIP archive of stored members (method 0, CRC-32, no ZIP64: members and archive
// below 4 GiB, fewer than 65,535 members; larger throws IOError). Each member's data starts at a
// multiple of `alignment` bytes of the archive (padding in the local header's extra field, as
// PyTorch's writer does so that readers may map tensors in place).
class ZipWriter {
 public:
  explicit ZipWriter(std::uint64_t alignment = 64) : alignment_(alignment) {}
  void add(const std::string& name, const std::uint8_t* data, std::size_t size);
  void add(const std::string& name, const std::string& data) {
    add(name, reinterpret_cast<const std::uint8_t*>(data.data()), data.size());
  }
  // The archive's bytes (central directory appended); the writer can take no more members.
  std::vector<std::uint8_t> finish();
  // finish() into path.tmp, then renamed to path (a reader never sees half a file). Throws IOError.
  void write(const std::string& path);

 private:
  std::uint64_t alignment_;
  std::vector<std::uint8_t> bytes_, central_;
  std::uint64_t count_ = 0;
  bool finished_ = false;
};

// The whole content of a file. Throws IOError naming the path when it cannot be read.
std::vector<std::uint8_t> read_file_bytes(const std::string& path);
// True when the bytes start like a ZIP archive (a local file header, "PK\3\4").
bool looks_like_zip(const std::vector<std::uint8_t>& bytes);

}  // namespace oakink
