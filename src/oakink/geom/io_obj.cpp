// Wavefront OBJ parsing and formatting. One pass over the text with std::from_chars; no
// iostreams per token (a 1.3 MB scan parses in a few milliseconds).
#include <algorithm>
#include <cctype>
#include <charconv>
#include <cmath>
#include <cstring>
#include <limits>
#include <string_view>
#include <system_error>
#include <vector>

#include "oakink/core/errors.hpp"
#include "oakink/geom/io.hpp"

namespace oakink::geom {

namespace {

bool is_blank(char c) { return c == ' ' || c == '\t' || c == '\r' || c == '\f' || c == '\v'; }

struct ObjParser {
  const std::string& name;
  long line = 0;

  [[noreturn]] void fail(const std::string& problem) const {
    throw IOError("OBJ file '" + name + "' line " + std::to_string(line) + ": " + problem + ".");
  }

  static void skip_blanks(const char*& p, const char* end) {
    while (p < end && is_blank(*p)) ++p;
  }
  static std::string token_at(const char* p, const char* end) {
    const char* q = p;
    while (q < end && !is_blank(*q) && q - p < 40) ++q;
    std::string t(p, q);
    for (char& c : t)
      if (static_cast<unsigned char>(c) < 32 || static_cast<unsigned char>(c) > 126) c = '?';
    return t;
  }

  // Parses a number at p (leading '+' allowed); advances p. NaN/inf are parsed (and
  // rejected by the caller with a precise message).
  double number(const char*& p, const char* end, const char* what) const {
    const char* start = p;
    if (p < end && *p == '+') ++p;
    double value = 0;
    auto [q, ec] = std::from_chars(p, end, value);
    if (ec == std::errc::result_out_of_range) fail(std::string("number '") + token_at(start, end) + "' in " + what + " is out of range");
    if (ec != std::errc() || (q < end && !is_blank(*q) && *q != '#'))
      fail(std::string("malformed number '") + token_at(start, end) + "' in " + what);
    p = q;
    return value;
  }

  // Reads up to `max` numbers until the end of the line or a comment; returns the count.
  int numbers(const char*& p, const char* end, double* out, int max, const char* what) const {
    int n = 0;
    for (;;) {
      skip_blanks(p, end);
      if (p >= end || *p == '#') return n;
      if (n == max) fail(std::string("too many values in ") + what + " (at most " + std::to_string(max) + ")");
      out[n++] = number(p, end, what);
    }
  }

  // One face-corner index (v, vt or vn). Returns false when the field is empty.
  bool index(const char*& p, const char* end, long& out, const char* what) const {
    if (p >= end || *p == '/' || is_blank(*p) || *p == '#') return false;
    const char* start = p;
    if (*p == '+') ++p;
    auto [q, ec] = std::from_chars(p, end, out);
    if (ec != std::errc() || (q < end && !is_blank(*q) && *q != '/' && *q != '#'))
      fail(std::string("malformed ") + what + " index '" + token_at(start, end) + "' in face record");
    p = q;
    return true;
  }
};

}  // namespace

Mesh parse_obj(const std::string& text, const std::string& name, const ReadOptions& options) {
  ObjParser P{name};
  std::vector<double> positions, colors, normals;
  long first_colored_line = 0, first_plain_line = 0;  // colors are kept only if every vertex has them
  std::vector<int> corner_v, corner_n;  // triangle corners: vertex and normal (-1: none)
  // Positive indices beyond the vertices read so far, checked at the end (index, line).
  std::vector<std::pair<long, long>> forward_v, forward_n;
  positions.reserve(text.size() / 12);
  corner_v.reserve(text.size() / 8);
  corner_n.reserve(text.size() / 8);
  bool any_corner_normal = false, any_corner_without_normal = false;
  std::vector<int> poly_v, poly_n;

  const char* p = text.data();
  const char* const text_end = p + text.size();
  if (text.compare(0, 3, "\xEF\xBB\xBF") == 0) p += 3;  // UTF-8 byte-order mark (some Windows exporters)
  while (p < text_end) {
    ++P.line;
    const char* nl = static_cast<const char*>(std::memchr(p, '\n', std::size_t(text_end - p)));
    const char* end = nl ? nl : text_end;
    const char* next = nl ? nl + 1 : text_end;
    ObjParser::skip_blanks(p, end);
    if (p >= end || *p == '#') {
      p = next;
      continue;
    }
    const char* kw = p;
    while (p < end && !is_blank(*p)) ++p;
    std::string_view key(kw, std::size_t(p - kw));

    if (key == "v") {
      double val[7];
      int n = P.numbers(p, end, val, 7, "vertex record");
      if (n != 3 && n != 4 && n != 6 && n != 7)
        P.fail("vertex record has " + std::to_string(n) +
               " values; expected x y z, x y z w, x y z r g b or x y z r g b a");
      for (int k = 0; k < 3; ++k)
        if (!std::isfinite(val[k])) P.fail("vertex " + std::to_string(positions.size() / 3 + 1) + " has a non-finite coordinate");
      positions.insert(positions.end(), val, val + 3);
      if (n >= 6) {
        for (int k = 3; k < 6; ++k)
          if (!std::isfinite(val[k]) || val[k] < 0) P.fail("vertex color is negative or not finite");
        colors.insert(colors.end(), val + 3, val + 6);
        if (!first_colored_line) first_colored_line = P.line;
      } else {
        colors.insert(colors.end(), {-1.0, -1.0, -1.0});
        if (!first_plain_line) first_plain_line = P.line;
      }
    } else if (key == "vn") {
      double val[3];
      int n = P.numbers(p, end, val, 3, "normal record");
      if (n != 3) P.fail("normal record has " + std::to_string(n) + " values; expected 3");
      for (double x : val)
        if (!std::isfinite(x)) P.fail("normal has a non-finite component");
      normals.insert(normals.end(), val, val + 3);
    } else if (key == "f") {
      poly_v.clear();
      poly_n.clear();
      const long nv = long(positions.size() / 3), nn = long(normals.size() / 3);
      for (;;) {
        ObjParser::skip_blanks(p, end);
        if (p >= end || *p == '#') break;
        long v = 0, t = 0, vn = 0;
        bool has_v = P.index(p, end, v, "vertex");
        if (!has_v) P.fail("face corner '" + ObjParser::token_at(p, end) + "' has no vertex index");
        bool has_n = false;
        if (p < end && *p == '/') {
          ++p;
          P.index(p, end, t, "texture");
          if (p < end && *p == '/') {
            ++p;
            has_n = P.index(p, end, vn, "normal");
          }
        }
        if (p < end && !is_blank(*p) && *p != '#')
          P.fail("malformed face corner '" + ObjParser::token_at(p, end) + "'");
        auto resolve = [&](long idx, long count, std::vector<std::pair<long, long>>& forward, const char* what) -> int {
          if (idx == 0) P.fail(std::string("face ") + what + " index 0 (OBJ indices start at 1)");
          if (idx < 0) {
            if (-idx > count)
              P.fail(std::string("relative face ") + what + " index " + std::to_string(idx) + " reaches before the first " + what +
                     " (" + std::to_string(count) + " defined so far)");
            return int(count + idx);
          }
          if (idx > count) {
            if (idx > long(std::numeric_limits<int>::max()))
              P.fail(std::string("face ") + what + " index " + std::to_string(idx) + " is out of range");
            forward.emplace_back(idx, P.line);
          }
          return int(idx - 1);
        };
        poly_v.push_back(resolve(v, nv, forward_v, "vertex"));
        poly_n.push_back(has_n ? resolve(vn, nn, forward_n, "normal") : -1);
      }
      if (poly_v.size() < 3) P.fail("face has " + std::to_string(poly_v.size()) + " corners; at least 3 are needed");
      for (std::size_t k = 1; k + 1 < poly_v.size(); ++k) {
        for (std::size_t c : {std::size_t(0), k, k + 1}) {
          corner_v.push_back(poly_v[c]);
          corner_n.push_back(poly_n[c]);
          (poly_n[c] >= 0 ? any_corner_normal : any_corner_without_normal) = true;
        }
      }
    } else {
      // vt, vp, mtllib, usemtl, o, g, s, l, p and curve/surface records carry nothing the
      // triangle mesh keeps; a .mtl file is never opened. Anything that is not a keyword at
      // all (binary data, a stray number) is an error.
      const bool keyword = std::isalpha(static_cast<unsigned char>(key[0])) &&
                           std::all_of(key.begin(), key.end(), [](char c) { return std::isalnum(static_cast<unsigned char>(c)) || c == '_'; });
      if (!keyword)
          P.fail("unexpected text '" + ObjParser::token_at(kw, end) + "' where a record keyword was expected");
    }
    p = next;
  }

  const long nv = long(positions.size() / 3), nn = long(normals.size() / 3);
  for (auto [idx, line] : forward_v)
    if (idx > nv) {
      P.line = line;
      P.fail("face vertex index " + std::to_string(idx) + " is out of range (" + std::to_string(nv) + " vertices)");
    }
  for (auto [idx, line] : forward_n)
    if (idx > nn) {
      P.line = line;
      P.fail("face normal index " + std::to_string(idx) + " is out of range (" + std::to_string(nn) + " normals)");
    }
  if (corner_v.empty())
    throw IOError("OBJ file '" + name + "' holds no faces (" + std::to_string(nv) + " vertices); a mesh needs at least one face.");

  Mesh mesh;
  mesh.V = Eigen::Map<const MatX3d>(positions.data(), nv, 3);
  mesh.F = Eigen::Map<const MatX3i>(corner_v.data(), Eigen::Index(corner_v.size() / 3), 3);
  if (first_colored_line && !first_plain_line) {
    mesh.colors = Eigen::Map<const MatX3d>(colors.data(), nv, 3);
    if (mesh.colors.maxCoeff() > 1.0) mesh.colors /= 255.0;
  }
  if (options.read_normals && any_corner_normal && !any_corner_without_normal) {
    // A vertex may be referenced with several normals (hard edges): average them.
    mesh.N = MatX3d::Zero(nv, 3);
    for (std::size_t c = 0; c < corner_v.size(); ++c) {
      Eigen::Map<const Eigen::RowVector3d> n(normals.data() + 3 * std::size_t(corner_n[c]));
      double len = n.norm();
      if (len > 0) mesh.N.row(corner_v[c]) += n / len;
    }
    for (Eigen::Index i = 0; i < mesh.N.rows(); ++i) {
      double len = mesh.N.row(i).norm();
      if (len > 0) mesh.N.row(i) /= len;
    }
  }
  if (options.weld) {
    weld_vertices(mesh, options.weld_tolerance_m);
    if (mesh.num_faces() == 0)
      throw IOError("OBJ file '" + name + "': every face collapsed when welding vertices closer than " +
                    std::to_string(options.weld_tolerance_m) + " m.");
  }
  return mesh;
}

namespace {
void append_number(std::string& out, double x) {
  char buf[32];
  auto r = std::to_chars(buf, buf + sizeof buf, x);
  out.append(buf, r.ptr);
}
}  // namespace

std::string format_obj(const Mesh& mesh) {
  validate(mesh, "mesh to write as OBJ");
  const bool normals = mesh.N.rows() == mesh.num_vertices() && mesh.num_vertices() > 0;
  const bool colors = mesh.colors.rows() == mesh.num_vertices() && mesh.num_vertices() > 0;
  std::string out;
  out.reserve(std::size_t(mesh.num_vertices()) * (normals ? 80 : 40) + std::size_t(mesh.num_faces()) * 32);
  out += "# written by oakink\n";
  for (int i = 0; i < mesh.num_vertices(); ++i) {
    out += "v";
    for (int k = 0; k < 3; ++k) {
      out += ' ';
      append_number(out, mesh.V(i, k));
    }
    if (colors)
      for (int k = 0; k < 3; ++k) {
        out += ' ';
        append_number(out, mesh.colors(i, k));
      }
    out += '\n';
  }
  if (normals)
    for (int i = 0; i < mesh.num_vertices(); ++i) {
      out += "vn";
      for (int k = 0; k < 3; ++k) {
        out += ' ';
        append_number(out, mesh.N(i, k));
      }
      out += '\n';
    }
  for (int f = 0; f < mesh.num_faces(); ++f) {
    out += "f";
    for (int k = 0; k < 3; ++k) {
      std::string idx = std::to_string(mesh.F(f, k) + 1);
      out += ' ';
      out += idx;
      if (normals) {
        out += "//";
        out += idx;
      }
    }
    out += '\n';
  }
  return out;
}

}  // namespace oakink::geom
