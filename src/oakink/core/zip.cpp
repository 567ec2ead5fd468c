#include "oakink/core/zip.hpp"

#include <zlib.h>

#include <cstdio>
#include <filesystem>
#include <fstream>
#include <iterator>
#include <limits>

#include "oakink/core/errors.hpp"
#include "oakink/core/files.hpp"

namespace oakink {
namespace {

constexpr std::uint32_t kLocalSig = 0x04034b50, kCentralSig = 0x02014b50, kEndSig = 0x06054b50,
                        kEnd64Sig = 0x06064b50, kLocator64Sig = 0x07064b50;
// Deflate cannot expand data by more than about 1032:1; a larger claimed size is corrupt
// (or a decompression bomb) and is refused before anything is allocated.
constexpr std::uint64_t kMaxDeflateRatio = 1032;

// Little-endian field reader over the archive bytes with bounds checks.
class Cursor {
 public:
  Cursor(std::span<const std::uint8_t> b, const std::string& source) : b_(b), source_(source) {}
  std::uint64_t u(std::uint64_t at, int n) const {
    if (at > b_.size() || std::uint64_t(n) > b_.size() - at) fail("truncated at byte " + std::to_string(at));
    std::uint64_t v = 0;
    for (int i = n - 1; i >= 0; --i) v = (v << 8) | b_[at + std::uint64_t(i)];
    return v;
  }
  std::uint16_t u16(std::uint64_t at) const { return std::uint16_t(u(at, 2)); }
  std::uint32_t u32(std::uint64_t at) const { return std::uint32_t(u(at, 4)); }
  std::uint64_t u64(std::uint64_t at) const { return u(at, 8); }
  std::string str(std::uint64_t at, std::uint64_t n) const {
    if (at > b_.size() || n > b_.size() - at) fail("truncated at byte " + std::to_string(at));
    return std::string(reinterpret_cast<const char*>(b_.data() + at), n);
  }
  [[noreturn]] void fail(const std::string& what) const {
    throw IOError(source_ + ": not a valid ZIP archive: " + what);
  }

 private:
  std::span<const std::uint8_t> b_;
  const std::string& source_;
};

}  // namespace

bool looks_like_zip(const std::vector<std::uint8_t>& bytes) {
  return bytes.size() >= 4 && bytes[0] == 'P' && bytes[1] == 'K' && bytes[2] == 3 && bytes[3] == 4;
}

std::vector<std::uint8_t> read_file_bytes(const std::string& path) {
  const std::string bytes = read_file(path);
  return std::vector<std::uint8_t>(bytes.begin(), bytes.end());
}

ZipArchive ZipArchive::open(const std::string& path) { return ZipArchive(read_file_bytes(path), path); }

ZipArchive ZipArchive::map(const std::string& path) {
  auto file = std::make_shared<const MappedFile>(path, "archive");
  const std::span<const std::uint8_t> bytes = file->bytes();
  return ZipArchive(std::move(file), bytes, path);
}

ZipArchive::ZipArchive(std::vector<std::uint8_t> bytes, std::string source) : source_(std::move(source)) {
  auto owned = std::make_shared<const std::vector<std::uint8_t>>(std::move(bytes));
  bytes_ = std::span<const std::uint8_t>(owned->data(), owned->size());
  owner_ = std::move(owned);
  parse_directory();
}

ZipArchive::ZipArchive(std::shared_ptr<const void> owner, std::span<const std::uint8_t> bytes, std::string source)
    : owner_(std::move(owner)), bytes_(bytes), source_(std::move(source)) {
  parse_directory();
}

void ZipArchive::parse_directory() {
  const Cursor c(bytes_, source_);
  const std::uint64_t n = bytes_.size();
  if (n < 22) c.fail("shorter than an end-of-central-directory record (" + std::to_string(n) + " bytes)");
  // The end record is the last 22 bytes plus a comment of at most 65,535 bytes.
  std::uint64_t end = std::numeric_limits<std::uint64_t>::max();
  const std::uint64_t lowest = n - 22 > 65535 ? n - 22 - 65535 : 0;
  for (std::uint64_t at = n - 22 + 1; at-- > lowest;) {
    if (c.u32(at) == kEndSig && at + 22 + c.u16(at + 20) == n) {
      end = at;
      break;
    }
  }
  if (end == std::numeric_limits<std::uint64_t>::max()) c.fail("no end-of-central-directory record");
  if (c.u16(end + 4) != 0 || c.u16(end + 6) != 0) c.fail("multi-disk archives are not supported");
  std::uint64_t count = c.u16(end + 10), cd_size = c.u32(end + 12), cd_offset = c.u32(end + 16);
  if (count == 0xFFFF || cd_size == 0xFFFFFFFF || cd_offset == 0xFFFFFFFF) {
    if (end < 20 || c.u32(end - 20) != kLocator64Sig) c.fail("ZIP64 end record locator missing");
    const std::uint64_t end64 = c.u64(end - 20 + 8);
    if (c.u32(end64) != kEnd64Sig) c.fail("ZIP64 end record missing at byte " + std::to_string(end64));
    count = c.u64(end64 + 32);
    cd_size = c.u64(end64 + 40);
    cd_offset = c.u64(end64 + 48);
  }
  if (cd_offset > n || cd_size > n - cd_offset) c.fail("central directory outside the file");

  std::uint64_t at = cd_offset;
  for (std::uint64_t i = 0; i < count; ++i) {
    if (c.u32(at) != kCentralSig) c.fail("central directory entry " + std::to_string(i) + " is corrupt");
    ZipEntry e;
    const std::uint16_t flags = c.u16(at + 8);
    e.method = c.u16(at + 10);
    e.crc32 = c.u32(at + 16);
    e.compressed_size = c.u32(at + 20);
    e.size = c.u32(at + 24);
    const std::uint16_t name_len = c.u16(at + 28), extra_len = c.u16(at + 30), comment_len = c.u16(at + 32);
    std::uint64_t local = c.u32(at + 42);
    e.name = c.str(at + 46, name_len);
    // ZIP64 extended information: only the fields whose 32-bit slot is saturated, in order.
    for (std::uint64_t x = at + 46 + name_len, x_end = x + extra_len; x + 4 <= x_end;) {
      const std::uint16_t id = c.u16(x), len = c.u16(x + 2);
      if (id == 0x0001) {
        std::uint64_t f = x + 4;
        if (e.size == 0xFFFFFFFF) e.size = c.u64(f), f += 8;
        if (e.compressed_size == 0xFFFFFFFF) e.compressed_size = c.u64(f), f += 8;
        if (local == 0xFFFFFFFF) local = c.u64(f);
      }
      x += 4 + std::uint64_t(len);
    }
    if (flags & 1) c.fail("member '" + e.name + "' is encrypted");
    if (e.method != 0 && e.method != 8)
      c.fail("member '" + e.name + "' uses compression method " + std::to_string(e.method) +
             " (only stored and deflated members are read)");
    if (c.u32(local) != kLocalSig) c.fail("local header of member '" + e.name + "' is corrupt");
    if (c.str(local + 30, c.u16(local + 26)) != e.name)
      c.fail("local and central names of member '" + e.name + "' differ");
    e.data_offset = local + 30 + c.u16(local + 26) + c.u16(local + 28);
    if (e.data_offset > n || e.compressed_size > n - e.data_offset)
      c.fail("data of member '" + e.name + "' runs past the end of the file");
    if (e.method == 0 && e.size != e.compressed_size)
      c.fail("stored member '" + e.name + "' has different stored and extracted sizes");
    if (e.method == 8 && e.size > kMaxDeflateRatio * e.compressed_size + 1024)
      c.fail("member '" + e.name + "' claims an impossible compression ratio");
    entries_.push_back(std::move(e));
    at += 46 + std::uint64_t(name_len) + extra_len + comment_len;
  }
}

const ZipEntry* ZipArchive::find(const std::string& name) const {
  for (const ZipEntry& e : entries_)
    if (e.name == name) return &e;
  return nullptr;
}

std::span<const std::uint8_t> ZipArchive::stored_view(const ZipEntry& e) const {
  if (e.method != 0) throw IOError(source_ + ": member '" + e.name + "' is deflated, not stored: it cannot be read in place");
  const std::span<const std::uint8_t> data = bytes_.subspan(std::size_t(e.data_offset), std::size_t(e.size));
  if (std::uint32_t(crc32_z(0, data.data(), data.size())) != e.crc32)
    throw IOError(source_ + ": member '" + e.name + "' fails its CRC-32 check (corrupt archive)");
  return data;
}

std::vector<std::uint8_t> ZipArchive::read(const ZipEntry& e) const {
  const std::uint8_t* data = bytes_.data() + e.data_offset;
  std::vector<std::uint8_t> out;
  if (e.method == 0) {
    out.assign(data, data + e.size);
  } else {
    if (e.compressed_size > std::numeric_limits<uInt>::max() || e.size > std::numeric_limits<uInt>::max())
      throw IOError(source_ + ": member '" + e.name + "' is too large to inflate in one piece (over 4 GiB)");
    out.resize(e.size);
    z_stream z{};
    if (inflateInit2(&z, -MAX_WBITS) != Z_OK) throw IOError(source_ + ": zlib initialisation failed");
    z.next_in = const_cast<Bytef*>(data);
    z.avail_in = uInt(e.compressed_size);
    z.next_out = out.data();
    z.avail_out = uInt(e.size);
    const int rc = inflate(&z, Z_FINISH);
    const std::uint64_t produced = z.total_out;
    inflateEnd(&z);
    if (rc != Z_STREAM_END || produced != e.size)
      throw IOError(source_ + ": member '" + e.name + "' does not inflate to its " + std::to_string(e.size) +
                    " bytes (corrupt deflate data)");
  }
  if (std::uint32_t(crc32_z(0, out.data(), out.size())) != e.crc32)
    throw IOError(source_ + ": member '" + e.name + "' fails its CRC-32 check (corrupt archive)");
  return out;
}

}  // namespace oakink

namespace oakink {
namespace {

void put(std::vector<std::uint8_t>& b, std::uint64_t v, int n) {
  for (int i = 0; i < n; ++i) b.push_back(std::uint8_t(v >> (8 * i)));
}

}  // namespace

void ZipWriter::add(const std::string& name, const std::uint8_t* data, std::size_t size) {
  if (finished_) throw IOError("ZipWriter: member '" + name + "' added after finish()");
  if (name.empty() || name.size() > 0xFFFF) throw IOError("ZipWriter: member name of " + std::to_string(name.size()) + " bytes");
  const std::uint64_t offset = bytes_.size();
  if (size >= 0xFFFFFFFFull || offset >= 0xFFFFFFFFull || count_ >= 0xFFFF)
    throw IOError("ZipWriter: member '" + name + "' would need ZIP64 (archives stay below 4 GiB and 65,535 members)");
  const std::uint32_t crc = std::uint32_t(::crc32(::crc32(0L, Z_NULL, 0), data, uInt(size)));
  // Extra field: id 0x4650 ("FP", PyTorch's padding record) with enough bytes to align the data.
  const std::uint64_t header = 30 + name.size();
  std::uint64_t pad = 0;
  if (alignment_ > 1) {
    pad = (alignment_ - (offset + header + 4) % alignment_) % alignment_;
  }
  const std::uint64_t extra = alignment_ > 1 ? 4 + pad : 0;
  auto header_fields = [&](std::vector<std::uint8_t>& b) {
    put(b, 20, 2);      // version needed to extract (2.0)
    put(b, 0, 2);       // flags
    put(b, 0, 2);       // method: stored
    put(b, 0, 2);       // time
    put(b, 0x21, 2);    // date: 1980-01-01
    put(b, crc, 4);
    put(b, size, 4);    // compressed size
    put(b, size, 4);    // size
    put(b, name.size(), 2);
  };
  put(bytes_, kLocalSig, 4);
  header_fields(bytes_);
  put(bytes_, extra, 2);
  bytes_.insert(bytes_.end(), name.begin(), name.end());
  if (extra) {
    put(bytes_, 0x4650, 2);
    put(bytes_, pad, 2);
    bytes_.insert(bytes_.end(), std::size_t(pad), std::uint8_t('Z'));
  }
  bytes_.insert(bytes_.end(), data, data + size);

  put(central_, kCentralSig, 4);
  put(central_, 20, 2);  // version made by
  header_fields(central_);
  put(central_, 0, 2);   // extra
  put(central_, 0, 2);   // comment
  put(central_, 0, 2);   // disk
  put(central_, 0, 2);   // internal attributes
  put(central_, 0, 4);   // external attributes
  put(central_, offset, 4);
  central_.insert(central_.end(), name.begin(), name.end());
  ++count_;
}

std::vector<std::uint8_t> ZipWriter::finish() {
  if (finished_) throw IOError("ZipWriter: finish() called twice");
  finished_ = true;
  const std::uint64_t cd_offset = bytes_.size();
  if (cd_offset + central_.size() >= 0xFFFFFFFFull) throw IOError("ZipWriter: the archive would need ZIP64");
  bytes_.insert(bytes_.end(), central_.begin(), central_.end());
  put(bytes_, kEndSig, 4);
  put(bytes_, 0, 2);
  put(bytes_, 0, 2);
  put(bytes_, count_, 2);
  put(bytes_, count_, 2);
  put(bytes_, central_.size(), 4);
  put(bytes_, cd_offset, 4);
  put(bytes_, 0, 2);  // comment length
  central_.clear();
  return std::move(bytes_);
}

void ZipWriter::write(const std::string& path) {
  const std::vector<std::uint8_t> bytes = finish();
  write_file_atomic(path, std::string_view(reinterpret_cast<const char*>(bytes.data()), bytes.size()));
}

}  // namespace oakink
