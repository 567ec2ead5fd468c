#include "oakink/metrics/simulation.hpp"

#include <BulletCollision/CollisionDispatch/btInternalEdgeUtility.h>
#include <LinearMath/btAabbUtil2.h>
#include <BulletCollision/CollisionShapes/btTriangleShape.h>
#include <btBulletDynamicsCommon.h>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <mutex>
#include <vector>

#include "oakink/core/errors.hpp"

namespace oakink::metrics {

namespace {

// Bullet calls this for contacts of bodies flagged CF_CUSTOM_MATERIAL_CALLBACK (only the hand):
// the manifold's body 1 is the triangle mesh there.
bool smooth_edge_contact(btManifoldPoint& cp, const btCollisionObjectWrapper* w0, int, int,
                         const btCollisionObjectWrapper* w1, int part1, int index1) {
  btAdjustInternalEdgeContacts(cp, w1, w0, part1, index1);
  return true;
}

// Counts of one simulation's narrow phase (SimulationResult).
struct TriangleCounts {
  long in_boxes = 0, tested = 0;
};

// Separating planes of one convex part, in its shape's frame: the outward normals of the
// part's faces (near-parallel ones merged), each with the largest offset of the hull's points.
struct HullPlanes {
  std::vector<btVector3> normals;
  std::vector<btScalar> offsets;
};

// A convex hull (a part of the object) against the hand's triangle mesh: Bullet's
// btConvexConcaveCollisionAlgorithm (as Debian builds Bullet 3.24, i.e. with
// BT_ENABLE_CONVEX_CONCAVE_EARLY_OUT: a triangle whose plane has the hull, margin included,
// farther than the contact threshold on one side is skipped), plus one more test before the
// per-triangle GJK: a triangle that lies beyond one of the hull's face planes by more than
// both margins and the contact threshold is farther from the hull than that along this axis,
// hence in Euclidean distance, so GJK could report no contact for it. Skipping it changes
// nothing but the time (the test TriangleCullingChangesNothing checks it against
// Bullet's own algorithm): most triangles of a finger that overlap a part's bounding box and
// pass Bullet's plane test lie beside the part, not on it.
class HullMeshAlgorithm : public btActivatingCollisionAlgorithm {
 public:
  HullMeshAlgorithm(const btCollisionAlgorithmConstructionInfo& ci, const btCollisionObjectWrapper* body0,
                    const btCollisionObjectWrapper* body1, bool swapped, TriangleCounts* counts)
      : btActivatingCollisionAlgorithm(ci, body0, body1), swapped_(swapped), counts_(counts) {
    const btCollisionObjectWrapper* convex = swapped ? body1 : body0;
    const btCollisionObjectWrapper* mesh = swapped ? body0 : body1;
    manifold_ = m_dispatcher->getNewManifold(convex->getCollisionObject(), mesh->getCollisionObject());
  }
  ~HullMeshAlgorithm() override {
    if (manifold_) m_dispatcher->releaseManifold(manifold_);
  }
  void processCollision(const btCollisionObjectWrapper* body0, const btCollisionObjectWrapper* body1,
                        const btDispatcherInfo& info, btManifoldResult* result) override {
    const btCollisionObjectWrapper* convex = swapped_ ? body1 : body0;
    const btCollisionObjectWrapper* mesh = swapped_ ? body0 : body1;
    const auto* hull = static_cast<const btConvexHullShape*>(convex->getCollisionShape());
    const auto* concave = static_cast<const btConcaveShape*>(mesh->getCollisionShape());
    result->setPersistentManifold(manifold_);
    manifold_->setBodies(convex->getCollisionObject(), mesh->getCollisionObject());
    Triangles cb;
    cb.algorithm = this;
    cb.convex = convex;
    cb.mesh = mesh;
    cb.info = &info;
    cb.result = result;
    cb.planes = static_cast<const HullPlanes*>(hull->getUserPointer());
    cb.counts = counts_;
    cb.triangle_margin = concave->getMargin();
    cb.contact_threshold = manifold_->getContactBreakingThreshold() + result->m_closestPointDistanceThreshold;
    cb.reach = hull->getMargin() + cb.triangle_margin + cb.contact_threshold + btScalar(1e-6);
    cb.mesh_in_hull = convex->getWorldTransform().inverse() * mesh->getWorldTransform();
    // As btConvexTriangleCallback::setTimeStepAndCounters.
    const btTransform hull_in_mesh = mesh->getWorldTransform().inverse() * convex->getWorldTransform();
    hull->getAabb(hull_in_mesh, cb.aabb_min, cb.aabb_max);
    const btScalar extra = cb.triangle_margin + result->m_closestPointDistanceThreshold;
    cb.aabb_min -= btVector3(extra, extra, extra);
    cb.aabb_max += btVector3(extra, extra, extra);
    concave->processAllTriangles(&cb, cb.aabb_min, cb.aabb_max);
    result->refreshContactPoints();
  }
  btScalar calculateTimeOfImpact(btCollisionObject*, btCollisionObject*, const btDispatcherInfo&, btManifoldResult*) override {
    return btScalar(1);  // no continuous collision detection
  }
  void getAllContactManifolds(btManifoldArray& manifolds) override {
    if (manifold_) manifolds.push_back(manifold_);
  }
  struct CreateFunc : public btCollisionAlgorithmCreateFunc {
    btCollisionAlgorithm* CreateCollisionAlgorithm(btCollisionAlgorithmConstructionInfo& ci, const btCollisionObjectWrapper* body0,
                                                   const btCollisionObjectWrapper* body1) override {
      void* mem = ci.m_dispatcher1->allocateCollisionAlgorithm(int(sizeof(HullMeshAlgorithm)));
      return new (mem) HullMeshAlgorithm(ci, body0, body1, m_swapped, counts);
    }
    TriangleCounts* counts = nullptr;
  };

 private:
  // btConvexTriangleCallback::processTriangle with the face-plane test before GJK.
  struct Triangles : public btTriangleCallback {
    HullMeshAlgorithm* algorithm = nullptr;
    const btCollisionObjectWrapper* convex = nullptr;
    const btCollisionObjectWrapper* mesh = nullptr;
    const btDispatcherInfo* info = nullptr;
    btManifoldResult* result = nullptr;
    const HullPlanes* planes = nullptr;
    TriangleCounts* counts = nullptr;
    btScalar triangle_margin = 0, contact_threshold = 0, reach = 0;
    btTransform mesh_in_hull;
    btVector3 aabb_min, aabb_max;  // the hull's box in the mesh's frame, grown as Bullet grows it

    // Bullet's early out, operation for operation (so that its decisions are the same).
    bool bullet_separated(const btVector3* t) const {
      const btVector3 v0 = mesh->getWorldTransform() * t[0];
      const btVector3 v1 = mesh->getWorldTransform() * t[1];
      const btVector3 v2 = mesh->getWorldTransform() * t[2];
      btVector3 normal = (v1 - v0).cross(v2 - v0);
      normal.normalize();
      const auto* shape = static_cast<const btConvexShape*>(convex->getCollisionShape());
      for (int side = 0; side < 2; ++side) {
        const btVector3 local = shape->localGetSupportingVertex(convex->getWorldTransform().getBasis().inverse() * normal);
        const btVector3 world = convex->getWorldTransform() * local;
        if (normal.dot(v0) - normal.dot(world) > contact_threshold) return true;
        normal *= -1;
      }
      return false;
    }
    bool beyond_a_face(const btVector3* t) const {
      if (!planes) return false;
      const btVector3 a = mesh_in_hull * t[0], b = mesh_in_hull * t[1], c = mesh_in_hull * t[2];
      for (std::size_t k = 0; k < planes->normals.size(); ++k) {
        const btVector3& n = planes->normals[k];
        const btScalar lo = std::min({n.dot(a), n.dot(b), n.dot(c)});
        if (lo - planes->offsets[k] > reach) return true;
      }
      return false;
    }
    void processTriangle(btVector3* t, int part, int index) override {
      if (!TestTriangleAgainstAabb2(t, aabb_min, aabb_max)) return;
      ++counts->in_boxes;
      if (beyond_a_face(t) || bullet_separated(t)) return;  // the first culls more
      ++counts->tested;
      btDispatcher* dispatcher = algorithm->m_dispatcher;
      btTriangleShape shape(t[0], t[1], t[2]);
      shape.setMargin(triangle_margin);
      btCollisionObjectWrapper wrap(mesh, &shape, mesh->getCollisionObject(), mesh->getWorldTransform(), part, index);
      btCollisionAlgorithm* pair = dispatcher->findAlgorithm(convex, &wrap, algorithm->manifold_, BT_CONTACT_POINT_ALGORITHMS);
      const btCollisionObjectWrapper* saved = nullptr;
      const bool mesh_is_0 = result->getBody0Internal() == mesh->getCollisionObject();
      if (mesh_is_0) {
        saved = result->getBody0Wrap();
        result->setBody0Wrap(&wrap);
        result->setShapeIdentifiersA(part, index);
      } else {
        saved = result->getBody1Wrap();
        result->setBody1Wrap(&wrap);
        result->setShapeIdentifiersB(part, index);
      }
      pair->processCollision(convex, &wrap, *info, result);
      if (mesh_is_0)
        result->setBody0Wrap(saved);
      else
        result->setBody1Wrap(saved);
      pair->~btCollisionAlgorithm();
      dispatcher->freeCollisionAlgorithm(pair);
    }
  };
  btPersistentManifold* manifold_ = nullptr;
  bool swapped_;
  TriangleCounts* counts_;
};

// gContactAddedCallback is Bullet's one global hook; this module is Bullet's only user.
void install_edge_callback() {
  static std::once_flag once;
  std::call_once(once, [] { gContactAddedCallback = smooth_edge_contact; });
}

}  // namespace

struct GraspSimulator::Impl {
  SimulationOptions options;
  // Body frame: the centre of mass and the principal axes of inertia (Bullet wants a diagonal
  // inertia tensor in the body frame).
  Eigen::Matrix3d R = Eigen::Matrix3d::Identity();
  geom::Vec3 com = geom::Vec3::Zero();
  geom::Vec3 principal_inertia = geom::Vec3::Ones();  // kg m^2
  std::vector<std::vector<btScalar>> part_points;     // per part, xyz in the body frame
  std::vector<HullPlanes> part_planes;                // per part, in the body frame
};

GraspSimulator::GraspSimulator(const ConvexDecomposition& object, const SimulationOptions& options)
    : impl_(std::make_unique<Impl>()) {
  require(!object.parts.empty(), "GraspSimulator: the object has no convex parts.");
  require(options.steps >= 0 && options.time_step_s > 0 && options.solver_iterations > 0 &&
              options.object_mass_kg > 0 && options.collision_margin_m >= 0,
          "GraspSimulator: steps >= 0, time step, solver iterations and mass > 0 and margin >= 0 are needed.");
  // Absurd values made a simulation of NaN that was reported as a result (gravity 1e308 or NaN).
  require(options.gravity.allFinite() && options.gravity.norm() <= 1e3,
          "GraspSimulator: gravity must be finite and at most 1000 m/s^2 (about 100 g); got (" +
              std::to_string(options.gravity.x()) + ", " + std::to_string(options.gravity.y()) + ", " +
              std::to_string(options.gravity.z()) + ").");
  for (const double v : {options.time_step_s, options.object_mass_kg, options.object_friction, options.hand_friction,
                         options.object_restitution, options.hand_restitution, options.collision_margin_m,
                         options.constraint_force_mixing})
    require(std::isfinite(v) && v >= 0 && v <= 1e6, "GraspSimulator: every option must be a finite number in [0, 1e6].");
  require(options.time_step_s <= 1 && options.steps <= 100000,
          "GraspSimulator: the time step must be at most 1 s and the steps at most 100,000.");
  require(object.inertia_per_kg.allFinite() && object.center_of_mass.allFinite(),
          "GraspSimulator: the object's mass properties are not finite.");
  auto& m = *impl_;
  m.options = options;
  m.com = object.center_of_mass;
  Eigen::SelfAdjointEigenSolver<Eigen::Matrix3d> eig(0.5 * (object.inertia_per_kg + object.inertia_per_kg.transpose()));
  require(eig.info() == Eigen::Success && eig.eigenvalues().minCoeff() > 0,
          "GraspSimulator: the object's inertia tensor is not positive definite.");
  m.R = eig.eigenvectors();
  if (m.R.determinant() < 0) m.R.col(2) = -m.R.col(2);
  m.principal_inertia = eig.eigenvalues() * options.object_mass_kg;
  for (const auto& part : object.parts) {
    require(part.num_vertices() >= 4, "GraspSimulator: a convex part has fewer than four vertices.");
    std::vector<btScalar> pts;
    pts.reserve(std::size_t(part.num_vertices()) * 3);
    for (int v = 0; v < part.num_vertices(); ++v) {
      const geom::Vec3 local = m.R.transpose() * (part.vertex(v) - m.com);
      for (int c = 0; c < 3; ++c) pts.push_back(btScalar(local[c]));
    }
    HullPlanes planes;
    for (int f = 0; f < part.num_faces(); ++f) {
      const geom::Vec3 a = part.vertex(part.F(f, 0)), b = part.vertex(part.F(f, 1)), c = part.vertex(part.F(f, 2));
      const geom::Vec3 n = m.R.transpose() * (b - a).cross(c - a);
      if (!(n.norm() > 0)) continue;
      const btVector3 u(btScalar(n.x() / n.norm()), btScalar(n.y() / n.norm()), btScalar(n.z() / n.norm()));
      bool known = false;
      for (const btVector3& v : planes.normals) known = known || u.dot(v) > btScalar(1 - 1e-9);
      if (known) continue;
      // The offset supports every point, so the test is exact whatever the faces are.
      btScalar d = -BT_LARGE_FLOAT;
      for (std::size_t i = 0; i < pts.size(); i += 3) d = std::max(d, u.dot(btVector3(pts[i], pts[i + 1], pts[i + 2])));
      planes.normals.push_back(u);
      planes.offsets.push_back(d);
    }
    m.part_points.push_back(std::move(pts));
    m.part_planes.push_back(std::move(planes));
  }
}

GraspSimulator::~GraspSimulator() = default;
GraspSimulator::GraspSimulator(GraspSimulator&&) noexcept = default;
GraspSimulator& GraspSimulator::operator=(GraspSimulator&&) noexcept = default;
const SimulationOptions& GraspSimulator::options() const { return impl_->options; }

SimulationResult GraspSimulator::simulate(const geom::Mesh& hand) const {
  const auto t0 = std::chrono::steady_clock::now();
  const auto& m = *impl_;
  const auto& o = m.options;
  SimulationResult result;

  btDefaultCollisionConfiguration config;
  btCollisionDispatcher dispatcher(&config);
  TriangleCounts counts;
  HullMeshAlgorithm::CreateFunc hull_mesh, mesh_hull;
  mesh_hull.m_swapped = true;
  hull_mesh.counts = mesh_hull.counts = &counts;
  if (o.cull_separated_triangles) {
    dispatcher.registerCollisionCreateFunc(CONVEX_HULL_SHAPE_PROXYTYPE, TRIANGLE_MESH_SHAPE_PROXYTYPE, &hull_mesh);
    dispatcher.registerCollisionCreateFunc(TRIANGLE_MESH_SHAPE_PROXYTYPE, CONVEX_HULL_SHAPE_PROXYTYPE, &mesh_hull);
  }
  btDbvtBroadphase broadphase;
  btSequentialImpulseConstraintSolver solver;
  btDiscreteDynamicsWorld world(&dispatcher, &broadphase, &solver, &config);
  world.setGravity(btVector3(btScalar(o.gravity.x()), btScalar(o.gravity.y()), btScalar(o.gravity.z())));
  auto& solver_info = world.getSolverInfo();
  solver_info.m_numIterations = o.solver_iterations;
  solver_info.m_globalCfm = btScalar(o.constraint_force_mixing);
  // pybullet's world defaults (PhysicsServerCommandProcessor::createEmptyDynamicsWorld).
  solver_info.m_linearSlop = btScalar(1e-5);
  solver_info.m_warmstartingFactor = btScalar(0.1);
  solver_info.m_leastSquaresResidualThreshold = btScalar(1e-7);
  solver_info.m_frictionERP = btScalar(0.2);

  // Hand: static concave triangle mesh.
  std::vector<btScalar> hand_xyz;
  std::vector<int> hand_idx;
  std::unique_ptr<btTriangleIndexVertexArray> hand_array;
  std::unique_ptr<btBvhTriangleMeshShape> hand_shape;
  std::unique_ptr<btTriangleInfoMap> edge_info;
  std::unique_ptr<btRigidBody> hand_body;
  if (!hand.empty()) {
    geom::validate(hand, "hand mesh");
    hand_xyz.resize(std::size_t(hand.num_vertices()) * 3);
    for (int v = 0; v < hand.num_vertices(); ++v)
      for (int c = 0; c < 3; ++c) hand_xyz[std::size_t(v) * 3 + c] = btScalar(hand.V(v, c));
    hand_idx.assign(hand.F.data(), hand.F.data() + hand.F.size());
    hand_array = std::make_unique<btTriangleIndexVertexArray>(hand.num_faces(), hand_idx.data(), int(3 * sizeof(int)),
                                                              hand.num_vertices(), hand_xyz.data(),
                                                              int(3 * sizeof(btScalar)));
    hand_shape = std::make_unique<btBvhTriangleMeshShape>(hand_array.get(), true);
    hand_shape->setMargin(btScalar(o.collision_margin_m));
    if (o.smooth_internal_edges) {
      install_edge_callback();
      edge_info = std::make_unique<btTriangleInfoMap>();
      btGenerateInternalEdgeInfo(hand_shape.get(), edge_info.get());
    }
    btRigidBody::btRigidBodyConstructionInfo info(0, nullptr, hand_shape.get());
    info.m_friction = btScalar(o.hand_friction);
    info.m_restitution = btScalar(o.hand_restitution);
    hand_body = std::make_unique<btRigidBody>(info);
    if (o.smooth_internal_edges)
      hand_body->setCollisionFlags(hand_body->getCollisionFlags() | btCollisionObject::CF_CUSTOM_MATERIAL_CALLBACK);
    world.addRigidBody(hand_body.get());
    result.hand_triangles = hand.num_faces();
  }

  // Object: a compound of convex hulls in its principal frame.
  btCompoundShape compound(true, int(m.part_points.size()));
  std::vector<std::unique_ptr<btConvexHullShape>> hulls;
  btTransform identity;
  identity.setIdentity();
  for (std::size_t p = 0; p < m.part_points.size(); ++p) {
    const auto& pts = m.part_points[p];
    hulls.push_back(std::make_unique<btConvexHullShape>(pts.data(), int(pts.size() / 3), int(3 * sizeof(btScalar))));
    hulls.back()->setUserPointer(const_cast<HullPlanes*>(&m.part_planes[p]));  // read only, by HullMeshAlgorithm
    hulls.back()->setMargin(btScalar(o.collision_margin_m));
    // The hull caches its bounding box with the margin it had (Bullet's default 4 cm): redo it,
    // or every part overlaps most of the hand's triangles.
    hulls.back()->recalcLocalAabb();
    compound.addChildShape(identity, hulls.back().get());
  }
  compound.setMargin(btScalar(o.collision_margin_m));
  btMatrix3x3 basis(btScalar(m.R(0, 0)), btScalar(m.R(0, 1)), btScalar(m.R(0, 2)),
                    btScalar(m.R(1, 0)), btScalar(m.R(1, 1)), btScalar(m.R(1, 2)),
                    btScalar(m.R(2, 0)), btScalar(m.R(2, 1)), btScalar(m.R(2, 2)));
  const btTransform start(basis, btVector3(btScalar(m.com.x()), btScalar(m.com.y()), btScalar(m.com.z())));
  const btVector3 inertia(btScalar(m.principal_inertia.x()), btScalar(m.principal_inertia.y()),
                          btScalar(m.principal_inertia.z()));
  btRigidBody::btRigidBodyConstructionInfo info(btScalar(o.object_mass_kg), nullptr, &compound, inertia);
  info.m_startWorldTransform = start;
  info.m_friction = btScalar(o.object_friction);
  info.m_restitution = btScalar(o.object_restitution);
  btRigidBody body(info);
  body.setActivationState(DISABLE_DEACTIVATION);  // no sleeping: every step integrates
  world.addRigidBody(&body);

  // maxSubSteps = 0: exactly one internal step of time_step_s per call, no interpolation.
  for (int s = 0; s < o.steps; ++s) world.stepSimulation(btScalar(o.time_step_s), 0);
  result.triangles_in_boxes = counts.in_boxes;
  result.triangle_tests = counts.tested;
  for (int i = 0; i < dispatcher.getNumManifolds(); ++i)
    result.contact_points += dispatcher.getManifoldByIndexInternal(i)->getNumContacts();

  const btTransform& end = body.getWorldTransform();
  result.com_start = m.com;
  result.com_end = geom::Vec3(double(end.getOrigin().x()), double(end.getOrigin().y()), double(end.getOrigin().z()));
  result.displacement_cm = 100.0 * (result.com_end - result.com_start).norm();
  const btQuaternion turn = end.getRotation() * start.getRotation().inverse();
  const double w = std::min(1.0, std::abs(double(turn.getW())));
  result.rotation_deg = 2.0 * std::acos(w) * 180.0 / M_PI;

  world.removeRigidBody(&body);
  if (hand_body) world.removeRigidBody(hand_body.get());
  result.time_ms = std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - t0).count();
  return result;
}

double free_fall_displacement_cm(const SimulationOptions& o) {
  const double n = o.steps;
  return 100.0 * o.gravity.norm() * o.time_step_s * o.time_step_s * n * (n + 1) / 2.0;
}

double simulation_displacement_cm(const geom::Mesh& hand, const geom::Mesh& closed_object,
                                  const SimulationOptions& options, const ConvexDecompositionOptions& decomposition) {
  return GraspSimulator(convex_decomposition(closed_object, decomposition), options).simulate(hand).displacement_cm;
}

}  // namespace oakink::metrics
