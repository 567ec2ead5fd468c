#include "oakink/image/metrics.hpp"

#include <cmath>
#include <cstdio>

#include "oakink/core/errors.hpp"

namespace oakink::image {

Convention parse_convention(const std::string& name) {
  if (name == "oakink") return Convention::OakInk;
  if (name == "dexycb") return Convention::DexYcb;
  throw InvalidInputError("convention '" + name + "' is not one of oakink, dexycb.");
}

const char* convention_name(Convention c) { return c == Convention::OakInk ? "oakink" : "dexycb"; }

std::vector<double> pck_thresholds(double max_m, int n) {
  require(n >= 2 && max_m > 0, "pck_thresholds: at least 2 thresholds and a positive maximum.");
  std::vector<double> t(static_cast<std::size_t>(n));
  for (int i = 0; i < n; ++i) t[std::size_t(i)] = max_m * double(i) / double(n - 1);  // numpy's linspace
  return t;
}

PckCurve::PckCurve(double max_m, int steps) : thresholds_(pck_thresholds(max_m, steps)) {
  for (auto& h : hits_) h.assign(thresholds_.size(), 0);
}

void PckCurve::add(const double* d, const bool* visible) {
  for (int j = 0; j < 21; ++j) {
    if (visible && !visible[j]) continue;
    ++counted_[std::size_t(j)];
    for (std::size_t i = 0; i < thresholds_.size(); ++i)
      if (d[j] <= thresholds_[i]) ++hits_[std::size_t(j)][i];
  }
}

std::vector<double> PckCurve::pck() const {
  std::vector<double> out(thresholds_.size(), 0.0);
  int joints = 0;
  for (int j = 0; j < 21; ++j) {
    if (counted_[std::size_t(j)] == 0) continue;
    ++joints;
    for (std::size_t i = 0; i < out.size(); ++i) out[i] += double(hits_[std::size_t(j)][i]) / double(counted_[std::size_t(j)]);
  }
  for (double& v : out) v = joints ? v / joints : 0.0;
  return out;
}

double PckCurve::auc() const {
  // np.trapz(pck_j, t) / np.trapz(ones, t) per joint, then the mean over joints.
  const double span = thresholds_.back() - thresholds_.front();
  double sum = 0;
  int joints = 0;
  for (int j = 0; j < 21; ++j) {
    const long n = counted_[std::size_t(j)];
    if (n == 0) continue;
    ++joints;
    double area = 0;
    for (std::size_t i = 1; i < thresholds_.size(); ++i)
      area += 0.5 * (thresholds_[i] - thresholds_[i - 1]) *
              (double(hits_[std::size_t(j)][i]) / double(n) + double(hits_[std::size_t(j)][i - 1]) / double(n));
    sum += area / span;
  }
  return joints ? sum / joints : 0.0;
}

namespace {

void require_finite(const Eigen::Ref<const Points>& p, const std::string& key, const char* what) {
  if (!p.allFinite()) throw InvalidInputError("sample " + key + ": the " + std::string(what) + " hold a value that is not finite.");
}

double mean_distance(const Points& a, const Points& b) { return (a - b).rowwise().norm().mean(); }

}  // namespace

HmrEvaluator::HmrEvaluator(Convention convention)
    : c_(convention),
      pck_(0.05, convention == Convention::OakInk ? 20 : 100),
      pck_rr_(0.05, 100),
      pck_pa_(0.05, 100) {}

void HmrEvaluator::add(const std::string& key, const Joints21& pred, const Joints21& gt, const Points* pv, const Points* gv,
                       const bool* visible) {
  require_finite(pred, key, "predicted joints");
  require_finite(gt, key, "true joints");
  if ((pv == nullptr) != (gv == nullptr))
    throw InvalidInputError("sample " + key + ": vertices are given for one of prediction and truth only.");
  if (pv) {
    if (pv->rows() != gv->rows())
      throw InvalidInputError("sample " + key + ": " + std::to_string(pv->rows()) + " predicted vertices, " +
                              std::to_string(gv->rows()) + " true ones.");
    require_finite(*pv, key, "predicted vertices");
    require_finite(*gv, key, "true vertices");
  }
  const Points P = pred, G = gt;
  std::array<double, 21> d{};
  for (int j = 0; j < 21; ++j) d[std::size_t(j)] = (P.row(j) - G.row(j)).norm();
  double mean = 0;
  for (double x : d) mean += x;
  sum_j_ += mean / 21;
  const Points Pa = align_similarity(P, G);
  std::array<double, 21> dpa{};
  double mean_pa = 0;
  for (int j = 0; j < 21; ++j) mean_pa += dpa[std::size_t(j)] = (Pa.row(j) - G.row(j)).norm();
  sum_pa_j_ += mean_pa / 21;
  if (c_ == Convention::OakInk) {
    pck_.add(d.data(), visible);
  } else {
    pck_.add(d.data());
    std::array<double, 21> drr{};
    double mean_rr = 0;
    for (int j = 0; j < 21; ++j)
      mean_rr += drr[std::size_t(j)] = ((P.row(j) - P.row(0)) - (G.row(j) - G.row(0))).norm();
    sum_rr_ += mean_rr / 21;
    pck_rr_.add(drr.data());
    pck_pa_.add(dpa.data());
  }
  if (pv) {
    sum_v_ += mean_distance(*pv, *gv);
    sum_pa_v_ += mean_distance(align_similarity(*pv, *gv), *gv);
    ++nv_;
  }
  ++n_;
}

HmrScores HmrEvaluator::scores() const {
  HmrScores s;
  s.convention = c_;
  s.samples = n_;
  s.samples_with_verts = nv_;
  if (n_) {
    s.mpjpe_mm = 1000 * sum_j_ / double(n_);
    s.pa_mpjpe_mm = 1000 * sum_pa_j_ / double(n_);
  }
  if (nv_) {
    s.mpvpe_mm = 1000 * sum_v_ / double(nv_);
    s.pa_mpvpe_mm = 1000 * sum_pa_v_ / double(nv_);
  }
  s.auc = pck_.auc();
  s.pck_thresholds_m = pck_.thresholds();
  s.pck = pck_.pck();
  if (c_ == Convention::DexYcb && n_) {
    s.rr_mpjpe_mm = 1000 * sum_rr_ / double(n_);
    s.auc_rr = pck_rr_.auc();
    s.auc_pa = pck_pa_.auc();
  }
  return s;
}

nlohmann::json HmrScores::to_json() const {
  nlohmann::json j = {{"convention", convention_name(convention)},
                      {"samples", samples},
                      {"samples_with_verts", samples_with_verts},
                      {"mpjpe_mm", mpjpe_mm},
                      {"pa_mpjpe_mm", pa_mpjpe_mm},
                      {"auc", auc},
                      {"pck_thresholds_m", pck_thresholds_m},
                      {"pck", pck}};
  if (samples_with_verts) j["mpvpe_mm"] = mpvpe_mm, j["pa_mpvpe_mm"] = pa_mpvpe_mm;
  if (convention == Convention::DexYcb) j["rr_mpjpe_mm"] = rr_mpjpe_mm, j["auc_rr"] = auc_rr, j["auc_pa"] = auc_pa;
  return j;
}

std::string HmrScores::summary() const {
  char buf[400];
  if (convention == Convention::OakInk)
    std::snprintf(buf, sizeof buf,
                  "%ld samples (OakInk-HMR convention: camera frame): MPJPE %.2f mm (AUC %.3f over 0-50 mm, 20 steps), "
                  "PA-MPJPE %.2f mm",
                  samples, mpjpe_mm, auc, pa_mpjpe_mm);
  else
    std::snprintf(buf, sizeof buf,
                  "%ld samples (DexYCB convention, root = wrist): MPJPE absolute %.2f mm (AUC %.3f), root-relative %.2f "
                  "mm (AUC %.3f), Procrustes %.2f mm (AUC %.3f; 0-50 mm, 100 steps)",
                  samples, mpjpe_mm, auc, rr_mpjpe_mm, auc_rr, pa_mpjpe_mm, auc_pa);
  std::string s = buf;
  if (samples_with_verts) {
    std::snprintf(buf, sizeof buf, "; MPVPE %.2f mm, PA-MPVPE %.2f mm over %ld samples", mpvpe_mm, pa_mpvpe_mm,
                  samples_with_verts);
    s += buf;
  }
  return s;
}

Corners8 box_corners(const geom::Mesh& object, const Eigen::Matrix4d& T) {
  require(object.num_vertices() > 0, "box_corners: the object has no vertices.");
  const Eigen::RowVector3d lo = object.V.colwise().minCoeff(), hi = object.V.colwise().maxCoeff();
  const Eigen::RowVector3d h = 0.5 * (hi - lo);  // the centred box spans [-h, h]
  Corners8 c;
  const int sx[8] = {-1, 1, 1, -1, -1, 1, 1, -1}, sy[8] = {-1, -1, 1, 1, -1, -1, 1, 1}, sz[8] = {-1, -1, -1, -1, 1, 1, 1, 1};
  for (int i = 0; i < 8; ++i) {
    const Eigen::Vector3d p(sx[i] * h.x(), sy[i] * h.y(), sz[i] * h.z());
    c.row(i) = (T.topLeftCorner<3, 3>() * p + T.topRightCorner<3, 1>()).transpose();
  }
  return c;
}

void HopeEvaluator::add(const std::string& key, const std::string& category, const Joints21& pj, const Joints21& gj,
                        const Corners8& pc, const Corners8& gc) {
  require_finite(pj, key, "predicted joints");
  require_finite(gj, key, "true joints");
  require_finite(pc, key, "predicted corners");
  require_finite(gc, key, "true corners");
  const double dj = mean_distance(pj, gj), dc = mean_distance(pc, gc);
  for (Sums* s : {&all_, &per_category_[category]}) {
    ++s->n;
    s->joints += dj;
    s->corners += dc;
  }
}

HopeScores HopeEvaluator::scores() const {
  HopeScores s;
  s.samples = all_.n;
  if (all_.n) s.mpjpe_mm = 1000 * all_.joints / double(all_.n), s.mpcpe_mm = 1000 * all_.corners / double(all_.n);
  for (const auto& [name, c] : per_category_)
    s.per_category[name] = {c.n, 1000 * c.joints / double(c.n), 1000 * c.corners / double(c.n)};
  return s;
}

nlohmann::json HopeScores::to_json() const {
  nlohmann::json cats = nlohmann::json::object();
  for (const auto& [name, c] : per_category)
    cats[name] = {{"samples", c.samples}, {"mpjpe_mm", c.mpjpe_mm}, {"mpcpe_mm", c.mpcpe_mm}};
  return {{"samples", samples}, {"mpjpe_mm", mpjpe_mm}, {"mpcpe_mm", mpcpe_mm}, {"per_category", cats}};
}

std::string HopeScores::summary() const {
  char buf[200];
  std::snprintf(buf, sizeof buf, "%ld samples: MPJPE %.2f mm, MPCPE %.2f mm (8 box corners) over %zu categories", samples,
                mpjpe_mm, mpcpe_mm, per_category.size());
  return buf;
}

}  // namespace oakink::image
