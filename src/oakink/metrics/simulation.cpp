#include "oakink/metrics/simulation.hpp"

#include <BulletCollision/CollisionDispatch/btInternalEdgeUtility.h>
#include <BulletCollision/CollisionShapes/btTriangleShape.h>
#include <btBulletDynamicsCommon.h>

#include <chrono>
#include <cstdio>
#include <cstdlib>
#include <cmath>
#include <algorithm>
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

// A convex hull (a part of the object) against the hand's triangle mesh: Bullet's
// btConvexConcaveCollisionAlgorithm, plus an exact separating-axis test along each
// triangle's normal before the per-triangle GJK. A triangle whose plane has the whole hull
// (with both margins and the manifold's contact threshold) on one side can produce no contact,
// so skipping it changes nothing but the time: most triangles of a grasping hand that overlap
// a part's bounding box are of that kind (the pinching finger's far side, neighbouring fingers).
class HullMeshAlgorithm : public btActivatingCollisionAlgorithm {
 public:
  HullMeshAlgorithm(const btCollisionAlgorithmConstructionInfo& ci, const btCollisionObjectWrapper* body0,
                    const btCollisionObjectWrapper* body1, bool swapped)
      : btActivatingCollisionAlgorithm(ci, body0, body1), swapped_(swapped) {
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
    const btTransform hull_in_mesh = mesh->getWorldTransform().inverse() * convex->getWorldTransform();
    Triangles cb;
    cb.algorithm = this;
    cb.convex = convex;
    cb.mesh = mesh;
    cb.info = &info;
    cb.result = result;
    cb.triangle_margin = concave->getMargin();
    cb.reach = hull->getMargin() + cb.triangle_margin + manifold_->getContactBreakingThreshold() + btScalar(1e-6);
    cb.points.resize(std::size_t(hull->getNumPoints()));
    for (int i = 0; i < hull->getNumPoints(); ++i) cb.points[std::size_t(i)] = hull_in_mesh * hull->getUnscaledPoints()[i];
    btVector3 lo, hi;
    hull->getAabb(hull_in_mesh, lo, hi);
    const btScalar extra = cb.triangle_margin + result->m_closestPointDistanceThreshold;
    concave->processAllTriangles(&cb, lo - btVector3(extra, extra, extra), hi + btVector3(extra, extra, extra));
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
      return new (mem) HullMeshAlgorithm(ci, body0, body1, m_swapped);
    }
  };

 private:
  // Per-triangle work of btConvexTriangleCallback::processTriangle, after the plane test.
  struct Triangles : public btTriangleCallback {
    HullMeshAlgorithm* algorithm = nullptr;
    const btCollisionObjectWrapper* convex = nullptr;
    const btCollisionObjectWrapper* mesh = nullptr;
    const btDispatcherInfo* info = nullptr;
    btManifoldResult* result = nullptr;
    btScalar triangle_margin = 0, reach = 0;
    std::vector<btVector3> points;  // hull vertices in the mesh's frame
    void processTriangle(btVector3* t, int part, int index) override {
      btVector3 n = (t[1] - t[0]).cross(t[2] - t[0]);
      const btScalar len = n.length();
      if (len > 0) {
        n /= len;
        const btScalar d = n.dot(t[0]);
        btScalar lo = BT_LARGE_FLOAT, hi = -BT_LARGE_FLOAT;
        for (const btVector3& p : points) {
          const btScalar s = n.dot(p) - d;
          lo = std::min(lo, s);
          hi = std::max(hi, s);
        }
        if (!std::getenv("XNOCULL") && (lo > reach || hi < -reach)) { return; }  // the triangle's plane separates it from the hull
        if (std::getenv("XCOUNT")) { static long n = 0; if (++n % 100000 == 0) std::fprintf(stderr, "processed %ld\n", n); }
      }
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
};

GraspSimulator::GraspSimulator(const ConvexDecomposition& object, const SimulationOptions& options)
    : impl_(std::make_unique<Impl>()) {
  require(!object.parts.empty(), "GraspSimulator: the object has no convex parts.");
  require(options.steps >= 0 && options.time_step_s > 0 && options.solver_iterations > 0 &&
              options.object_mass_kg > 0 && options.collision_margin_m >= 0,
          "GraspSimulator: steps >= 0, time step, solver iterations and mass > 0 and margin >= 0 are needed.");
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
    m.part_points.push_back(std::move(pts));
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
  HullMeshAlgorithm::CreateFunc hull_mesh, mesh_hull;
  mesh_hull.m_swapped = true;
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
  for (const auto& pts : m.part_points) {
    hulls.push_back(std::make_unique<btConvexHullShape>(pts.data(), int(pts.size() / 3), int(3 * sizeof(btScalar))));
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
