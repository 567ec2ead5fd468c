#pragma once
// Internal to the procedural object library (library*.cpp), not part of the public API: the
// seeded parameter builder every generator draws from, small helpers shared by the generators,
// and the generators defined outside library.cpp (library_tools.cpp, library_devices.cpp) that
// the registry in library.cpp lists.
#include <algorithm>
#include <cmath>
#include <cstdint>
#include <string>
#include <vector>

#include "oakink/oak/implicit.hpp"
#include "oakink/oak/library.hpp"

namespace oakink::oak::detail {

using geom::Vec3;
using P2 = Eigen::Vector2d;

inline constexpr double kPi = 3.14159265358979323846;

// SplitMix64: fully specified, so a seed gives the same shape on every platform (std::
// distributions are implementation-defined).
struct Rng {
  std::uint64_t s;
  std::uint64_t next() {
    std::uint64_t z = (s += 0x9E3779B97F4A7C15ull);
    z = (z ^ (z >> 30)) * 0xBF58476D1CE4E5B9ull;
    z = (z ^ (z >> 27)) * 0x94D049BB133111EBull;
    return z ^ (z >> 31);
  }
  double uniform(double a, double b) { return a + (b - a) * double(next() >> 11) * 0x1.0p-53; }
};

inline std::uint64_t fnv1a(const std::string& s) {
  std::uint64_t h = 0xcbf29ce484222325ull;
  for (unsigned char c : s) h = (h ^ c) * 0x100000001b3ull;
  return h;
}

// A design under construction: parts are declared first (their index is the label the
// primitives carry), parameters are drawn in order from the seeded generator and recorded.
struct Builder {
  Design d;
  Rng rng;
  // Draws a parameter uniformly in [lo, hi] and records it.
  double p(const char* name, double lo, double hi) {
    double v = rng.uniform(lo, hi);
    d.params[name] = v;
    return v;
  }
  bool coin(const char* name, double probability) {
    bool v = rng.uniform(0, 1) < probability;
    d.params[name] = v ? 1.0 : 0.0;
    return v;
  }
  int part(const std::string& name, std::vector<std::string> phrases) {
    d.parts.push_back({name, std::move(phrases)});
    return int(d.parts.size()) - 1;
  }
};

inline const Frame I{};
inline Frame at(double x, double y, double z) { return Frame::at(Vec3(x, y, z)); }

// Inner wall of a revolved profile: each point moved by t along the inward normal of the
// (r, z) curve; points that cross the axis are dropped. `curve` runs from the axis outwards.
inline std::vector<P2> offset_inward(const std::vector<P2>& curve, double t) {
  std::vector<P2> out;
  for (std::size_t i = 0; i < curve.size(); ++i) {
    P2 a = curve[i == 0 ? 0 : i - 1], b = curve[std::min(i + 1, curve.size() - 1)];
    P2 tan = (b - a).normalized();
    P2 n(tan.y(), -tan.x());  // outward (right of the upward-running curve)
    P2 q = curve[i] - t * n;
    if (q.x() >= 0) out.push_back(q);
  }
  return out;
}

// A cavity polygon: the inner curve closed along the axis and extended above `top_z`.
inline std::vector<P2> cavity_from(const std::vector<P2>& inner, double top_z) {
  std::vector<P2> poly;
  poly.push_back(P2(0, inner.front().y()));
  for (const auto& q : inner) poly.push_back(q);
  poly.push_back(P2(inner.back().x(), top_z));
  poly.push_back(P2(0, top_z));
  return poly;
}

// A large box keeping z >= z0 (used as an intersection half-space).
inline ImplicitPtr above(double z0, int part) { return rounded_box(at(0, 0, z0 + 0.5), Vec3(0.5, 0.5, 0.5), 0, part); }

// Generators defined outside library.cpp. Each declares its parts and draws its parameters
// from `b`, then sets b.d.shape and the meshing defaults.
// library_tools.cpp
void wrench(Builder& b);
void drill(Builder& b);
void pincer(Builder& b);
void scissors(Builder& b);
void stapler(Builder& b);
void squeeze_tube(Builder& b);
// library_devices.cpp
void eyeglasses(Builder& b);
void headphones(Builder& b);
void binoculars(Builder& b);
void game_controller(Builder& b);
void camera(Builder& b);

}  // namespace oakink::oak::detail
