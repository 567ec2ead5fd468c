// Explicit contact mapping (paper Sec. 3.3): the source contact carried shape to shape along
// the interpolation path. Between consecutive shapes k and k + 1:
//   IcpNearest:  rigid ICP of samples of shape k onto samples of shape k + 1 (R, t), then each
//                point p -> closest point of shape k + 1 to R p + t;
//   NearestOnly: p -> closest point of shape k + 1 to p.
// Closest points are exact points of the next surface (BVH), not sample points, so the mapped
// contact lies on the target mesh. Every shape is sampled with the same seed, so two identical
// shapes get identical samples and an exact identity from ICP.
#include <chrono>

#include "oakink/core/errors.hpp"
#include "oakink/core/parallel.hpp"
#include "oakink/geom/bvh.hpp"
#include "oakink/geom/sampling.hpp"
#include "oakink/tink/transfer.hpp"

namespace oakink::tink {

namespace {

double seconds_since(std::chrono::steady_clock::time_point t0) {
  return std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
}

}  // namespace

ContactPoints contact_points(const geom::Mesh& object, const ink::ContactMap& map) {
  require(map.size() == object.num_vertices(),
          "contact_points: the contact map has " + std::to_string(map.size()) + " points but the object " +
              std::to_string(object.num_vertices()) + " vertices");
  ContactPoints cp;
  std::vector<int> ids;
  for (int i = 0; i < map.size(); ++i)
    if (map.region[std::size_t(i)] >= 0 && map.contactness[std::size_t(i)] > 0) ids.push_back(i);
  cp.points.resize(Eigen::Index(ids.size()), 3);
  for (std::size_t k = 0; k < ids.size(); ++k) {
    const int i = ids[k];
    cp.points.row(Eigen::Index(k)) = object.V.row(i);
    cp.region.push_back(map.region[std::size_t(i)]);
    cp.contactness.push_back(map.contactness[std::size_t(i)]);
    cp.anchor.push_back(map.anchor.size() == map.region.size() ? map.anchor[std::size_t(i)] : -1);
  }
  return cp;
}

struct ContactMapper::Impl {
  MappingOptions options;
  std::vector<std::unique_ptr<geom::Bvh>> bvh;  // shapes 1..n+1 (path..., target)
  std::vector<Eigen::Matrix3d> R;               // per step (identity for NearestOnly)
  std::vector<geom::Vec3> t;
  MappingReport prep;
};

ContactMapper::ContactMapper(const geom::Mesh& source_mesh, const std::vector<geom::Mesh>& path,
                             const geom::Mesh& target_mesh, const MappingOptions& options)
    : impl_(std::make_unique<Impl>()) {
  const auto t0 = std::chrono::steady_clock::now();
  if (options.icp_iterations < 0 || options.surface_samples < 3 || options.threads < 1)
    throw InvalidInputError("contact mapping needs icp_iterations >= 0, surface_samples >= 3 and threads >= 1");
  std::vector<const geom::Mesh*> shapes{&source_mesh};
  for (const auto& m : path) shapes.push_back(&m);
  shapes.push_back(&target_mesh);
  for (std::size_t k = 0; k < shapes.size(); ++k)
    if (shapes[k]->num_faces() == 0) {
      const std::string what = k == 0 ? "the source mesh"
                               : k + 1 == shapes.size() ? "the target mesh"
                                                        : "path shape " + std::to_string(k - 1);
      throw InvalidInputError("contact mapping: " + what + " is empty");
    }
  Impl& m = *impl_;
  m.options = options;
  const bool icp = options.method == MappingMethod::IcpNearest;
  // Every shape sampled with the same seed, then each step's BVH and ICP on its own: the
  // steps are independent, so options.threads of them run at once.
  const std::size_t steps = shapes.size() - 1;
  std::vector<geom::MatX3d> samples(icp ? shapes.size() : 0);
  parallel_for(int(samples.size()), options.threads, [&](int k, int) {
    samples[std::size_t(k)] = geom::sample_uniform(*shapes[std::size_t(k)], options.surface_samples, options.seed).points;
  });
  m.bvh.resize(steps);
  m.R.assign(steps, Eigen::Matrix3d::Identity());
  m.t.assign(steps, geom::Vec3::Zero());
  std::vector<double> rms_mm(steps, 0);
  parallel_for(int(steps), options.threads, [&](int k, int) {
    m.bvh[std::size_t(k)] = std::make_unique<geom::Bvh>(*shapes[std::size_t(k) + 1]);
    if (!icp) return;
    geom::IcpOptions io;
    io.max_iterations = options.icp_iterations;
    const geom::IcpResult r = geom::icp(samples[std::size_t(k)], samples[std::size_t(k) + 1], io);
    m.R[std::size_t(k)] = r.R;
    m.t[std::size_t(k)] = r.t;
    rms_mm[std::size_t(k)] = r.rms_m * 1000;
  });
  if (icp) m.prep.icp_rms_mm = rms_mm;
  m.prep.steps = int(shapes.size()) - 1;
  m.prep.prepare_seconds = seconds_since(t0);
  m.prep.seconds = m.prep.prepare_seconds;
}

ContactMapper::~ContactMapper() = default;
ContactMapper::ContactMapper(ContactMapper&&) noexcept = default;
ContactMapper& ContactMapper::operator=(ContactMapper&&) noexcept = default;

const MappingReport& ContactMapper::preparation() const { return impl_->prep; }

ContactPoints ContactMapper::map(const ContactPoints& source, MappingReport* report) const {
  const auto t0 = std::chrono::steady_clock::now();
  require(source.points.rows() == source.size() && source.contactness.size() == source.region.size(),
          "map_contact: contact points, regions and contactness differ in size");
  ContactPoints out = source;
  const Impl& m = *impl_;
  for (std::size_t k = 0; k < m.bvh.size(); ++k)
    for (Eigen::Index i = 0; i < out.points.rows(); ++i) {
      const geom::Vec3 p = m.R[k] * out.points.row(i).transpose() + m.t[k];
      out.points.row(i) = m.bvh[k]->closest_point(p).point.transpose();
    }
  if (report) {
    *report = m.prep;
    report->seconds = m.prep.prepare_seconds + seconds_since(t0);
  }
  return out;
}

ContactPoints map_contact(const ContactPoints& source, const geom::Mesh& source_mesh,
                          const std::vector<geom::Mesh>& path, const geom::Mesh& target_mesh,
                          const MappingOptions& options, MappingReport* report) {
  const ContactMapper mapper(source_mesh, path, target_mesh, options);
  return mapper.map(source, report);
}

}  // namespace oakink::tink
