#pragma once
// The random streams of the generation module (training order, augmentation, sampling's
// latent codes): SplitMix64 (Steele et al. 2014), whose output sequence is fixed by its
// definition, unlike std:: distributions, so results repeat across standard libraries.
// Normals come from Box-Muller over libm's log and cos (the last bit may vary across CPUs).
#include <cmath>
#include <cstdint>

namespace oakink::gen {

inline std::uint64_t splitmix(std::uint64_t& x) {
  std::uint64_t z = (x += 0x9e3779b97f4a7c15ULL);
  z = (z ^ (z >> 30)) * 0xbf58476d1ce4e5b9ULL;
  z = (z ^ (z >> 27)) * 0x94d049bb133111ebULL;
  return z ^ (z >> 31);
}
// A double in the open interval (0, 1).
inline double uniform_open(std::uint64_t& x) { return (double(splitmix(x) >> 11) + 0.5) * 0x1.0p-53; }
// A standard normal (one Box-Muller draw per call: two uniforms, the cosine branch).
inline double standard_normal(std::uint64_t& x) {
  const double u = uniform_open(x), v = uniform_open(x);
  return std::sqrt(-2 * std::log(u)) * std::cos(2 * M_PI * v);
}

}  // namespace oakink::gen
