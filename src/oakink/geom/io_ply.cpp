// Stanford PLY parsing (ascii, binary little/big endian) and formatting.
#include <algorithm>
#include <array>
#include <bit>
#include <charconv>
#include <cmath>
#include <cstdint>
#include <cstring>
#include <limits>
#include <string_view>
#include <system_error>
#include <vector>

#include "oakink/core/errors.hpp"
#include "oakink/geom/io.hpp"

namespace oakink::geom {

namespace {

enum class Scalar { Int8, UInt8, Int16, UInt16, Int32, UInt32, Float32, Float64 };

int scalar_size(Scalar t) {
  switch (t) {
    case Scalar::Int8:
    case Scalar::UInt8: return 1;
    case Scalar::Int16:
    case Scalar::UInt16: return 2;
    case Scalar::Int32:
    case Scalar::UInt32:
    case Scalar::Float32: return 4;
    case Scalar::Float64: return 8;
  }
  return 1;
}
bool is_integer(Scalar t) { return t != Scalar::Float32 && t != Scalar::Float64; }
double scalar_min(Scalar t) {
  switch (t) {
    case Scalar::Int8: return -128.0;
    case Scalar::Int16: return -32768.0;
    case Scalar::Int32: return -2147483648.0;
    case Scalar::UInt8:
    case Scalar::UInt16:
    case Scalar::UInt32: return 0.0;
    default: return -std::numeric_limits<double>::infinity();
  }
}
double scalar_max(Scalar t) {
  switch (t) {
    case Scalar::Int8: return 127.0;
    case Scalar::UInt8: return 255.0;
    case Scalar::Int16: return 32767.0;
    case Scalar::UInt16: return 65535.0;
    case Scalar::Int32: return 2147483647.0;
    case Scalar::UInt32: return 4294967295.0;
    default: return std::numeric_limits<double>::infinity();
  }
}

bool parse_scalar_type(std::string_view s, Scalar& t) {
  static const std::pair<std::string_view, Scalar> names[] = {
      {"char", Scalar::Int8},     {"int8", Scalar::Int8},       {"uchar", Scalar::UInt8},     {"uint8", Scalar::UInt8},
      {"short", Scalar::Int16},   {"int16", Scalar::Int16},     {"ushort", Scalar::UInt16},   {"uint16", Scalar::UInt16},
      {"int", Scalar::Int32},     {"int32", Scalar::Int32},     {"uint", Scalar::UInt32},     {"uint32", Scalar::UInt32},
      {"float", Scalar::Float32}, {"float32", Scalar::Float32}, {"double", Scalar::Float64}, {"float64", Scalar::Float64}};
  for (auto& [n, v] : names)
    if (n == s) {
      t = v;
      return true;
    }
  return false;
}

struct Property {
  std::string name;
  Scalar type = Scalar::Float32;
  bool list = false;
  Scalar count_type = Scalar::UInt8;
};
struct Element {
  std::string name;
  std::uint64_t count = 0;
  std::vector<Property> props;
};
enum class Encoding { Ascii, BinaryLE, BinaryBE };

std::string printable(std::string_view s) {
  std::string t(s.substr(0, 60));
  for (char& c : t)
    if (static_cast<unsigned char>(c) < 32 || static_cast<unsigned char>(c) > 126) c = '?';
  return t;
}

bool is_space(char c) { return c == ' ' || c == '\t' || c == '\r' || c == '\f' || c == '\v'; }

void split(std::string_view line, std::vector<std::string_view>& out) {
  out.clear();
  std::size_t i = 0;
  while (i < line.size()) {
    while (i < line.size() && is_space(line[i])) ++i;
    std::size_t j = i;
    while (j < line.size() && !is_space(line[j])) ++j;
    if (j > i) out.push_back(line.substr(i, j - i));
    i = j;
  }
}

// Element index of each item, for messages; ASCII readers add the line.
struct Location {
  const std::string* element = nullptr;
  std::uint64_t item = 0;
};

// Reads one scalar at a time from the binary body.
class BinaryReader {
 public:
  BinaryReader(const std::string& name, const char* p, const char* end, bool swap)
      : name_(name), p_(p), end_(end), swap_(swap) {}
  void begin_item(const std::string& element, std::uint64_t item) { loc_ = {&element, item}; }
  void end_item() {}
  std::size_t remaining() const { return std::size_t(end_ - p_); }
  // Whether `count` values of type t fit in what is left (a corrupt count must fail fast).
  bool can_hold(double count, Scalar t) const { return count * scalar_size(t) <= double(remaining()); }
  [[noreturn]] void fail(const std::string& problem) const {
    throw IOError("PLY file '" + name_ + "' (binary) " + *loc_.element + " " + std::to_string(loc_.item) + ": " + problem + ".");
  }
  double read(Scalar t) {
    const int n = scalar_size(t);
    if (end_ - p_ < n) fail("the file ends here; the body is shorter than the header declares (truncated file)");
    unsigned char b[8];
    std::memcpy(b, p_, std::size_t(n));
    p_ += n;
    if (swap_) std::reverse(b, b + n);
    switch (t) {
      case Scalar::Int8: return double(static_cast<std::int8_t>(b[0]));
      case Scalar::UInt8: return double(b[0]);
      case Scalar::Int16: return double(load<std::int16_t>(b));
      case Scalar::UInt16: return double(load<std::uint16_t>(b));
      case Scalar::Int32: return double(load<std::int32_t>(b));
      case Scalar::UInt32: return double(load<std::uint32_t>(b));
      case Scalar::Float32: return double(load<float>(b));
      case Scalar::Float64: return load<double>(b);
    }
    return 0;
  }

 private:
  template <class T>
  static T load(const unsigned char* b) {
    T v;
    std::memcpy(&v, b, sizeof v);
    return v;
  }
  const std::string& name_;
  const char* p_;
  const char* end_;
  bool swap_;
  Location loc_;
};

// Reads whitespace-separated values, one element item per non-blank line.
class AsciiReader {
 public:
  AsciiReader(const std::string& name, const char* p, const char* end, long first_line)
      : name_(name), p_(p), end_(end), line_(first_line - 1) {}
  void begin_item(const std::string& element, std::uint64_t item) {
    loc_ = {&element, item};
    tokens_.clear();
    next_ = 0;
    while (tokens_.empty()) {
      if (p_ >= end_)
        throw IOError("PLY file '" + name_ + "' line " + std::to_string(line_ + 1) + ": the file ends before " + element + " " +
                      std::to_string(item) + "; the header declares more (truncated file).");
      const char* nl = static_cast<const char*>(std::memchr(p_, '\n', std::size_t(end_ - p_)));
      const char* e = nl ? nl : end_;
      ++line_;
      split(std::string_view(p_, std::size_t(e - p_)), tokens_);
      p_ = nl ? nl + 1 : end_;
    }
  }
  void end_item() {
    if (next_ < tokens_.size())
      fail("the line has " + std::to_string(tokens_.size()) + " values but the header's properties use " + std::to_string(next_));
  }
  std::size_t remaining() const { return std::size_t(end_ - p_) + tokens_.size() - next_; }
  // Whether `count` values remain on the item's line.
  bool can_hold(double count, Scalar) const { return count <= double(tokens_.size() - next_); }
  [[noreturn]] void fail(const std::string& problem) const {
    throw IOError("PLY file '" + name_ + "' line " + std::to_string(line_) + " (" + *loc_.element + " " + std::to_string(loc_.item) +
                  "): " + problem + ".");
  }
  double read(Scalar t) {
    if (next_ >= tokens_.size()) fail("too few values on the line for the properties the header declares");
    std::string_view tok = tokens_[next_++];
    const char* b = tok.data();
    const char* e = b + tok.size();
    if (b < e && *b == '+') ++b;
    double v = 0;
    auto [q, ec] = std::from_chars(b, e, v);
    if (ec != std::errc() || q != e) fail("malformed number '" + printable(tok) + "'");
    if (is_integer(t) && (v != std::floor(v) || v < scalar_min(t) || v > scalar_max(t)))
      fail("value '" + printable(tok) + "' is not a valid integer of its declared type");
    return v;
  }

 private:
  const std::string& name_;
  const char* p_;
  const char* end_;
  long line_;
  Location loc_;
  std::vector<std::string_view> tokens_;
  std::size_t next_ = 0;
};

enum Role { kNone, kX, kY, kZ, kNX, kNY, kNZ, kR, kG, kB, kLabel, kRoles };

Role vertex_role(const std::string& n) {
  if (n == "x") return kX;
  if (n == "y") return kY;
  if (n == "z") return kZ;
  if (n == "nx") return kNX;
  if (n == "ny") return kNY;
  if (n == "nz") return kNZ;
  if (n == "red" || n == "r" || n == "diffuse_red") return kR;
  if (n == "green" || n == "g" || n == "diffuse_green") return kG;
  if (n == "blue" || n == "b" || n == "diffuse_blue") return kB;
  if (n == "label") return kLabel;
  return kNone;
}

struct Body {
  std::vector<double> positions, normals, colors;
  std::vector<int> labels;
  std::vector<int> corners;
  bool has_normals = false, has_colors = false, has_labels = false;
};

template <class Reader>
void read_body(Reader& R, const std::vector<Element>& elements, std::uint64_t num_vertices, Body& body) {
  std::vector<long> poly;
  for (const Element& el : elements) {
    if (el.props.empty()) continue;  // an item with no properties occupies no bytes
    const bool is_vertex = el.name == "vertex";
    const bool is_face = el.name == "face";
    std::vector<Role> roles(el.props.size(), kNone);
    int face_list = -1;
    std::array<double, kRoles> value{};
    std::array<double, kRoles> color_scale{};
    if (is_vertex) {
      int seen = 0;
      for (std::size_t k = 0; k < el.props.size(); ++k) {
        Role r = vertex_role(el.props[k].name);
        if (r != kNone && !(seen & (1 << r)) && !el.props[k].list) {
          roles[k] = r;
          seen |= 1 << r;
          color_scale[r] = is_integer(el.props[k].type) ? 1.0 / scalar_max(el.props[k].type) : 1.0;
        }
      }
      body.has_normals = (seen & (1 << kNX)) && (seen & (1 << kNY)) && (seen & (1 << kNZ));
      body.has_colors = (seen & (1 << kR)) && (seen & (1 << kG)) && (seen & (1 << kB));
      body.has_labels = seen & (1 << kLabel);
      // Reserve no more than the bytes left could hold (a corrupt count must not allocate).
      std::size_t n = std::size_t(std::min<std::uint64_t>(el.count, R.remaining() / el.props.size() + 1));
      body.positions.reserve(3 * n);
      if (body.has_normals) body.normals.reserve(3 * n);
      if (body.has_colors) body.colors.reserve(3 * n);
      if (body.has_labels) body.labels.reserve(n);
    }
    if (is_face)
      for (std::size_t k = 0; k < el.props.size(); ++k)
        if (el.props[k].list && (el.props[k].name == "vertex_indices" || el.props[k].name == "vertex_index")) {
          face_list = int(k);
          break;
        }
    if (is_face && face_list >= 0)
      body.corners.reserve(3 * std::size_t(std::min<std::uint64_t>(el.count, R.remaining() / 4 + 1)));

    for (std::uint64_t i = 0; i < el.count; ++i) {
      R.begin_item(el.name, i);
      for (std::size_t k = 0; k < el.props.size(); ++k) {
        const Property& pr = el.props[k];
        if (!pr.list) {
          double v = R.read(pr.type);
          if (roles[k] != kNone) value[roles[k]] = v;
          continue;
        }
        double count = R.read(pr.count_type);
        if (!(count >= 0) || count != std::floor(count)) R.fail("list property '" + pr.name + "' has an invalid length");
        if (!R.can_hold(count, pr.type))
          R.fail("list property '" + pr.name + "' declares " + std::to_string(std::uint64_t(count)) +
                 " entries, more than the rest of the file holds (truncated or corrupt file)");
        const auto n = std::size_t(count);
        if (int(k) != face_list) {
          for (std::size_t j = 0; j < n; ++j) R.read(pr.type);
          continue;
        }
        if (n < 3) R.fail("face has " + std::to_string(n) + " vertices; at least 3 are needed");
        poly.clear();
        for (std::size_t j = 0; j < n; ++j) {
          double v = R.read(pr.type);
          if (v != std::floor(v) || v < 0 || v >= double(num_vertices))
            R.fail("vertex index " + std::to_string(v) + " is out of range (" + std::to_string(num_vertices) + " vertices)");
          poly.push_back(long(v));
        }
        for (std::size_t j = 1; j + 1 < n; ++j) body.corners.insert(body.corners.end(), {int(poly[0]), int(poly[j]), int(poly[j + 1])});
      }
      R.end_item();
      if (!is_vertex) continue;
      for (int r : {kX, kY, kZ})
        if (!std::isfinite(value[r])) R.fail("non-finite coordinate");
      body.positions.insert(body.positions.end(), {value[kX], value[kY], value[kZ]});
      if (body.has_normals) {
        for (int r : {kNX, kNY, kNZ})
          if (!std::isfinite(value[r])) R.fail("non-finite normal");
        body.normals.insert(body.normals.end(), {value[kNX], value[kNY], value[kNZ]});
      }
      if (body.has_colors) {
        for (int r : {kR, kG, kB})
          if (!std::isfinite(value[r])) R.fail("non-finite color");
        body.colors.insert(body.colors.end(), {value[kR] * color_scale[kR], value[kG] * color_scale[kG], value[kB] * color_scale[kB]});
      }
      if (body.has_labels) {
        double l = value[kLabel];
        if (l != std::floor(l) || l < -2147483648.0 || l > 2147483647.0) R.fail("label is not a 32-bit integer");
        body.labels.push_back(int(l));
      }
    }
  }
}

}  // namespace

Mesh parse_ply(const std::string& bytes, const std::string& name, const ReadOptions& options) {
  auto header_error = [&](long line, const std::string& problem) {
    return IOError("PLY file '" + name + "' header line " + std::to_string(line) + ": " + problem + ".");
  };
  // ---- header
  std::vector<Element> elements;
  std::vector<std::string_view> tok;
  Encoding encoding = Encoding::Ascii;
  bool have_format = false, have_end = false;
  std::size_t pos = 0;
  long line = 0;
  while (pos < bytes.size()) {
    std::size_t nl = bytes.find('\n', pos);
    std::size_t e = nl == std::string::npos ? bytes.size() : nl;
    std::string_view text(bytes.data() + pos, e - pos);
    pos = nl == std::string::npos ? bytes.size() : nl + 1;
    ++line;
    if (line == 1) {
      split(text, tok);
      if (tok.size() != 1 || tok[0] != "ply") throw header_error(1, "the file does not start with 'ply' (not a PLY file)");
      continue;
    }
    split(text, tok);
    if (tok.empty()) continue;
    const std::string_view key = tok[0];
    if (key == "comment" || key == "obj_info") continue;
    if (key == "end_header") {
      have_end = true;
      break;
    }
    if (key == "format") {
      if (tok.size() != 3) throw header_error(line, "expected 'format <ascii|binary_little_endian|binary_big_endian> 1.0'");
      if (tok[1] == "ascii") encoding = Encoding::Ascii;
      else if (tok[1] == "binary_little_endian") encoding = Encoding::BinaryLE;
      else if (tok[1] == "binary_big_endian") encoding = Encoding::BinaryBE;
      else throw header_error(line, "unknown format '" + printable(tok[1]) + "'");
      if (tok[2] != "1.0" && tok[2] != "1") throw header_error(line, "unsupported PLY version '" + printable(tok[2]) + "'");
      have_format = true;
    } else if (key == "element") {
      if (tok.size() != 3) throw header_error(line, "expected 'element <name> <count>'");
      Element el;
      el.name = std::string(tok[1]);
      auto [q, ec] = std::from_chars(tok[2].data(), tok[2].data() + tok[2].size(), el.count);
      if (ec != std::errc() || q != tok[2].data() + tok[2].size())
        throw header_error(line, "malformed element count '" + printable(tok[2]) + "'");
      if ((el.name == "vertex" || el.name == "face") && el.count > std::uint64_t(std::numeric_limits<int>::max()))
        throw header_error(line, "element count " + std::string(tok[2]) + " is too large");
      for (const Element& other : elements)
        if (other.name == el.name) throw header_error(line, "element '" + el.name + "' is declared twice");
      elements.push_back(std::move(el));
    } else if (key == "property") {
      if (elements.empty()) throw header_error(line, "property before any element");
      Property pr;
      if (tok.size() == 5 && tok[1] == "list") {
        pr.list = true;
        if (!parse_scalar_type(tok[2], pr.count_type)) throw header_error(line, "unknown list count type '" + printable(tok[2]) + "'");
        if (!parse_scalar_type(tok[3], pr.type)) throw header_error(line, "unknown list entry type '" + printable(tok[3]) + "'");
        pr.name = std::string(tok[4]);
      } else if (tok.size() == 3 && tok[1] != "list") {
        if (!parse_scalar_type(tok[1], pr.type)) throw header_error(line, "unknown property type '" + printable(tok[1]) + "'");
        pr.name = std::string(tok[2]);
      } else {
        throw header_error(line, "expected 'property <type> <name>' or 'property list <count type> <type> <name>'");
      }
      elements.back().props.push_back(std::move(pr));
    } else {
      throw header_error(line, "unexpected '" + printable(text) + "'");
    }
  }
  if (!have_end) throw header_error(line, "the header has no 'end_header' line (truncated or not a PLY file)");
  if (!have_format) throw header_error(line, "the header has no 'format' line");

  // ---- what the header promises
  const Element* vertex = nullptr;
  const Element* face = nullptr;
  for (const Element& el : elements) {
    if (el.name == "vertex") vertex = &el;
    if (el.name == "face") face = &el;
  }
  if (!vertex) throw IOError("PLY file '" + name + "' declares no 'vertex' element.");
  for (const char* axis : {"x", "y", "z"}) {
    auto it = std::find_if(vertex->props.begin(), vertex->props.end(), [&](const Property& p) { return p.name == axis && !p.list; });
    if (it == vertex->props.end())
      throw IOError("PLY file '" + name + "': the vertex element has no scalar property '" + axis + "'.");
  }
  if (!face || face->count == 0)
    throw IOError("PLY file '" + name + "' holds no faces (" + std::to_string(vertex->count) + " vertices); a mesh needs at least one face.");
  if (std::none_of(face->props.begin(), face->props.end(),
                   [](const Property& p) { return p.list && (p.name == "vertex_indices" || p.name == "vertex_index"); }))
    throw IOError("PLY file '" + name + "': the face element has no 'vertex_indices' list property.");

  // ---- body
  Body body;
  const char* begin = bytes.data() + pos;
  const char* end = bytes.data() + bytes.size();
  if (encoding == Encoding::Ascii) {
    AsciiReader R(name, begin, end, line + 1);
    read_body(R, elements, vertex->count, body);
  } else {
    const bool file_little = encoding == Encoding::BinaryLE;
    BinaryReader R(name, begin, end, file_little != (std::endian::native == std::endian::little));
    read_body(R, elements, vertex->count, body);
  }
  if (body.corners.empty()) throw IOError("PLY file '" + name + "' holds no faces; a mesh needs at least one face.");

  Mesh mesh;
  const auto nv = Eigen::Index(body.positions.size() / 3);
  mesh.V = Eigen::Map<const MatX3d>(body.positions.data(), nv, 3);
  mesh.F = Eigen::Map<const MatX3i>(body.corners.data(), Eigen::Index(body.corners.size() / 3), 3);
  if (body.has_normals && options.read_normals) mesh.N = Eigen::Map<const MatX3d>(body.normals.data(), nv, 3);
  if (body.has_colors) mesh.colors = Eigen::Map<const MatX3d>(body.colors.data(), nv, 3);
  if (body.has_labels) mesh.labels = std::move(body.labels);
  if (options.weld) {
    weld_vertices(mesh, options.weld_tolerance_m);
    if (mesh.num_faces() == 0)
      throw IOError("PLY file '" + name + "': every face collapsed when welding vertices closer than " +
                    std::to_string(options.weld_tolerance_m) + " m.");
  }
  return mesh;
}

namespace {

template <class T>
void put(std::string& out, T v) {
  unsigned char b[sizeof(T)];
  std::memcpy(b, &v, sizeof v);
  if constexpr (std::endian::native == std::endian::big) std::reverse(b, b + sizeof(T));
  out.append(reinterpret_cast<const char*>(b), sizeof(T));
}
template <class T>
void put_text(std::string& out, T v) {
  char buf[32];
  auto r = std::to_chars(buf, buf + sizeof buf, v);
  out.append(buf, r.ptr);
}
std::uint8_t to_byte(double c) { return std::uint8_t(std::lround(std::clamp(c, 0.0, 1.0) * 255.0)); }

}  // namespace

std::string format_ply(const Mesh& mesh, PlyFormat format) {
  validate(mesh, "mesh to write as PLY");
  const int nv = mesh.num_vertices();
  const bool normals = mesh.N.rows() == nv && nv > 0;
  const bool colors = mesh.colors.rows() == nv && nv > 0;
  const bool labels = int(mesh.labels.size()) == nv && nv > 0;
  const bool binary = format == PlyFormat::BinaryLittleEndian;
  std::string out;
  out += "ply\n";
  out += binary ? "format binary_little_endian 1.0\n" : "format ascii 1.0\n";
  out += "comment written by oakink\n";
  out += "element vertex " + std::to_string(nv) + "\n";
  out += "property double x\nproperty double y\nproperty double z\n";
  if (normals) out += "property float nx\nproperty float ny\nproperty float nz\n";
  if (colors) out += "property uchar red\nproperty uchar green\nproperty uchar blue\n";
  if (labels) out += "property int label\n";
  out += "element face " + std::to_string(mesh.num_faces()) + "\n";
  out += "property list uchar int vertex_indices\nend_header\n";
  out.reserve(out.size() + std::size_t(nv) * (binary ? 40 : 80) + std::size_t(mesh.num_faces()) * (binary ? 13 : 30));
  for (int i = 0; i < nv; ++i) {
    if (binary) {
      for (int k = 0; k < 3; ++k) put<double>(out, mesh.V(i, k));
      if (normals)
        for (int k = 0; k < 3; ++k) put<float>(out, float(mesh.N(i, k)));
      if (colors)
        for (int k = 0; k < 3; ++k) put<std::uint8_t>(out, to_byte(mesh.colors(i, k)));
      if (labels) put<std::int32_t>(out, mesh.labels[std::size_t(i)]);
    } else {
      for (int k = 0; k < 3; ++k) {
        if (k) out += ' ';
        put_text(out, mesh.V(i, k));
      }
      if (normals)
        for (int k = 0; k < 3; ++k) {
          out += ' ';
          put_text(out, float(mesh.N(i, k)));
        }
      if (colors)
        for (int k = 0; k < 3; ++k) {
          out += ' ';
          put_text(out, int(to_byte(mesh.colors(i, k))));
        }
      if (labels) {
        out += ' ';
        put_text(out, mesh.labels[std::size_t(i)]);
      }
      out += '\n';
    }
  }
  for (int f = 0; f < mesh.num_faces(); ++f) {
    if (binary) {
      put<std::uint8_t>(out, 3);
      for (int k = 0; k < 3; ++k) put<std::int32_t>(out, mesh.F(f, k));
    } else {
      out += '3';
      for (int k = 0; k < 3; ++k) {
        out += ' ';
        put_text(out, mesh.F(f, k));
      }
      out += '\n';
    }
  }
  return out;
}

}  // namespace oakink::geom
