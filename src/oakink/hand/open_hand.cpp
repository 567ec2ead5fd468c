#include "oakink/hand/open_hand.hpp"

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <map>
#include <mutex>
#include <queue>
#include <unordered_map>

#include "oakink/core/errors.hpp"
#include "oakink/hand/anatomy.hpp"
#include "oakink/hand/layer.hpp"
#include "oakink/hand/regions.hpp"

namespace oakink::hand {
namespace {

using Vec3 = Eigen::Vector3d;
using Member = Eigen::Matrix<double, 6, 1>;  // membership: palm, thumb, index, middle, ring, little

constexpr double kPi = 3.14159265358979323846;

// Anatomical directions in MANO's right-hand frame.
const Vec3 kDistal(-1, 0, 0), kDorsal(0, 1, 0), kRadial(0, 0, 1);
// Wrist joint, where MANO's right hand has it.
const Vec3 kWrist(0.095, 0.006, 0.006);

// Point from anatomical coordinates relative to the wrist: a distal, b dorsal, c radial (m).
Vec3 anat(double a, double b, double c) { return kWrist + a * kDistal + b * kDorsal + c * kRadial; }
Vec3 anat_dir(double a, double b, double c) { return (a * kDistal + b * kDorsal + c * kRadial).normalized(); }

double smoothstep(double x) {  // 0 for x <= -1, 1 for x >= 1, C1 cubic between
  const double s = std::clamp(0.5 * (x + 1.0), 0.0, 1.0);
  return s * s * (3.0 - 2.0 * s);
}

// ---------------------------------------------------------------------------------------
// Skeleton design.

struct Finger {
  int member;            // membership slot 1..5
  int order;             // CPF finger order: thumb 0, index 1, middle 2, ring 3, little 4
  std::array<int, 3> joints;  // MANO joint ids of the three bones (first joint moves bone 0)
  Vec3 p[4];             // chain points: joint 0, joint 1, joint 2, tip
  Vec3 d[3];             // bone directions
  double len[3];         // bone lengths (last: joint 2 to the tip)
  double rl[4], ru[4];   // lateral / dorsal radii at p[0..3] (m)
  double h[3];           // skinning blend half-widths at the three joints (m)
  Vec3 up;               // cross-section "up" (dorsal; thumb: nail direction)
  double knot(int i) const { return i == 0 ? 0.0 : i == 1 ? len[0] : i == 2 ? len[0] + len[1] : len[0] + len[1] + len[2]; }
  double total() const { return len[0] + len[1] + len[2]; }
  // Point, tangent and radii at arc length s along the chain.
  Vec3 center(double s) const {
    if (s <= 0) return p[0] + s * d[0];
    for (int i = 0; i < 3; ++i)
      if (s <= knot(i + 1) || i == 2) return p[i] + (s - knot(i)) * d[i];
    return p[3];
  }
  Vec3 tangent(double s) const {
    const double eps = 1e-9;
    for (int i = 1; i < 3; ++i)
      if (std::abs(s - knot(i)) < eps) return (d[i - 1] + d[i]).normalized();
    for (int i = 0; i < 3; ++i)
      if (s < knot(i + 1)) return d[i];
    return d[2];
  }
  void radii(double s, double& a, double& b) const {
    s = std::clamp(s, 0.0, total());
    int i = 0;
    while (i < 2 && s > knot(i + 1)) ++i;
    const double t = (s - knot(i)) / (knot(i + 1) - knot(i));
    a = rl[i] + t * (rl[i + 1] - rl[i]);
    b = ru[i] + t * (ru[i + 1] - ru[i]);
  }
  // Arc-length coordinate of the closest chain point (negative before joint 0, > total past the tip).
  double project(const Vec3& x, double* dist = nullptr) const {
    double best = 1e300, bs = 0;
    for (int i = 0; i < 3; ++i) {
      const double t = (x - p[i]).dot(d[i]);
      const double tc = std::clamp(t, i == 0 ? -1e9 : 0.0, i == 2 ? 1e9 : len[i]);
      const double dd = (x - (p[i] + tc * d[i])).squaredNorm();
      if (dd < best) best = dd, bs = knot(i) + tc;
    }
    if (dist) *dist = std::sqrt(best);
    return bs;
  }
};

struct Skeleton {
  std::array<Finger, 5> fingers;  // by member slot - 1: thumb, index, middle, ring, little
  Mat16x3 joints;
};

Finger make_finger(int member, int order, std::array<int, 3> joints, Vec3 base, std::array<Vec3, 3> dirs,
                   std::array<double, 3> len, std::array<double, 4> rl, std::array<double, 4> ru, Vec3 up) {
  Finger f;
  f.member = member;
  f.order = order;
  f.joints = joints;
  f.p[0] = base;
  for (int i = 0; i < 3; ++i) {
    f.d[i] = dirs[i].normalized();
    f.len[i] = len[i];
    f.p[i + 1] = f.p[i] + len[i] * f.d[i];
  }
  for (int i = 0; i < 4; ++i) f.rl[i] = 1.04 * rl[i], f.ru[i] = 1.04 * ru[i];
  // Blend half-widths: a smoothstep of half-width h has slope 0.75 / h; the palmar skin at
  // distance r below a joint bent by 90 degrees does not fold while that slope stays under
  // 0.5 / r, i.e. h > 1.5 r. The MCP also carries the palm's thickness below the finger.
  f.h[0] = 2.8 * f.ru[0];
  f.h[1] = 1.7 * f.ru[1];
  f.h[2] = 1.7 * f.ru[2];
  f.up = up.normalized();
  return f;
}

Skeleton design_skeleton() {
  Skeleton s;
  // Bone lengths follow adult anthropometry (phalanx length ratios after Buchholz et al.
  // 1992) scaled to a wrist-to-middle-tip length of about 18.6 cm; the fingers splay a little.
  const Vec3 up = kDorsal;
  s.fingers[1] = make_finger(2, 1, {1, 2, 3}, anat(0.083, -0.003, 0.0245),
                             {anat_dir(1, 0, 0.07), anat_dir(1, 0, 0.06), anat_dir(1, 0, 0.05)}, {0.043, 0.025, 0.0215},
                             {0.0090, 0.0084, 0.0075, 0.0066}, {0.0082, 0.0076, 0.0066, 0.0056}, up);
  s.fingers[2] = make_finger(3, 2, {4, 5, 6}, anat(0.087, -0.002, 0.001),
                             {anat_dir(1, 0, 0.0), anat_dir(1, 0, 0.0), anat_dir(1, 0, 0.0)}, {0.047, 0.029, 0.0235},
                             {0.0093, 0.0088, 0.0078, 0.0068}, {0.0084, 0.0079, 0.0068, 0.0058}, up);
  s.fingers[3] = make_finger(4, 3, {10, 11, 12}, anat(0.081, -0.004, -0.0205),
                             {anat_dir(1, 0, -0.07), anat_dir(1, 0, -0.06), anat_dir(1, 0, -0.05)}, {0.044, 0.028, 0.0225},
                             {0.0087, 0.0082, 0.0073, 0.0064}, {0.0079, 0.0074, 0.0064, 0.0054}, up);
  s.fingers[4] = make_finger(5, 4, {7, 8, 9}, anat(0.071, -0.008, -0.0405),
                             {anat_dir(1, 0, -0.16), anat_dir(1, 0, -0.14), anat_dir(1, 0, -0.12)}, {0.035, 0.021, 0.0205},
                             {0.0077, 0.0072, 0.0064, 0.0056}, {0.0070, 0.0065, 0.0057, 0.0049}, up);
  // Thumb: CMC inside the thenar eminence; metacarpal, proximal and distal phalanx.
  s.fingers[0] = make_finger(1, 0, {13, 14, 15}, anat(0.021, -0.011, 0.019),
                             {anat_dir(0.78, -0.26, 0.56), anat_dir(0.85, -0.22, 0.45), anat_dir(0.89, -0.20, 0.38)},
                             {0.045, 0.033, 0.029}, {0.0145, 0.0108, 0.0102, 0.0088},
                             {0.0125, 0.0096, 0.0088, 0.0074}, (kDorsal + kRadial));
  s.fingers[0].h[0] = 0.026;
  s.fingers[0].h[1] = 0.013;
  s.joints.row(0) = kWrist.transpose();
  for (const Finger& f : s.fingers)
    for (int i = 0; i < 3; ++i) s.joints.row(f.joints[i]) = f.p[i].transpose();
  return s;
}

// ---------------------------------------------------------------------------------------
// Control cage.

struct Cage {
  std::vector<Vec3> P;
  std::vector<Member> M;
  std::vector<std::array<int, 4>> Q;
  int add(const Vec3& p, const Member& m) {
    P.push_back(p);
    M.push_back(m);
    return int(P.size()) - 1;
  }
};

Member slot(int i) {
  Member m = Member::Zero();
  m[i] = 1;
  return m;
}

// Cross-section frame transported along a chain.
struct RingFrame {
  Vec3 e1, e2;
};
RingFrame transport(const RingFrame& prev, const Vec3& t) {
  RingFrame r;
  r.e1 = (prev.e1 - prev.e1.dot(t) * t).normalized();
  r.e2 = prev.e2 - prev.e2.dot(t) * t;
  r.e2 = (r.e2 - r.e2.dot(r.e1) * r.e1).normalized();
  return r;
}

// Ellipse point: direction theta in the (e1, e2) frame scaled to the ellipse with semi-axes
// (rl along lat, ru along up).
Vec3 ring_point(const Vec3& c, const RingFrame& fr, double theta, const Vec3& lat, const Vec3& upv, double rl,
                double ru) {
  const Vec3 dir = std::cos(theta) * fr.e1 + std::sin(theta) * fr.e2;
  const double x = dir.dot(lat), y = dir.dot(upv);
  const double r = 1.0 / std::sqrt((x * x) / (rl * rl) + (y * y) / (ru * ru));
  return c + r * dir;
}

constexpr double kCageInflate = 1.11;  // Catmull-Clark shrinks an 8-sided ring to ~0.9 of its radius
constexpr double kThumbSocket = 0.78;  // where the thumb tube leaves the palm (fraction of the metacarpal)

// Builds the finger tube from a socket loop (8 cage vertex ids, theta = 45 deg * k in the
// frame fr0) to a closed tip.
void build_tube(Cage& cage, const Finger& f, const std::array<int, 8>& socket, RingFrame fr,
                const std::vector<std::pair<double, double>>& rings) {
  std::array<int, 8> prev = socket;
  for (const auto& [s, scale] : rings) {
    const Vec3 t = f.tangent(s);
    fr = transport(fr, t);
    const Vec3 upv = (f.up - f.up.dot(t) * t).normalized();
    const Vec3 lat = t.cross(upv).dot(kRadial) >= 0 ? Vec3(t.cross(upv)) : Vec3(-t.cross(upv));
    double rl, ru;
    f.radii(s, rl, ru);
    std::array<int, 8> cur;
    for (int k = 0; k < 8; ++k)
      cur[k] = cage.add(ring_point(f.center(s), fr, k * kPi / 4, lat, upv, kCageInflate * scale * rl,
                                   kCageInflate * scale * ru),
                        slot(f.member));
    for (int k = 0; k < 8; ++k) cage.Q.push_back({prev[k], prev[(k + 1) % 8], cur[(k + 1) % 8], cur[k]});
    prev = cur;
  }
  // Tip cap: a 2 x 2 patch around a centre vertex just beyond the tip.
  const int c = cage.add(f.p[3] + 0.0025 * f.d[2], slot(f.member));
  for (int k = 0; k < 8; k += 2) cage.Q.push_back({c, prev[k], prev[k + 1], prev[(k + 2) % 8]});
}

Cage build_cage(const Skeleton& sk) {
  Cage cage;
  constexpr int NW = 11, NL = 5, NT = 2;
  // Grid point ids of the palm block's surface, created on demand.
  std::map<std::array<int, 3>, int> id;
  // Socket assignment on the distal face: column w belongs to finger (little, ring, middle, index).
  const int socket_finger[4] = {4, 3, 2, 1};  // index into sk.fingers
  auto distal_col_finger = [&](int w) { return socket_finger[w / 3]; };
  auto is_finger_patch = [&](int w, int t) { return w % 3 != 2 && t >= 0 && t < NT; };  // cells 3k, 3k+1
  auto is_thumb_patch = [&](int l, int t) { return (l == 1 || l == 2) && t >= 0 && t < NT; };

  // Palm shape: distal coordinate per row (fraction towards the knuckles), lateral and
  // dorsal/palmar profiles.
  const double a_wrist = -0.022;
  const double frac_a[NL + 1] = {0.0, 0.25, 0.50, 0.72, 0.87, 1.0};
  const double frac_c[NL + 1] = {0.0, 0.50, 0.80, 0.95, 1.0, 1.0};
  auto socket_point = [&](int w, int t) {
    const Finger& f = sk.fingers[distal_col_finger(w)];
    const int i = w % 3;
    const double theta = std::atan2(double(t - 1), double(i - 1));
    // Socket ring around the MCP, tilted: palmar side more distal (the finger crease).
    const Vec3 t0 = f.d[0];
    const Vec3 upv = (f.up - f.up.dot(t0) * t0).normalized();
    const Vec3 lat = t0.cross(upv).dot(kRadial) >= 0 ? Vec3(t0.cross(upv)) : Vec3(-t0.cross(upv));
    RingFrame fr{lat, upv};
    Vec3 p = ring_point(f.p[0] + 0.003 * t0, fr, theta, lat, upv, kCageInflate * 0.95 * f.rl[0],
                        kCageInflate * 1.10 * f.ru[0]);
    p += -0.0065 * std::sin(theta) * t0;
    return p;
  };
  // Lateral coordinate of column w at the knuckles (from the sockets) and at the wrist.
  auto c_knuckle = [&](int w) { return (socket_point(w, 1) - kWrist).dot(kRadial); };
  auto a_knuckle = [&](int w) { return (socket_point(w, 1) - kWrist).dot(kDistal); };
  auto c_wrist = [&](int w) { return -0.031 + 0.058 * double(w) / NW; };
  const Finger& th = sk.fingers[0];
  auto thumb_frame = [&]() {
    RingFrame fr;
    fr.e1 = (kDistal - kDistal.dot(th.d[0]) * th.d[0]).normalized();
    fr.e2 = kDorsal - kDorsal.dot(th.d[0]) * th.d[0];
    fr.e2 = (fr.e2 - fr.e2.dot(fr.e1) * fr.e1).normalized();
    return fr;
  };
  // The thumb leaves the palm just before its MCP: the metacarpal and the CMC lie inside
  // the thenar eminence, which is part of the palm block (bulging radially and palmarly).
  const double thumb_socket_s = kThumbSocket * th.len[0];
  auto thumb_socket_point = [&](int l, int t) {
    const int i = l - 1;
    const double theta = std::atan2(double(t - 1), double(i - 1));
    const RingFrame fr = thumb_frame();
    const Vec3 t0 = th.d[0];
    const Vec3 upv = (th.up - th.up.dot(t0) * t0).normalized();
    const Vec3 lat = t0.cross(upv);
    double rl, ru;
    th.radii(thumb_socket_s, rl, ru);
    return ring_point(th.center(thumb_socket_s), fr, theta, lat, upv, kCageInflate * 1.2 * rl, kCageInflate * 1.2 * ru);
  };
  auto palm_point = [&](int w, int l, int t) -> Vec3 {
    if (l == NL) return socket_point(w, t);
    if (w == NW && (l >= 1 && l <= 3)) return thumb_socket_point(l, t);
    const double fa = frac_a[l], fc = frac_c[l];
    const double a = a_wrist + fa * (a_knuckle(w) - a_wrist);
    double c = c_wrist(w) + fc * (c_knuckle(w) - c_wrist(w));
    // Dorsal and palmar surfaces: a slight arch across the back; thenar and hypothenar pads.
    const double u = double(w) / NW;  // 0 ulnar .. 1 radial
    const double arch = 0.003 * (1.0 - std::pow(2.0 * u - 1.0, 2));
    const double b_top = 0.018 + fa * (0.011 - 0.018) + arch;
    double b_bot = -0.018 + fa * (-0.0125 + 0.018);
    const double prox = std::exp(-std::pow((fa - 0.35) / 0.3, 2));
    b_bot -= 0.007 * prox * std::exp(-std::pow((u - 0.85) / 0.22, 2));  // thenar
    b_bot -= 0.004 * prox * std::exp(-std::pow((u - 0.1) / 0.2, 2));   // hypothenar
    b_bot += 0.0015 * std::exp(-std::pow((u - 0.45) / 0.2, 2)) * std::exp(-std::pow((fa - 0.6) / 0.25, 2));
    double b = t == 0 ? b_bot : t == NT ? b_top : 0.5 * (b_top + b_bot);
    double aa = a;
    if (t == 1 && (w == 0 || w == NW)) c += (w == 0 ? -1.0 : 1.0) * 0.005;
    if (w == 0 || w == NW) c += (w == 0 ? -1.0 : 1.0) * 0.001;
    if (l == 0 && w > 0 && w < NW && t == 1) aa -= 0.006;  // rounded wrist stump
    if (l == 0) aa -= 0.002;
    Vec3 p = anat(aa, b, c);
    if (w == NW && l == 0) p += 0.004 * kRadial - (t == 0 ? 0.003 : 0.0) * kDorsal;  // thenar towards the wrist
    return p;
  };
  auto gid = [&](int w, int l, int t) {
    const std::array<int, 3> key{w, l, t};
    auto it = id.find(key);
    if (it != id.end()) return it->second;
    Member m = slot(0);
    if (l == NL) m = slot(sk.fingers[distal_col_finger(w)].member);
    if (w == NW && l >= 1 && l <= 3) m = slot(sk.fingers[0].member);
    const int v = cage.add(palm_point(w, l, t), m);
    id[key] = v;
    return v;
  };
  // Block faces.
  for (int w = 0; w < NW; ++w)
    for (int t = 0; t < NT; ++t) {
      cage.Q.push_back({gid(w, 0, t), gid(w + 1, 0, t), gid(w + 1, 0, t + 1), gid(w, 0, t + 1)});
      if (!is_finger_patch(w, t)) cage.Q.push_back({gid(w, NL, t), gid(w + 1, NL, t), gid(w + 1, NL, t + 1), gid(w, NL, t + 1)});
    }
  for (int w = 0; w < NW; ++w)
    for (int l = 0; l < NL; ++l) {
      cage.Q.push_back({gid(w, l, 0), gid(w + 1, l, 0), gid(w + 1, l + 1, 0), gid(w, l + 1, 0)});
      cage.Q.push_back({gid(w, l, NT), gid(w + 1, l, NT), gid(w + 1, l + 1, NT), gid(w, l + 1, NT)});
    }
  for (int l = 0; l < NL; ++l)
    for (int t = 0; t < NT; ++t) {
      cage.Q.push_back({gid(0, l, t), gid(0, l + 1, t), gid(0, l + 1, t + 1), gid(0, l, t + 1)});
      if (!is_thumb_patch(l, t)) cage.Q.push_back({gid(NW, l, t), gid(NW, l + 1, t), gid(NW, l + 1, t + 1), gid(NW, l, t + 1)});
    }
  // Socket loops in theta order (theta = 45 deg * k): (i, t) = (2,1), (2,2), (1,2), (0,2), (0,1), (0,0), (1,0), (2,0).
  const int loop_i[8] = {2, 2, 1, 0, 0, 0, 1, 2}, loop_t[8] = {1, 2, 2, 2, 1, 0, 0, 0};
  for (int k4 = 0; k4 < 4; ++k4) {
    const Finger& f = sk.fingers[socket_finger[k4]];
    std::array<int, 8> sock;
    for (int k = 0; k < 8; ++k) sock[k] = gid(3 * k4 + loop_i[k], NL, loop_t[k]);
    const Vec3 t0 = f.d[0];
    const Vec3 upv = (f.up - f.up.dot(t0) * t0).normalized();
    const Vec3 lat = t0.cross(upv).dot(kRadial) >= 0 ? Vec3(t0.cross(upv)) : Vec3(-t0.cross(upv));
    const double L0 = f.len[0], L1 = f.len[1], L2 = f.len[2];
    build_tube(cage, f, sock, RingFrame{lat, upv},
               {{0.30 * L0, 1.0}, {0.68 * L0, 0.98}, {L0, 1.02}, {L0 + 0.5 * L1, 0.97}, {L0 + L1, 1.0},
                {L0 + L1 + 0.40 * L2, 0.98}, {L0 + L1 + 0.75 * L2, 0.86}});
  }
  {
    std::array<int, 8> sock;
    for (int k = 0; k < 8; ++k) sock[k] = gid(NW, 1 + loop_i[k], loop_t[k]);
    const double L0 = th.len[0], L1 = th.len[1], L2 = th.len[2];
    build_tube(cage, th, sock, thumb_frame(),
               {{L0, 1.0}, {L0 + 0.5 * L1, 0.97}, {L0 + L1, 1.0},
                {L0 + L1 + 0.40 * L2, 0.98}, {L0 + L1 + 0.75 * L2, 0.86}});
  }
  return cage;
}

// ---------------------------------------------------------------------------------------
// Mesh operations on quads.

std::uint64_t edge_key(int a, int b) {
  if (a > b) std::swap(a, b);
  return (std::uint64_t(std::uint32_t(a)) << 32) | std::uint32_t(b);
}

// Makes the orientation of all quads consistent (breadth-first over shared edges); throws
// ConsistencyError if the surface is not a closed 2-manifold.
void orient_quads(std::vector<std::array<int, 4>>& Q) {
  std::unordered_map<std::uint64_t, std::vector<int>> edge_faces;
  for (int f = 0; f < int(Q.size()); ++f)
    for (int k = 0; k < 4; ++k) edge_faces[edge_key(Q[f][k], Q[f][(k + 1) % 4])].push_back(f);
  for (const auto& [key, fs] : edge_faces)
    if (fs.size() != 2) throw ConsistencyError("open hand cage: an edge is used by " + std::to_string(fs.size()) + " faces, expected 2.");
  auto has_directed = [&](int f, int a, int b) {
    for (int k = 0; k < 4; ++k)
      if (Q[f][k] == a && Q[f][(k + 1) % 4] == b) return true;
    return false;
  };
  std::vector<char> done(Q.size(), 0);
  for (int seed = 0; seed < int(Q.size()); ++seed) {
    if (done[seed]) continue;
    std::queue<int> q;
    q.push(seed);
    done[seed] = 1;
    while (!q.empty()) {
      const int f = q.front();
      q.pop();
      for (int k = 0; k < 4; ++k) {
        const int a = Q[f][k], b = Q[f][(k + 1) % 4];
        for (int g : edge_faces[edge_key(a, b)]) {
          if (g == f || done[g]) continue;
          if (has_directed(g, a, b)) std::swap(Q[g][1], Q[g][3]);  // reverse g
          done[g] = 1;
          q.push(g);
        }
      }
    }
  }
}

// One Catmull-Clark step on a closed quad mesh, carrying a per-vertex attribute linearly.
void catmull_clark(std::vector<Vec3>& P, std::vector<Member>& M, std::vector<std::array<int, 4>>& Q) {
  const int nv = int(P.size()), nf = int(Q.size());
  std::unordered_map<std::uint64_t, int> edge_id;
  std::vector<std::array<int, 2>> ev;
  std::vector<std::array<int, 2>> ef;
  std::vector<std::array<int, 4>> fe(nf);
  for (int f = 0; f < nf; ++f)
    for (int k = 0; k < 4; ++k) {
      const int a = Q[f][k], b = Q[f][(k + 1) % 4];
      auto [it, fresh] = edge_id.emplace(edge_key(a, b), int(ev.size()));
      if (fresh) {
        ev.push_back({a, b});
        ef.push_back({f, -1});
      } else {
        ef[it->second][1] = f;
      }
      fe[f][k] = it->second;
    }
  const int ne = int(ev.size());
  std::vector<Vec3> fp(nf);
  std::vector<Member> fm(nf);
  for (int f = 0; f < nf; ++f) {
    fp[f] = 0.25 * (P[Q[f][0]] + P[Q[f][1]] + P[Q[f][2]] + P[Q[f][3]]);
    fm[f] = 0.25 * (M[Q[f][0]] + M[Q[f][1]] + M[Q[f][2]] + M[Q[f][3]]);
  }
  std::vector<Vec3> ep(ne);
  std::vector<Member> em(ne);
  for (int e = 0; e < ne; ++e) {
    ep[e] = 0.25 * (P[ev[e][0]] + P[ev[e][1]] + fp[ef[e][0]] + fp[ef[e][1]]);
    em[e] = 0.25 * (M[ev[e][0]] + M[ev[e][1]] + fm[ef[e][0]] + fm[ef[e][1]]);
  }
  std::vector<Vec3> Fsum(nv, Vec3::Zero()), Rsum(nv, Vec3::Zero());
  std::vector<Member> FMs(nv, Member::Zero()), RMs(nv, Member::Zero());
  std::vector<int> nfv(nv, 0), nev(nv, 0);
  for (int f = 0; f < nf; ++f)
    for (int k = 0; k < 4; ++k) {
      Fsum[Q[f][k]] += fp[f];
      FMs[Q[f][k]] += fm[f];
      nfv[Q[f][k]]++;
    }
  for (int e = 0; e < ne; ++e)
    for (int s = 0; s < 2; ++s) {
      const int v = ev[e][s];
      Rsum[v] += 0.5 * (P[ev[e][0]] + P[ev[e][1]]);
      RMs[v] += 0.5 * (M[ev[e][0]] + M[ev[e][1]]);
      nev[v]++;
    }
  std::vector<Vec3> P2(nv + ne + nf);
  std::vector<Member> M2(nv + ne + nf);
  for (int v = 0; v < nv; ++v) {
    const double n = nev[v];
    P2[v] = (Fsum[v] / nfv[v] + 2.0 * Rsum[v] / n + (n - 3.0) * P[v]) / n;
    M2[v] = (FMs[v] / nfv[v] + 2.0 * RMs[v] / n + (n - 3.0) * M[v]) / n;
  }
  for (int e = 0; e < ne; ++e) P2[nv + e] = ep[e], M2[nv + e] = em[e];
  for (int f = 0; f < nf; ++f) P2[nv + ne + f] = fp[f], M2[nv + ne + f] = fm[f];
  std::vector<std::array<int, 4>> Q2;
  Q2.reserve(4 * nf);
  for (int f = 0; f < nf; ++f)
    for (int k = 0; k < 4; ++k)
      Q2.push_back({Q[f][k], nv + fe[f][k], nv + ne + f, nv + fe[f][(k + 3) % 4]});
  P.swap(P2);
  M.swap(M2);
  Q.swap(Q2);
}

// Moves every vertex of a (subdivided) quad mesh to its Catmull-Clark limit position:
// (n^2 p + 4 sum(edge neighbours) + sum(diagonal neighbours)) / (n (n + 5)).
void to_limit(std::vector<Vec3>& P, const std::vector<std::array<int, 4>>& Q) {
  const int nv = int(P.size());
  std::vector<Vec3> E(nv, Vec3::Zero()), D(nv, Vec3::Zero());
  std::vector<int> n(nv, 0);
  for (const auto& q : Q)
    for (int k = 0; k < 4; ++k) {
      const int v = q[k];
      E[v] += 0.5 * (P[q[(k + 1) % 4]] + P[q[(k + 3) % 4]]);  // each edge neighbour is seen from two faces
      D[v] += P[q[(k + 2) % 4]];
      n[v]++;
    }
  std::vector<Vec3> L(nv);
  for (int v = 0; v < nv; ++v) {
    const double k = n[v];
    L[v] = (k * k * P[v] + 4.0 * E[v] + D[v]) / (k * (k + 5.0));
  }
  P.swap(L);
}

// ---------------------------------------------------------------------------------------
// Geometry helpers.

// Closest point on triangle (a, b, c) to p as barycentrics (1 - v - w, v, w) (Ericson).
Eigen::Vector2d closest_on_triangle(const Vec3& p, const Vec3& a, const Vec3& b, const Vec3& c) {
  const Vec3 ab = b - a, ac = c - a, ap = p - a;
  const double d1 = ab.dot(ap), d2 = ac.dot(ap);
  if (d1 <= 0 && d2 <= 0) return {0, 0};
  const Vec3 bp = p - b;
  const double d3 = ab.dot(bp), d4 = ac.dot(bp);
  if (d3 >= 0 && d4 <= d3) return {1, 0};
  const double vc = d1 * d4 - d3 * d2;
  if (vc <= 0 && d1 >= 0 && d3 <= 0) return {d1 / (d1 - d3), 0};
  const Vec3 cp = p - c;
  const double d5 = ab.dot(cp), d6 = ac.dot(cp);
  if (d6 >= 0 && d5 <= d6) return {0, 1};
  const double vb = d5 * d2 - d1 * d6;
  if (vb <= 0 && d2 >= 0 && d6 <= 0) return {0, d2 / (d2 - d6)};
  const double va = d3 * d6 - d5 * d4;
  if (va <= 0 && (d4 - d3) >= 0 && (d5 - d6) >= 0) {
    const double w = (d4 - d3) / ((d4 - d3) + (d5 - d6));
    return {1 - w, w};
  }
  const double denom = 1.0 / (va + vb + vc);
  return {vb * denom, vc * denom};
}

// Deterministic uniform numbers in [0, 1) (independent of the standard library's distributions).
struct Rng {
  std::uint64_t s;
  explicit Rng(std::uint64_t seed) : s(seed * 6364136223846793005ULL + 1442695040888963407ULL) {}
  double uniform() {
    s ^= s >> 12, s ^= s << 25, s ^= s >> 27;
    return double((s * 2685821657736338717ULL) >> 11) * (1.0 / 9007199254740992.0);
  }
  double uniform(double lo, double hi) { return lo + (hi - lo) * uniform(); }
};

}  // namespace

const std::array<std::string, 10>& open_hand_shape_names() {
  static const std::array<std::string, 10> names{
      "size: +3.5% overall (about the wrist)",
      "palm width: +5% across the palm, fingers move apart",
      "finger length: +5% index, middle, ring and little fingers",
      "finger thickness: +6% finger girth",
      "thumb length: +6% thumb",
      "palm length: +5% wrist to knuckles, fingers move with it",
      "digit ratio: index +4% longer, ring -4% shorter",
      "little finger length: +7% little finger",
      "finger taper: fingertips up to 8% thinner",
      "palm thickness: +7% back-to-palm thickness"};
  return names;
}

HandModel build_open_hand(const OpenHandOptions& options) {
  if (options.subdivisions < 0 || options.subdivisions > 3)
    throw InvalidInputError("open hand subdivisions must be 0..3, got " + std::to_string(options.subdivisions) + ".");
  const Skeleton sk = design_skeleton();
  Cage cage = build_cage(sk);
  orient_quads(cage.Q);
  std::vector<Vec3> P = cage.P;
  std::vector<Member> M = cage.M;
  std::vector<std::array<int, 4>> Q = cage.Q;
  for (int l = 0; l < options.subdivisions; ++l) catmull_clark(P, M, Q);
  to_limit(P, Q);
  const int V = int(P.size());

  HandModel m;
  m.side = Side::Right;
  m.name = "oakink-open-hand-right";
  m.parents = {-1, 0, 1, 2, 0, 4, 5, 0, 7, 8, 0, 10, 11, 0, 13, 14};
  m.v_template.resize(V, 3);
  for (int v = 0; v < V; ++v) m.v_template.row(v) = P[v].transpose();

  // Triangles: split each quad along its shorter diagonal; outward orientation by volume.
  m.faces.resize(2 * Q.size(), 3);
  for (std::size_t f = 0; f < Q.size(); ++f) {
    const auto& q = Q[f];
    if ((P[q[0]] - P[q[2]]).squaredNorm() <= (P[q[1]] - P[q[3]]).squaredNorm()) {
      m.faces.row(2 * f) << q[0], q[1], q[2];
      m.faces.row(2 * f + 1) << q[0], q[2], q[3];
    } else {
      m.faces.row(2 * f) << q[0], q[1], q[3];
      m.faces.row(2 * f + 1) << q[1], q[2], q[3];
    }
  }
  double vol = 0;
  for (Eigen::Index f = 0; f < m.faces.rows(); ++f)
    vol += P[m.faces(f, 0)].dot(P[m.faces(f, 1)].cross(P[m.faces(f, 2)])) / 6.0;
  if (vol < 0)
    for (Eigen::Index f = 0; f < m.faces.rows(); ++f) std::swap(m.faces(f, 1), m.faces(f, 2));

  // Per-vertex arc-length coordinates along each finger.
  std::vector<std::array<double, 5>> lam(V);
  for (int v = 0; v < V; ++v)
    for (int f = 0; f < 5; ++f) lam[v][f] = sk.fingers[f].project(P[v]);

  // Skinning weights.
  const Finger& th = sk.fingers[0];
  const double thumb_socket_s = kThumbSocket * th.len[0];
  m.weights = RowMatXd::Zero(V, 16);
  for (int v = 0; v < V; ++v) {
    Eigen::Matrix<double, 1, 16> w = Eigen::Matrix<double, 1, 16>::Zero();
    // Finger part (membership m_f): the partition along that finger's chain. Palm part: the
    // same chains of the four fingers, mixed by lateral closeness to each finger (so the
    // distal palm bends with the nearest fingers smoothly; a chain gives the wrist alone
    // well before its MCP), and the thenar eminence following the thumb CMC in part.
    // The skin between the thumb socket and the palm (the first web, the thenar edge) does
    // not follow the thumb past its socket: its arc length is held at the socket's unless
    // the vertex is fully on the thumb (continuous in the membership).
    double lam_thumb = lam[v][0];
    if (lam_thumb > thumb_socket_s)
      lam_thumb = thumb_socket_s + (lam_thumb - thumb_socket_s) * smoothstep((M[v][1] - 0.75) / 0.25);
    auto chain = [&](int f, double amount) {
      if (amount == 0) return;
      const Finger& fg = sk.fingers[f];
      const double lf = f == 0 ? lam_thumb : lam[v][f];
      double s[3];
      for (int i = 0; i < 3; ++i) s[i] = smoothstep((lf - fg.knot(i)) / fg.h[i]);
      w[0] += amount * (1.0 - s[0]);
      w[fg.joints[0]] += amount * (s[0] - s[1]);
      w[fg.joints[1]] += amount * (s[1] - s[2]);
      w[fg.joints[2]] += amount * s[2];
    };
    for (int f = 0; f < 5; ++f) chain(f, M[v][f + 1]);
    const double mp = M[v][0];
    if (mp > 0) {
      double dist_t;
      const double lt = th.project(P[v], &dist_t);
      const double thenar = 0.6 * (1.0 - smoothstep((dist_t - 0.024) / 0.010)) *
                            (1.0 - smoothstep((-lt - 0.010) / 0.014)) * (1.0 - smoothstep((lt - th.len[0]) / 0.012));
      w[13] += mp * thenar;
      double g[5] = {0, 0, 0, 0, 0}, gs = 0;
      for (int f = 1; f < 5; ++f) {
        const double dc = (P[v] - sk.fingers[f].p[0]).dot(kRadial);
        g[f] = std::exp(-0.5 * dc * dc / (0.007 * 0.007));
        gs += g[f];
      }
      if (gs < 1e-300) {  // far outside every column: nearest finger
        int best = 1;
        for (int f = 2; f < 5; ++f)
          if (std::abs((P[v] - sk.fingers[f].p[0]).dot(kRadial)) < std::abs((P[v] - sk.fingers[best].p[0]).dot(kRadial))) best = f;
        g[best] = gs = 1;
      }
      for (int f = 1; f < 5; ++f) chain(f, mp * (1.0 - thenar) * g[f] / gs);
    }
    for (int j = 0; j < 16; ++j)
      if (w[j] < 1e-12) w[j] = 0;  // exact zeros where a joint has no influence
    m.weights.row(v) = w / w.sum();
  }

  // Regions: palm (15 distal, 16 proximal; the thenar eminence over the thumb metacarpal,
  // which follows the CMC, counts as thumb proximal) or finger segment by arc length; a
  // vertex shared by two fingers (a web) goes to the one it is closer to the base of.
  m.vertex_regions.resize(V);
  for (int v = 0; v < V; ++v) {
    if (M[v][0] >= 0.5) {
      const double a = (P[v] - kWrist).dot(kDistal);
      m.vertex_regions[v] = m.weights(v, 13) >= 0.45 ? 0 : a > 0.047 ? 15 : 16;
      continue;
    }
    int best = -1;
    for (int k = 1; k < 6; ++k) {
      if (best < 0 || M[v][k] > M[v][best] + 1e-9) {
        best = k;
      } else if (M[v][k] > M[v][best] - 1e-9 &&
                 lam[v][k - 1] / sk.fingers[k - 1].total() < lam[v][best - 1] / sk.fingers[best - 1].total()) {
        best = k;
      }
    }
    const Finger& fg = sk.fingers[best - 1];
    const double s = lam[v][best - 1];
    const int seg = s < fg.knot(1) ? 0 : s < fg.knot(2) ? 1 : 2;
    m.vertex_regions[v] = 3 * fg.order + seg;
  }

  // Fingertip vertices: the most distal vertex of each finger along its last bone.
  for (int f = 0; f < 5; ++f) {
    const Finger& fg = sk.fingers[f];
    double best = -1e300;
    int arg = -1;
    for (int v = 0; v < V; ++v) {
      if (M[v][f + 1] < 0.99) continue;
      const double x = (P[v] - fg.p[3]).dot(fg.d[2]);
      if (x > best) best = x, arg = v;
    }
    m.tip_vertex_ids[fg.order] = arg;
  }

  // Joint regressor: per joint, the vertices of a thin slab across the bone at the joint;
  // weights closest to uniform that reproduce the designed joint centre exactly.
  m.J_regressor = RowMatXd::Zero(16, V);
  for (int j = 0; j < 16; ++j) {
    const Vec3 J = sk.joints.row(j).transpose();
    Vec3 dir = kDistal;
    int member = 0;
    double radius = 0.05;
    for (const Finger& fg : sk.fingers)
      for (int i = 0; i < 3; ++i)
        if (fg.joints[i] == j) {
          dir = fg.tangent(fg.knot(i));
          member = fg.member;
          radius = 2.2 * std::max(fg.rl[i], fg.ru[i]);
        }
    // The joint's cross-section: vertices of its finger (plus the palm around an MCP and
    // the thenar around the CMC) in a slab across the bone, thick enough to hold vertices
    // on both sides of the joint (else the centre may not be an affine combination).
    bool first_joint = member == 0;
    for (const Finger& fg : sk.fingers) first_joint |= fg.joints[0] == j;
    double slab = member == 0 ? 0.005 : 0.0025;
    std::vector<int> sel;
    for (int tries = 0; tries < 12; ++tries, slab *= 1.3) {
      sel.clear();
      int below = 0, above = 0;
      for (int v = 0; v < V; ++v) {
        const Vec3 d = P[v] - J;
        const double along = d.dot(dir);
        if (std::abs(along) > slab || (d - along * dir).norm() > radius) continue;
        const double mem = member == 0 ? M[v][0] : M[v][member] + (first_joint ? M[v][0] : 0.0);
        if (mem < 0.45) continue;
        sel.push_back(v);
        below += along < -1e-4;
        above += along > 1e-4;
      }
      if (sel.size() >= 12 && below >= 3 && above >= 3) break;
    }
    // min |w - 1/K|^2 subject to sum w (x - J) = 0 and sum w = 1, in centred, scaled
    // coordinates (well conditioned), with two steps of iterative refinement.
    const int K = int(sel.size());
    Eigen::MatrixXd A(4, K);
    for (int k = 0; k < K; ++k) A.col(k) << (P[sel[k]] - J) / 0.01, 1.0;
    Eigen::VectorXd w = Eigen::VectorXd::Constant(K, 1.0 / K);
    const Eigen::Vector4d b(0, 0, 0, 1);
    const Eigen::Matrix4d AAt = A * A.transpose();
    const auto solver = AAt.completeOrthogonalDecomposition();
    for (int it = 0; it < 3; ++it) w += A.transpose() * solver.solve(b - A * w);
    if ((A * w - b).norm() > 1e-10)
      throw ConsistencyError("open hand: the joint regressor cannot reproduce joint " + std::to_string(j) + ".");
    for (int k = 0; k < K; ++k) m.J_regressor(j, sel[k]) = w[k];
  }

  // Shape components (per unit beta), as displacement fields.
  const int S = 10;
  m.shapedirs = RowMatXd::Zero(3 * V, S);
  const Vec3 palm_center = anat(0.045, 0.0, -0.005);
  auto put = [&](int v, int s, const Vec3& d) { m.shapedirs.block<3, 1>(3 * v, s) += d; };
  for (int v = 0; v < V; ++v) {
    const Vec3& x = P[v];
    const double mp = M[v][0];
    put(v, 0, 0.035 * (x - kWrist));
    // Palm width: lateral expansion about the palm centre line; fingers move with their base.
    double c_eff = mp * (x - palm_center).dot(kRadial);
    double a_eff = mp * (x - kWrist).dot(kDistal);
    for (int f = 0; f < 5; ++f) {
      c_eff += M[v][f + 1] * (sk.fingers[f].p[0] - palm_center).dot(kRadial);
      a_eff += M[v][f + 1] * (sk.fingers[f].p[0] - kWrist).dot(kDistal);
    }
    put(v, 1, 0.05 * c_eff * kRadial);
    put(v, 5, 0.05 * a_eff * kDistal);
    const double b_mid = -0.002;
    put(v, 9, 0.07 * mp * ((x - kWrist).dot(kDorsal) - b_mid) * kDorsal);
    for (int f = 0; f < 5; ++f) {
      const double mf = M[v][f + 1];
      if (mf == 0) continue;
      const Finger& fg = sk.fingers[f];
      const double s = lam[v][f];
      const double sp = std::max(0.0, s);
      const Vec3 radial_off = x - fg.center(std::clamp(s, 0.0, fg.total()));
      const Vec3 stretch = sp * fg.tangent(std::min(sp, fg.total()));
      if (fg.order >= 1) put(v, 2, 0.05 * mf * stretch);
      if (fg.order >= 1) put(v, 3, 0.06 * mf * radial_off);
      if (fg.order == 0) put(v, 4, 0.06 * mf * stretch);
      if (fg.order == 1) put(v, 6, 0.04 * mf * stretch);
      if (fg.order == 3) put(v, 6, -0.04 * mf * stretch);
      if (fg.order == 4) put(v, 7, 0.07 * mf * stretch);
      if (fg.order >= 1) put(v, 8, -0.08 * mf * std::clamp(s / fg.total(), 0.0, 1.0) * radial_off);
    }
  }

  m.posedirs = RowMatXd::Zero(3 * V, 135);  // no pose blend shapes

  // 32 anchors on the palmar surface (tips: pad, tip end, side facing the thumb / index).
  {
    std::vector<std::array<int, 3>> av(kNumAnchors);
    std::vector<std::array<double, 2>> aw(kNumAnchors);
    auto place = [&](int anchor, const Vec3& target) {
      const int region = anchor_region(anchor);
      double best = 1e300;
      for (Eigen::Index f = 0; f < m.faces.rows(); ++f) {
        const int a = m.faces(f, 0), b = m.faces(f, 1), c = m.faces(f, 2);
        if (m.vertex_regions[a] != region || m.vertex_regions[b] != region || m.vertex_regions[c] != region) continue;
        const Eigen::Vector2d bc = closest_on_triangle(target, P[a], P[b], P[c]);
        const Vec3 q = P[a] + bc[0] * (P[b] - P[a]) + bc[1] * (P[c] - P[a]);
        const double d = (q - target).squaredNorm();
        if (d < best) best = d, av[anchor] = {a, b, c}, aw[anchor] = {bc[0], bc[1]};
      }
      if (best == 1e300) throw ConsistencyError("open hand: region " + std::to_string(region) + " has no faces for anchor " + std::to_string(anchor) + ".");
    };
    // Anchor ids per finger (FACTS.md): thumb 0,1,(2,3,4); index 7,8,(9,10,11); middle 13,14,(15,16,17);
    // ring 20,21,(22,23,24); little 27,28,(29,30,31).
    const int first[5] = {0, 7, 13, 20, 27};
    for (const Finger& fg : sk.fingers) {
      const int a0 = first[fg.order];
      auto palmar = [&](double s) {
        const Vec3 t = fg.tangent(s);
        return Vec3(-(fg.up - fg.up.dot(t) * t).normalized());
      };
      const double s0 = 0.5 * (fg.knot(0) + fg.knot(1)) + (fg.order == 0 ? 0.25 * fg.len[0] : 0.0);
      const double s1 = 0.5 * (fg.knot(1) + fg.knot(2));
      const double s2 = fg.knot(2) + 0.55 * fg.len[2];
      place(a0, fg.center(s0) + 0.04 * palmar(s0));
      place(a0 + 1, fg.center(s1) + 0.04 * palmar(s1));
      place(a0 + 2, fg.center(s2) + 0.04 * palmar(s2));
      place(a0 + 3, fg.p[3] + 0.03 * fg.d[2] + 0.01 * palmar(fg.total()));
      const Vec3 t2 = fg.d[2];
      const Vec3 upv = (fg.up - fg.up.dot(t2) * t2).normalized();
      Vec3 side = t2.cross(upv);
      // Fingers: the side facing the thumb (radial); thumb: the side facing the index (ulnar).
      if ((side.dot(kRadial) < 0) != (fg.order == 0)) side = -side;
      place(a0 + 4, fg.center(fg.knot(2) + 0.5 * fg.len[2]) + 0.04 * side + 0.01 * palmar(s2));
    }
    const Finger& ix = sk.fingers[1];
    const Finger& md = sk.fingers[2];
    const Finger& rg = sk.fingers[3];
    const double below = -0.05;  // palmar, outside the hand
    place(5, anat(0.060, below, 0.018));                                              // distal palm below the thumb-index web
    place(6, anat(0.028, below, 0.018));                                              // thenar
    place(12, anat((ix.p[0] - kWrist).dot(kDistal) - 0.014, below, (ix.p[0] - kWrist).dot(kRadial)));  // below index MCP
    place(18, anat((md.p[0] - kWrist).dot(kDistal) - 0.016, below, (md.p[0] - kWrist).dot(kRadial)));  // below middle MCP
    place(19, anat(0.030, below, -0.004));                                            // palm centre, proximal
    place(25, anat((rg.p[0] - kWrist).dot(kDistal) - 0.014, below, (rg.p[0] - kWrist).dot(kRadial)));  // below ring MCP
    place(26, anat(0.028, below, -0.028));                                            // hypothenar
    m.anchor_vertices = av;
    m.anchor_weights = aw;
  }

  // Pose PCA from procedurally generated poses within the anatomical limits (no PCA yet for
  // the Anatomy constructor's validate()).
  {
    const Anatomy anatomy(m);
    const int N = std::max(50, options.pca_samples);
    Eigen::MatrixXd X(N, 45);
    Rng rng(20220601);
    constexpr double deg = kPi / 180.0;
    for (int n = 0; n < N; ++n) {
      Eigen::Matrix<double, 45, 1> a = Eigen::Matrix<double, 45, 1>::Zero();
      const double grip = std::pow(rng.uniform(), 0.8);  // shared closure of the hand
      const double fan = rng.uniform(-1, 1);             // fingers fanned out / together
      const int finger_mcp[4] = {1, 4, 7, 10};
      const double fan_dir[4] = {1.0, 0.3, -1.0, -0.6};  // index, middle, little, ring
      for (int k = 0; k < 4; ++k) {
        const int j = finger_mcp[k];
        const double curl = std::clamp(grip + rng.uniform(-0.25, 0.25), 0.0, 1.0);
        const double mcp = std::clamp(curl * 85.0 + rng.uniform(-8, 8), 0.0, 90.0);
        const double pip = std::clamp(curl * 95.0 + rng.uniform(-10, 10), 0.0, 90.0);
        const double dip = std::clamp(0.7 * pip + rng.uniform(-8, 8), 0.0, 90.0);
        const double spread = std::clamp((1.0 - curl) * 4.0 * fan * fan_dir[k] + rng.uniform(-1, 1), -5.0, 5.0);
        a.segment<3>(3 * (j - 1)) << 0, spread * deg, mcp * deg;
        a.segment<3>(3 * j) << 0, 0, pip * deg;
        a.segment<3>(3 * (j + 1)) << 0, 0, dip * deg;
      }
      const double tg = std::clamp(grip + rng.uniform(-0.3, 0.3), 0.0, 1.0);
      a.segment<3>(3 * 12) << std::clamp(tg * 30.0 + rng.uniform(-15, 15), -45.0, 45.0) * deg,
          std::clamp(rng.uniform(-15, 45), -15.0, 45.0) * deg, std::clamp(tg * 40.0 + rng.uniform(-5, 5), 0.0, 45.0) * deg;
      a.segment<3>(3 * 13) << 0, rng.uniform(-10, 10) * deg, std::clamp(tg * 60.0 + rng.uniform(-10, 10), 0.0, 90.0) * deg;
      a.segment<3>(3 * 14) << 0, 0, std::clamp(tg * 70.0 + rng.uniform(-15, 15), 0.0, 90.0) * deg;
      X.row(n) = anatomy.pose_from_angles(a).tail<45>().transpose();
    }
    const Eigen::VectorXd mean = X.colwise().mean().transpose();
    const Eigen::MatrixXd Xc = X.rowwise() - mean.transpose();
    const Eigen::MatrixXd C = Xc.transpose() * Xc / double(N - 1);
    Eigen::SelfAdjointEigenSolver<Eigen::MatrixXd> es(C);
    m.hands_components.resize(45, 45);
    for (int i = 0; i < 45; ++i) {
      const int src = 44 - i;  // descending variance
      Eigen::VectorXd e = es.eigenvectors().col(src);
      // Deterministic sign: the largest entry positive.
      Eigen::Index arg;
      e.cwiseAbs().maxCoeff(&arg);
      if (e[arg] < 0) e = -e;
      // MANO convention: orthogonal rows scaled by the standard deviation.
      m.hands_components.row(i) = std::sqrt(std::max(es.eigenvalues()[src], 0.0)) * e.transpose();
    }
    m.hands_mean = mean;
  }
  validate(m);
  return m;
}

HandModel open_hand(Side side) {
  static std::once_flag once;
  static HandModel right, left;
  std::call_once(once, [] {
    right = build_open_hand();
    left = mirror_model(right);
    left.name = "oakink-open-hand-left";
  });
  return side == Side::Right ? right : left;
}

}  // namespace oakink::hand
