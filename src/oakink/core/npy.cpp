#include "oakink/core/npy.hpp"

#include <cstring>
#include <limits>
#include <sstream>

#include "oakink/core/errors.hpp"
#include "oakink/core/files.hpp"
#include "oakink/core/zip.hpp"

namespace oakink {
namespace {

[[noreturn]] void fail(const std::string& what, const std::string& message) {
  throw IOError(what + ": " + message);
}

// The header is a Python dict literal: {'descr': '<f8', 'fortran_order': False, 'shape': (4096, 3), }
struct Header {
  std::string descr;
  bool fortran = false;
  std::vector<std::int64_t> shape;
};

class HeaderParser {
 public:
  HeaderParser(std::string_view text, const std::string& what) : t_(text), what_(what) {}

  Header parse() {
    Header h;
    bool has_descr = false, has_fortran = false, has_shape = false;
    expect('{');
    while (true) {
      skip();
      if (peek() == '}') break;
      const std::string key = quoted();
      expect(':');
      skip();
      if (key == "descr") {
        if (peek() != '\'' && peek() != '"')
          fail(what_, "structured dtype (a list of fields) is not supported; only plain float32/float64 arrays");
        h.descr = quoted();
        has_descr = true;
      } else if (key == "fortran_order") {
        h.fortran = boolean();
        has_fortran = true;
      } else if (key == "shape") {
        h.shape = tuple();
        has_shape = true;
      } else {
        fail(what_, "unexpected key '" + key + "' in the .npy header");
      }
      skip();
      if (peek() == ',') ++i_;
    }
    if (!has_descr || !has_fortran || !has_shape)
      fail(what_, "the .npy header lacks one of 'descr', 'fortran_order', 'shape'");
    return h;
  }

 private:
  char peek() const {
    if (i_ >= t_.size()) fail(what_, "truncated .npy header");
    return t_[i_];
  }
  void skip() {
    while (i_ < t_.size() && (t_[i_] == ' ' || t_[i_] == '\t' || t_[i_] == '\n')) ++i_;
  }
  void expect(char ch) {
    skip();
    if (peek() != ch) fail(what_, std::string("malformed .npy header: expected '") + ch + "' at character " + std::to_string(i_));
    ++i_;
  }
  std::string quoted() {
    skip();
    const char q = peek();
    if (q != '\'' && q != '"') fail(what_, "malformed .npy header: expected a string at character " + std::to_string(i_));
    const std::size_t end = t_.find(q, i_ + 1);
    if (end == std::string_view::npos) fail(what_, "malformed .npy header: unterminated string");
    std::string s(t_.substr(i_ + 1, end - i_ - 1));
    i_ = end + 1;
    return s;
  }
  bool boolean() {
    if (t_.substr(i_, 4) == "True") return i_ += 4, true;
    if (t_.substr(i_, 5) == "False") return i_ += 5, false;
    fail(what_, "malformed .npy header: fortran_order is neither True nor False");
  }
  std::vector<std::int64_t> tuple() {
    std::vector<std::int64_t> dims;
    expect('(');
    while (true) {
      skip();
      if (peek() == ')') break;
      std::int64_t v = 0;
      const std::size_t start = i_;
      while (i_ < t_.size() && t_[i_] >= '0' && t_[i_] <= '9') {
        if (v > (std::numeric_limits<std::int64_t>::max() - 9) / 10) fail(what_, "dimension too large in .npy header");
        v = v * 10 + (t_[i_++] - '0');
      }
      if (i_ == start) fail(what_, "malformed .npy header: bad shape at character " + std::to_string(i_));
      if (i_ < t_.size() && t_[i_] == 'L') ++i_;  // Python 2 long
      dims.push_back(v);
      skip();
      if (peek() == ',') ++i_;
      else if (peek() != ')') fail(what_, "malformed .npy header: bad shape at character " + std::to_string(i_));
    }
    ++i_;
    return dims;
  }

  std::string_view t_;
  const std::string& what_;
  std::size_t i_ = 0;
};

// Element decoders from little-endian bytes.
template <typename T>
T load_le(const std::uint8_t* p) {
  T v;
  std::memcpy(&v, p, sizeof(T));  // the library targets little-endian hosts (x86-64, AArch64)
  return v;
}

std::string describe_descr(const std::string& d) {
  if (d.empty()) return "an empty dtype";
  const char kind = d.size() >= 2 ? d[1] : '?';
  if (kind == 'O') return "an object array (pickled Python objects are never read)";
  if (d[0] == '>') return "big-endian data ('" + d + "')";
  if (kind == 'b') return "a boolean array ('" + d + "')";
  if (kind == 'U' || kind == 'S' || kind == 'a') return "a string array ('" + d + "')";
  if (kind == 'V') return "a void/structured array ('" + d + "')";
  if (kind == 'c') return "a complex array ('" + d + "')";
  return "dtype '" + d + "'";
}

}  // namespace

std::int64_t NpyArray::size() const {
  std::int64_t n = 1;
  for (std::int64_t d : shape) n *= d;
  return n;
}

std::string NpyArray::shape_str() const {
  std::ostringstream s;
  s << "(";
  for (std::size_t i = 0; i < shape.size(); ++i) s << (i ? ", " : "") << shape[i];
  if (shape.size() == 1) s << ",";
  s << ")";
  return s.str();
}

namespace {

// The checked header of a .npy file and where its elements are.
struct Parsed {
  std::string descr;
  std::vector<std::int64_t> shape;
  int itemsize = 0;
  bool is_float = false, is_signed = false;
  std::int64_t count = 1;
  const std::uint8_t* data = nullptr;
};

Parsed parse_layout(std::span<const std::uint8_t> b, const std::string& what) {
  static const std::uint8_t kMagic[6] = {0x93, 'N', 'U', 'M', 'P', 'Y'};
  if (b.size() < 10 || std::memcmp(b.data(), kMagic, 6) != 0) fail(what, "not a .npy file (no \\x93NUMPY magic)");
  const int major = b[6];
  std::size_t header_len = 0, header_start = 0;
  if (major == 1) {
    header_len = std::size_t(b[8]) | std::size_t(b[9]) << 8;
    header_start = 10;
  } else if (major == 2 || major == 3) {
    if (b.size() < 12) fail(what, "truncated .npy header");
    header_len = std::size_t(b[8]) | std::size_t(b[9]) << 8 | std::size_t(b[10]) << 16 | std::size_t(b[11]) << 24;
    header_start = 12;
  } else {
    fail(what, "unsupported .npy format version " + std::to_string(major) + "." + std::to_string(b[7]));
  }
  if (header_len > b.size() - header_start) fail(what, "truncated .npy header");
  const std::string_view text(reinterpret_cast<const char*>(b.data() + header_start), header_len);
  const Header h = HeaderParser(text, what).parse();

  Parsed a;
  a.descr = h.descr;
  a.shape = h.shape;
  const std::string& d = h.descr;
  if (d == "<f4" || d == "<f8") {
    a.is_float = true;
    a.itemsize = d[2] - '0';
  } else if (d.size() == 3 && (d[1] == 'i' || d[1] == 'u') &&
             ((d[0] == '|' && d[2] == '1') || (d[0] == '<' && (d[2] == '2' || d[2] == '4' || d[2] == '8')))) {
    a.is_signed = d[1] == 'i';
    a.itemsize = d[2] - '0';
  } else {
    fail(what, "found " + describe_descr(d) +
                   "; only little-endian float32/float64 ('<f4', '<f8') and integer arrays are read");
  }
  if (h.fortran) fail(what, "array is in Fortran (column-major) order; save it in C order (np.ascontiguousarray)");
  for (std::int64_t dim : a.shape) {
    if (dim != 0 && a.count > std::numeric_limits<std::int64_t>::max() / dim) fail(what, "shape too large");
    a.count *= dim;
  }
  const std::size_t data_start = header_start + header_len;
  const std::size_t available = b.size() - data_start;
  if (std::uint64_t(a.count) > available / std::size_t(a.itemsize) || std::size_t(a.count) * std::size_t(a.itemsize) != available) {
    NpyArray shown;
    shown.shape = a.shape;
    fail(what, "data section has " + std::to_string(available) + " bytes, shape " + shown.shape_str() + " of '" + d +
                   "' needs " + std::to_string(std::uint64_t(a.count) * std::uint64_t(a.itemsize)));
  }
  a.data = b.data() + data_start;
  return a;
}

}  // namespace

std::int64_t NpyView::size() const {
  std::int64_t n = 1;
  for (std::int64_t d : shape) n *= d;
  return n;
}

double NpyView::at(std::size_t i) const {
  const std::uint8_t* p = data + i * std::size_t(itemsize);
  return itemsize == 4 ? double(load_le<float>(p)) : load_le<double>(p);
}

NpyView view_npy(std::span<const std::uint8_t> b, const std::string& what) {
  const Parsed p = parse_layout(b, what);
  if (!p.is_float) fail(what, "found '" + p.descr + "'; an array read in place must be float32 or float64 ('<f4', '<f8')");
  NpyView v;
  v.dtype = p.descr;
  v.shape = p.shape;
  v.itemsize = p.itemsize;
  v.data = p.data;
  return v;
}

NpyArray parse_npy(std::span<const std::uint8_t> b, const std::string& what) {
  const Parsed pr = parse_layout(b, what);
  NpyArray a;
  a.dtype = pr.descr;
  a.shape = pr.shape;
  const std::int64_t count = pr.count;
  const int itemsize = pr.itemsize;
  const bool is_float = pr.is_float, is_signed = pr.is_signed;
  a.values.resize(std::size_t(count));
  const std::uint8_t* p = pr.data;
  constexpr std::int64_t kExact = std::int64_t(1) << 53;  // integers up to 2^53 are exact doubles
  for (std::int64_t i = 0; i < count; ++i, p += itemsize) {
    double v = 0;
    if (is_float) {
      v = itemsize == 4 ? double(load_le<float>(p)) : load_le<double>(p);
    } else if (is_signed) {
      const std::int64_t x = itemsize == 1 ? std::int64_t(load_le<std::int8_t>(p))
                             : itemsize == 2 ? std::int64_t(load_le<std::int16_t>(p))
                             : itemsize == 4 ? std::int64_t(load_le<std::int32_t>(p))
                                             : load_le<std::int64_t>(p);
      v = double(x);
      if (x > kExact || x < -kExact) fail(what, "integer " + std::to_string(x) + " at element " + std::to_string(i) + " is not exact as a double");
    } else {
      const std::uint64_t x = itemsize == 1 ? std::uint64_t(load_le<std::uint8_t>(p))
                              : itemsize == 2 ? std::uint64_t(load_le<std::uint16_t>(p))
                              : itemsize == 4 ? std::uint64_t(load_le<std::uint32_t>(p))
                                              : load_le<std::uint64_t>(p);
      v = double(x);
      if (x > std::uint64_t(kExact)) fail(what, "integer " + std::to_string(x) + " at element " + std::to_string(i) + " is not exact as a double");
    }
    a.values[std::size_t(i)] = v;
  }
  return a;
}

NpyArray read_npy(const std::string& path) {
  const std::vector<std::uint8_t> bytes = read_file_bytes(path);
  return parse_npy(bytes, path);
}

std::map<std::string, NpyArray> read_npz(const std::string& path) {
  const ZipArchive zip = ZipArchive::open(path);
  std::map<std::string, NpyArray> arrays;
  for (const ZipEntry& e : zip.entries()) {
    if (e.name.size() < 5 || e.name.compare(e.name.size() - 4, 4, ".npy") != 0)
      fail(path, "member '" + e.name + "' is not a .npy array (not an .npz archive written by numpy?)");
    const std::string key = e.name.substr(0, e.name.size() - 4);
    arrays.emplace(key, parse_npy(zip.read(e), path + ":" + key));
  }
  return arrays;
}

NpyArray read_npz_array(const std::string& path, const std::string& key) {
  const ZipArchive zip = ZipArchive::open(path);
  if (const ZipEntry* e = zip.find(key + ".npy")) return parse_npy(zip.read(*e), path + ":" + key);
  std::string keys;
  for (const ZipEntry& e : zip.entries()) keys += (keys.empty() ? "" : ", ") + e.name;
  fail(path, "no array '" + key + "' in the archive (members: " + (keys.empty() ? "none" : keys) + ")");
}

void require_shape(const NpyArray& array, const std::vector<std::int64_t>& expected, const std::string& what) {
  if (array.shape == expected) return;
  NpyArray e;
  e.shape = expected;
  fail(what, "expected shape " + e.shape_str() + ", found " + array.shape_str());
}

std::string encode_npy(const std::vector<std::int64_t>& shape, const std::vector<double>& values, const std::string& what) {
  std::int64_t n = 1;
  std::string dims;
  for (std::int64_t d : shape) {
    n *= d;
    dims += std::to_string(d) + ",";
  }
  if (shape.size() > 1) dims.pop_back();  // numpy writes (4096, 3) but (5,) for one axis
  if (std::int64_t(values.size()) != n)
    throw IOError(what + ": write_npy got " + std::to_string(values.size()) + " values for " + std::to_string(n) + " elements");
  std::string header = "{'descr': '<f8', 'fortran_order': False, 'shape': (" + dims + "), }";
  // Magic (6) + version (2) + length (2) + header + '\n', padded with spaces to a multiple of 64.
  const std::size_t total = 10 + header.size() + 1;
  header += std::string((64 - total % 64) % 64, ' ') + "\n";
  std::string bytes = std::string("\x93NUMPY\x01\x00", 8);
  bytes.push_back(char(header.size() & 0xff));
  bytes.push_back(char(header.size() >> 8));
  bytes += header;
  const std::size_t at = bytes.size();
  bytes.resize(at + 8 * values.size());
  std::memcpy(bytes.data() + at, values.data(), 8 * values.size());  // little-endian hosts
  return bytes;
}

void write_npy(const std::string& path, const std::vector<std::int64_t>& shape, const std::vector<double>& values) {
  write_file_atomic(path, encode_npy(shape, values, path));
}

void write_npz(const std::string& path, const std::map<std::string, NpzMember>& arrays) {
  ZipWriter zip;
  for (const auto& [key, a] : arrays) zip.add(key + ".npy", encode_npy(a.shape, a.values, path + ":" + key));
  zip.write(path);
}

}  // namespace oakink
