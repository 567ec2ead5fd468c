#pragma once
// The one finite-difference Jacobian check shared by all tests (header-only).
// check_jacobian(f, x, J) compares an analytic m x n Jacobian J of f: R^n -> R^m at x with
// central differences (f(x + h e_i) - f(x - h e_i)) / 2h and reports the largest absolute
// and relative errors and the worst entry. Usage:
//   auto r = oakink::testing::check_jacobian(f, x, J);
//   EXPECT_LT(r.max_abs_error, 1e-7) << r.summary();
#include <Eigen/Dense>
#include <algorithm>
#include <cmath>
#include <sstream>
#include <string>

namespace oakink::testing {

struct JacobianCheckOptions {
  double step = 1e-6;       // h, in the units of x
  double rel_floor = 1e-6;  // relative error = |a - n| / max(|a|, |n|, rel_floor)
};

struct JacobianCheckResult {
  double max_abs_error = 0;  // max |analytic - numeric| over all entries
  double max_rel_error = 0;  // max relative error (see JacobianCheckOptions::rel_floor)
  int worst_row = -1, worst_col = -1;  // entry with the largest absolute error
  double worst_analytic = 0, worst_numeric = 0;
  int rel_row = -1, rel_col = -1;  // entry with the largest relative error
  double max_abs_numeric = 0;       // scale of the Jacobian
  bool shape_ok = true;             // analytic is m x n
  std::string summary() const {
    std::ostringstream s;
    if (!shape_ok) return "analytic Jacobian has the wrong shape";
    s << "max abs error " << max_abs_error << " at (" << worst_row << ", " << worst_col << "): analytic "
      << worst_analytic << " vs numeric " << worst_numeric << "; max rel error " << max_rel_error << " at ("
      << rel_row << ", " << rel_col << "); max |J| " << max_abs_numeric;
    return s.str();
  }
};

// f: callable Eigen::VectorXd(const Eigen::VectorXd&) returning m values.
template <class F, class Derived>
JacobianCheckResult check_jacobian(F&& f, const Eigen::VectorXd& x, const Eigen::MatrixBase<Derived>& analytic,
                                   const JacobianCheckOptions& options = {}) {
  JacobianCheckResult r;
  const Eigen::VectorXd f0 = f(x);
  const Eigen::Index m = f0.size(), n = x.size();
  if (analytic.rows() != m || analytic.cols() != n) {
    r.shape_ok = false;
    r.max_abs_error = r.max_rel_error = INFINITY;
    return r;
  }
  Eigen::VectorXd xp = x, xm = x;
  for (Eigen::Index i = 0; i < n; ++i) {
    xp[i] = x[i] + options.step;
    xm[i] = x[i] - options.step;
    const Eigen::VectorXd num = (f(xp) - f(xm)) / (2 * options.step);
    xp[i] = xm[i] = x[i];
    for (Eigen::Index k = 0; k < m; ++k) {
      const double a = analytic(k, i), nu = num[k];
      const double abs_err = std::abs(a - nu);
      const double rel_err = abs_err / std::max({std::abs(a), std::abs(nu), options.rel_floor});
      r.max_abs_numeric = std::max(r.max_abs_numeric, std::abs(nu));
      if (!(abs_err <= r.max_abs_error)) {  // also catches NaN
        r.max_abs_error = std::isnan(abs_err) ? INFINITY : abs_err;
        r.worst_row = int(k), r.worst_col = int(i), r.worst_analytic = a, r.worst_numeric = nu;
      }
      if (!(rel_err <= r.max_rel_error)) {
        r.max_rel_error = std::isnan(rel_err) ? INFINITY : rel_err;
        r.rel_row = int(k), r.rel_col = int(i);
      }
    }
  }
  return r;
}

}  // namespace oakink::testing
