#include "oakink/hand/regions.hpp"

#include <cmath>
#include <filesystem>
#include <fstream>
#include <iomanip>
#include <sstream>

#include "oakink/core/errors.hpp"
#include "oakink/core/files.hpp"

namespace oakink::hand {
namespace fs = std::filesystem;

const std::array<std::vector<int>, kNumRegions>& region_anchors() {
  static const std::array<std::vector<int>, kNumRegions> map{{{0},
                                                              {1},
                                                              {2, 3, 4},
                                                              {7},
                                                              {8},
                                                              {9, 10, 11},
                                                              {13},
                                                              {14},
                                                              {15, 16, 17},
                                                              {20},
                                                              {21},
                                                              {22, 23, 24},
                                                              {27},
                                                              {28},
                                                              {29, 30, 31},
                                                              {5, 12, 18, 25},
                                                              {6, 19, 26}}};
  return map;
}

int anchor_region(int anchor) {
  if (anchor < 0 || anchor >= kNumAnchors)
    throw InvalidInputError("anchor " + std::to_string(anchor) + " is outside 0..31.");
  static const std::array<int, kNumAnchors> inv = [] {
    std::array<int, kNumAnchors> a{};
    for (int r = 0; r < kNumRegions; ++r)
      for (int k : region_anchors()[r]) a[k] = r;
    return a;
  }();
  return inv[anchor];
}

const std::string& region_name(int region) {
  static const std::array<std::string, kNumRegions> names = [] {
    std::array<std::string, kNumRegions> n;
    const char* fingers[5] = {"thumb", "index", "middle", "ring", "little"};
    const char* segs[3] = {"proximal", "middle", "distal"};
    for (int f = 0; f < 5; ++f)
      for (int s = 0; s < 3; ++s) n[3 * f + s] = std::string(fingers[f]) + " " + segs[s];
    n[15] = "palm distal";
    n[16] = "palm proximal";
    return n;
  }();
  if (region < 0 || region >= kNumRegions)
    throw InvalidInputError("region " + std::to_string(region) + " is outside 0..16.");
  return names[region];
}

bool is_tip_region(int region) { return region < 15 && region % 3 == 2; }

namespace {
void require_anchors(const HandModel& m) {
  if (int(m.anchor_vertices.size()) != kNumAnchors || int(m.anchor_weights.size()) != kNumAnchors)
    throw InvalidInputError("hand model '" + m.name + "' has no anchors (expected 32); load them with load_region_assets().");
}
}  // namespace

namespace {
template <class T>
void anchors_of(const HandModel& m, const T* verts, T* out) {
  require_anchors(m);
  for (int a = 0; a < kNumAnchors; ++a) {
    const auto& id = m.anchor_vertices[a];
    const T w1 = T(m.anchor_weights[a][0]), w2 = T(m.anchor_weights[a][1]);
    for (int c = 0; c < 3; ++c) {
      const T v0 = verts[3 * id[0] + c];
      out[3 * a + c] = v0 + w1 * (verts[3 * id[1] + c] - v0) + w2 * (verts[3 * id[2] + c] - v0);
    }
  }
}
}  // namespace

void anchor_positions(const HandModel& m, const double* verts, double* out) { anchors_of(m, verts, out); }
void anchor_positions(const HandModel& m, const float* verts, float* out) { anchors_of(m, verts, out); }

void add_anchor_gradient(const HandModel& m, const double* ga, double* gv) {
  require_anchors(m);
  for (int a = 0; a < kNumAnchors; ++a) {
    const auto& id = m.anchor_vertices[a];
    const double w1 = m.anchor_weights[a][0], w2 = m.anchor_weights[a][1];
    for (int c = 0; c < 3; ++c) {
      gv[3 * id[0] + c] += (1 - w1 - w2) * ga[3 * a + c];
      gv[3 * id[1] + c] += w1 * ga[3 * a + c];
      gv[3 * id[2] + c] += w2 * ga[3 * a + c];
    }
  }
}

RowMatXd anchor_positions(const HandModel& m, const RowMatXd& verts) {
  if (verts.rows() != m.num_vertices() || verts.cols() != 3)
    throw InvalidInputError("anchor_positions: vertices are " + std::to_string(verts.rows()) + " x " +
                            std::to_string(verts.cols()) + ", expected " + std::to_string(m.num_vertices()) + " x 3.");
  RowMatXd out(kNumAnchors, 3);
  anchor_positions(m, verts.data(), out.data());
  return out;
}

void anchor_jacobian_rows(const HandModel& m, const RowMatXd& d_verts, int a, Eigen::Ref<RowMatXd> rows) {
  const auto& id = m.anchor_vertices[std::size_t(a)];
  const double w1 = m.anchor_weights[std::size_t(a)][0], w2 = m.anchor_weights[std::size_t(a)][1];
  for (int c = 0; c < 3; ++c)
    rows.row(c) = (1 - w1 - w2) * d_verts.row(3 * id[0] + c) + w1 * d_verts.row(3 * id[1] + c) +
                  w2 * d_verts.row(3 * id[2] + c);
}

RowMatXd anchor_jacobian(const HandModel& m, const RowMatXd& d_verts) {
  require_anchors(m);
  if (d_verts.rows() != 3 * m.num_vertices())
    throw InvalidInputError("anchor_jacobian: vertex Jacobian has " + std::to_string(d_verts.rows()) +
                            " rows, expected " + std::to_string(3 * m.num_vertices()) + ".");
  RowMatXd J(3 * kNumAnchors, d_verts.cols());
  for (int a = 0; a < kNumAnchors; ++a) anchor_jacobian_rows(m, d_verts, a, J.middleRows(3 * a, 3));
  return J;
}

namespace {

std::vector<std::vector<double>> read_table(const fs::path& path, int columns, int expected_rows) {
  std::istringstream f(read_file(path.string()));
  std::vector<std::vector<double>> rows;
  std::string line;
  int lineno = 0;
  while (std::getline(f, line)) {
    ++lineno;
    for (char& ch : line)
      if (ch == ',' || ch == '\t' || ch == '\r') ch = ' ';
    std::istringstream s(line);
    std::vector<double> vals;
    double v;
    while (s >> v) vals.push_back(v);
    if (!s.eof()) throw IOError(path.string() + " line " + std::to_string(lineno) + ": not a number.");
    if (vals.empty()) continue;
    if (int(vals.size()) != columns)
      throw IOError(path.string() + " line " + std::to_string(lineno) + ": " + std::to_string(vals.size()) +
                    " values, expected " + std::to_string(columns) + ".");
    rows.push_back(std::move(vals));
  }
  if (expected_rows > 0 && int(rows.size()) != expected_rows)
    throw IOError(path.string() + ": " + std::to_string(rows.size()) + " rows, expected " +
                  std::to_string(expected_rows) + ".");
  return rows;
}

int as_index(double v, const fs::path& path, int row, int num_vertices, const char* what) {
  if (v != std::floor(v) || v < 0 || (num_vertices > 0 && v >= num_vertices))
    throw IOError(path.string() + " line " + std::to_string(row + 1) + ": " + what + " " + std::to_string(v) +
                  " is not an integer in [0, " + (num_vertices > 0 ? std::to_string(num_vertices) : "#V") + ").");
  return int(v);
}

}  // namespace

RegionAssets load_region_assets(const std::string& dir_in, int num_vertices) {
  fs::path dir(dir_in);
  if (!fs::exists(dir / "face_vertex_idx.txt") && fs::exists(dir / "anchor" / "face_vertex_idx.txt")) dir /= "anchor";
  RegionAssets a;
  const fs::path fv = dir / "face_vertex_idx.txt", aw = dir / "anchor_weight.txt",
                 ma = dir / "merged_vertex_assignment.txt";
  const auto idx = read_table(fv, 3, kNumAnchors);
  for (int r = 0; r < kNumAnchors; ++r)
    a.anchor_vertices.push_back({as_index(idx[r][0], fv, r, num_vertices, "vertex id"),
                                 as_index(idx[r][1], fv, r, num_vertices, "vertex id"),
                                 as_index(idx[r][2], fv, r, num_vertices, "vertex id")});
  const auto w = read_table(aw, 2, kNumAnchors);
  for (int r = 0; r < kNumAnchors; ++r) {
    if (!std::isfinite(w[r][0]) || !std::isfinite(w[r][1]))
      throw IOError(aw.string() + " line " + std::to_string(r + 1) + ": non-finite weight.");
    a.anchor_weights.push_back({w[r][0], w[r][1]});
  }
  const auto reg = read_table(ma, 1, num_vertices);
  for (int r = 0; r < int(reg.size()); ++r) {
    const double v = reg[r][0];
    if (v != std::floor(v) || v < 0 || v >= kNumRegions)
      throw IOError(ma.string() + " line " + std::to_string(r + 1) + ": region " + std::to_string(v) +
                    " is not an integer in 0..16.");
    a.vertex_regions.push_back(int(v));
  }
  return a;
}

void apply_region_assets(HandModel& m, const RegionAssets& a) {
  const int V = m.num_vertices();
  if (int(a.vertex_regions.size()) != V)
    throw InvalidInputError("region assets assign " + std::to_string(a.vertex_regions.size()) +
                            " vertices, but the model has " + std::to_string(V) + ".");
  for (const auto& t : a.anchor_vertices)
    for (int v : t)
      if (v < 0 || v >= V)
        throw InvalidInputError("region assets name vertex " + std::to_string(v) + ", outside the model's [0, " +
                                std::to_string(V) + ").");
  m.anchor_vertices = a.anchor_vertices;
  m.anchor_weights = a.anchor_weights;
  m.vertex_regions = a.vertex_regions;
}

void save_region_assets(const std::string& dir_in, const HandModel& m) {
  require_anchors(m);
  const fs::path dir(dir_in);
  fs::create_directories(dir);
  std::ofstream fv(dir / "face_vertex_idx.txt"), aw(dir / "anchor_weight.txt"), ma(dir / "merged_vertex_assignment.txt");
  if (!fv || !aw || !ma) throw IOError("cannot write region assets into " + dir.string() + ".");
  aw << std::setprecision(17);
  for (int a = 0; a < kNumAnchors; ++a) {
    fv << m.anchor_vertices[a][0] << ' ' << m.anchor_vertices[a][1] << ' ' << m.anchor_vertices[a][2] << '\n';
    aw << m.anchor_weights[a][0] << ' ' << m.anchor_weights[a][1] << '\n';
  }
  for (int r : m.vertex_regions) ma << r << '\n';
}

}  // namespace oakink::hand
