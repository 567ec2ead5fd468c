#include "oakink/gen/zip.hpp"

#include <zlib.h>

#include <fstream>
#include <iterator>
#include <limits>

#include "oakink/core/errors.hpp"

namespace oakink::gen {
namespace {

constexpr std::uint32_t kLocalSig = 0x04034b50, kCentralSig = 0x02014b50, kEndSig = 0x06054b50,
                        kEnd64Sig = 0x06064b50, kLocator64Sig = 0x07064b50;
// Deflate cannot expand data by more than about 1032:1; a larger claimed size is corrupt
// (or a decompression bomb) and is refused before anything is allocated.
constexpr std::uint64_t kMaxDeflateRatio = 1032;

// Little-endian field reader over the archive bytes with bounds checks.
class Cursor {
 public:
  Cursor(const std::vector<std::uint8_t>& b, const std::string& source) : b_(b), source_(source) {}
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
  const std::vector<std::uint8_t>& b_;
  const std::string& source_;
};

}  // namespace

bool looks_like_zip(const std::vector<std::uint8_t>& bytes) {
  return bytes.size() >= 4 && bytes[0] == 'P' && bytes[1] == 'K' && bytes[2] == 3 && bytes[3] == 4;
}

std::vector<std::uint8_t> read_file_bytes(const std::string& path) {
  std::ifstream in(path, std::ios::binary);
  if (!in) throw IOError(path + ": cannot open the file for reading");
  std::vector<std::uint8_t> bytes((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());
  if (in.bad()) throw IOError(path + ": read error");
  return bytes;
}

ZipArchive ZipArchive::open(const std::string& path) { return ZipArchive(read_file_bytes(path), path); }

ZipArchive::ZipArchive(std::vector<std::uint8_t> bytes, std::string source)
    : bytes_(std::move(bytes)), source_(std::move(source)) {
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

}  // namespace oakink::gen
