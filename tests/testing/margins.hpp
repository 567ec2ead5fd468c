#pragma once
// Margin audit (CMake option OAKINK_TEST_MARGINS, force-included into the test programs): every
// passing floating-point comparison (EXPECT/ASSERT _LT _LE _GT _GE _NEAR) that passed within
// 5 % of its threshold is printed as
//   [ margin ] file:line  a OP b  (value, threshold, margin %)
// so thresholds set at the value one machine happens to give show up before another machine
// fails on them. Set OAKINK_MARGIN_PERCENT to change the 5 % (a huge value prints every
// comparison, for diffing two runs). OAKINK_EIGEN_CACHE_SIZES=L1,L2,L3 (bytes) sets Eigen's
// matrix-product blocking as another CPU's cache sizes would: results that move between such
// runs are sensitive to the last bits of the arithmetic. Not for normal builds.
#include <Eigen/Core>
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <type_traits>

namespace oakink::testing::margins {

inline double percent() {
  static const double p = [] {
    const char* e = std::getenv("OAKINK_MARGIN_PERCENT");
    return e ? std::atof(e) : 5.0;
  }();
  return p;
}

inline const bool eigen_cache_sizes_set = [] {
  const char* e = std::getenv("OAKINK_EIGEN_CACHE_SIZES");
  long l1 = 0, l2 = 0, l3 = 0;
  if (!e || std::sscanf(e, "%ld,%ld,%ld", &l1, &l2, &l3) != 3) return false;
  Eigen::setCpuCacheSizes(l1, l2, l3);
  return true;
}();

inline void report(const char* file, int line, const char* ea, const char* op, const char* eb, double value,
                   double threshold, double margin) {
  std::fprintf(stderr, "[ margin ] %s:%d  %s %s %s  (%.6g, %.6g, %.2f %%)\n", file, line, ea, op, eb, value, threshold,
               100 * margin);
}

template <class A, class B>
constexpr bool floating = (std::is_floating_point_v<std::decay_t<A>> || std::is_floating_point_v<std::decay_t<B>>) &&
                          std::is_arithmetic_v<std::decay_t<A>> && std::is_arithmetic_v<std::decay_t<B>>;

// One comparison: checks like GoogleTest's CmpHelper*, and reports a tight pass.
struct Cmp {
  const char* file;
  int line;
  int kind;  // 0 LT, 1 LE, 2 GT, 3 GE
  template <class A, class B>
  ::testing::AssertionResult operator()(const char* ea, const char* eb, const A& a, const B& b) const {
    ::testing::AssertionResult r = kind == 0   ? ::testing::internal::CmpHelperLT(ea, eb, a, b)
                                   : kind == 1 ? ::testing::internal::CmpHelperLE(ea, eb, a, b)
                                   : kind == 2 ? ::testing::internal::CmpHelperGT(ea, eb, a, b)
                                               : ::testing::internal::CmpHelperGE(ea, eb, a, b);
    if constexpr (floating<A, B>) {
      const double x = double(a), y = double(b);
      const double scale = std::max(std::abs(x), std::abs(y));
      if (r && scale > 0 && std::isfinite(scale) && std::abs(x - y) / scale * 100 < percent()) {
        static const char* ops[] = {"<", "<=", ">", ">="};
        report(file, line, ea, ops[kind], eb, x, y, std::abs(x - y) / scale);
      }
    }
    return r;
  }
};

struct Near {
  const char* file;
  int line;
  ::testing::AssertionResult operator()(const char* ea, const char* eb, const char* et, double a, double b,
                                        double tol) const {
    ::testing::AssertionResult r = ::testing::internal::DoubleNearPredFormat(ea, eb, et, a, b, tol);
    const double d = std::abs(a - b);
    if (r && tol > 0 && (tol - d) / tol * 100 < percent()) report(file, line, ea, "~", eb, d, tol, (tol - d) / tol);
    return r;
  }
};

}  // namespace oakink::testing::margins

#undef EXPECT_LT
#undef EXPECT_LE
#undef EXPECT_GT
#undef EXPECT_GE
#undef EXPECT_NEAR
#undef GTEST_ASSERT_LT
#undef GTEST_ASSERT_LE
#undef GTEST_ASSERT_GT
#undef GTEST_ASSERT_GE
#undef ASSERT_NEAR
#define OAKINK_MARGIN_CMP_(k) (::oakink::testing::margins::Cmp{__FILE__, __LINE__, k})
#define EXPECT_LT(a, b) EXPECT_PRED_FORMAT2(OAKINK_MARGIN_CMP_(0), a, b)
#define EXPECT_LE(a, b) EXPECT_PRED_FORMAT2(OAKINK_MARGIN_CMP_(1), a, b)
#define EXPECT_GT(a, b) EXPECT_PRED_FORMAT2(OAKINK_MARGIN_CMP_(2), a, b)
#define EXPECT_GE(a, b) EXPECT_PRED_FORMAT2(OAKINK_MARGIN_CMP_(3), a, b)
#define GTEST_ASSERT_LT(a, b) ASSERT_PRED_FORMAT2(OAKINK_MARGIN_CMP_(0), a, b)
#define GTEST_ASSERT_LE(a, b) ASSERT_PRED_FORMAT2(OAKINK_MARGIN_CMP_(1), a, b)
#define GTEST_ASSERT_GT(a, b) ASSERT_PRED_FORMAT2(OAKINK_MARGIN_CMP_(2), a, b)
#define GTEST_ASSERT_GE(a, b) ASSERT_PRED_FORMAT2(OAKINK_MARGIN_CMP_(3), a, b)
#define EXPECT_NEAR(a, b, t) EXPECT_PRED_FORMAT3((::oakink::testing::margins::Near{__FILE__, __LINE__}), a, b, t)
#define ASSERT_NEAR(a, b, t) ASSERT_PRED_FORMAT3((::oakink::testing::margins::Near{__FILE__, __LINE__}), a, b, t)
