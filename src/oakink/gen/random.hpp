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

namespace oakink::gen {

// numpy's legacy generator (np.random.seed(s); np.random.normal(...), numpy/random/_mt19937.pyx
// _legacy_seeding and legacy-distributions.c legacy_gauss), so that latent codes can be the
// ones OakInk's and GrabNet's sampling draw for a seed (OGG coarse_net.py sample_poses:
// np.random.seed(seed); np.random.normal(0.0, 1.0, size=(bs, latentD))):
//   seeding     an integer seed s in [0, 2^32): MT19937's init_genrand(s)
//   uniform     (a >> 5, b >> 6) of two 32-bit outputs: (a 2^26 + b) / 2^53, in [0, 1)
//   normal      Marsaglia's polar method on 2 u - 1 pairs, the second value of each pair
//               cached and returned by the next call
class NumpyRandomState {
 public:
  explicit NumpyRandomState(std::uint32_t seed) {
    mt_[0] = seed;
    for (int i = 1; i < kN; ++i) mt_[i] = 1812433253u * (mt_[i - 1] ^ (mt_[i - 1] >> 30)) + std::uint32_t(i);
    pos_ = kN;
  }
  std::uint32_t next_u32() {
    if (pos_ >= kN) generate();
    std::uint32_t y = mt_[pos_++];
    y ^= y >> 11;
    y ^= (y << 7) & 0x9d2c5680u;
    y ^= (y << 15) & 0xefc60000u;
    return y ^ (y >> 18);
  }
  double random_double() {
    const std::uint32_t a = next_u32() >> 5, b = next_u32() >> 6;
    return (a * 67108864.0 + b) / 9007199254740992.0;
  }
  double gauss() {
    if (has_gauss_) {
      has_gauss_ = false;
      return gauss_;
    }
    double x1, x2, r2;
    do {
      x1 = 2.0 * random_double() - 1.0;
      x2 = 2.0 * random_double() - 1.0;
      r2 = x1 * x1 + x2 * x2;
    } while (r2 >= 1.0 || r2 == 0.0);
    const double f = std::sqrt(-2.0 * std::log(r2) / r2);
    gauss_ = f * x1;
    has_gauss_ = true;
    return f * x2;
  }

 private:
  static constexpr int kN = 624, kM = 397;
  void generate() {
    for (int i = 0; i < kN; ++i) {
      const std::uint32_t y = (mt_[i] & 0x80000000u) | (mt_[(i + 1) % kN] & 0x7fffffffu);
      mt_[i] = mt_[(i + kM) % kN] ^ (y >> 1) ^ ((y & 1u) ? 0x9908b0dfu : 0u);
    }
    pos_ = 0;
  }
  std::uint32_t mt_[kN];
  int pos_ = kN;
  bool has_gauss_ = false;
  double gauss_ = 0;
};

}  // namespace oakink::gen
