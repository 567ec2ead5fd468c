#include <gtest/gtest.h>

#include <limits>
#include <string>

#include "oakink/core/errors.hpp"
#include "oakink/metrics/convex_decomposition.hpp"
#include "oakink/metrics/simulation.hpp"
#include "shapes.hpp"

namespace oakink::metrics {
namespace {

using geom::Vec3;

SimulationOptions z_up() {
  SimulationOptions o;
  o.gravity = Vec3(0, 0, -9.8);
  return o;
}

TEST(Simulation, FreeFallMatchesTheDiscreteIntegrator) {
  // n steps of v += g dt, x += v dt: |g| dt^2 n (n + 1) / 2.
  const SimulationOptions o;
  const double expected = 100 * 9.8 * (1.0 / 240) * (1.0 / 240) * 35 * 36 / 2;
  EXPECT_NEAR(free_fall_displacement_cm(o), expected, 1e-12);
  EXPECT_NEAR(expected, 10.71875, 1e-5);
  EXPECT_NEAR(100 * 0.5 * 9.8 * std::pow(35.0 / 240, 2), 10.421, 1e-3);  // the continuous value

  const geom::Mesh ball = testing::sphere(Vec3(0, 0, 0), 0.03, 2);
  const GraspSimulator sim(convex_decomposition(ball), o);
  const geom::Mesh far_hand = testing::box(Vec3(1, 1, 1), Vec3(1.1, 1.1, 1.1));
  const auto r = sim.simulate(far_hand);
  EXPECT_NEAR(r.displacement_cm, expected, 1e-6 * expected);
  // Default gravity is +y (the reference scripts' frame).
  EXPECT_NEAR(r.com_end.y() - r.com_start.y(), expected / 100, 1e-8);
  EXPECT_NEAR(r.rotation_deg, 0.0, 1e-6);
  EXPECT_NEAR(sim.simulate(geom::Mesh{}).displacement_cm, expected, 1e-6 * expected);
}

// A 3 cm ball pinched between two static plates that press 1 mm into it from +-x.
geom::Mesh plates(double gap_half_m) {
  const geom::Mesh a = testing::box(Vec3(gap_half_m, -0.04, -0.04), Vec3(gap_half_m + 0.01, 0.04, 0.04));
  const geom::Mesh b = testing::box(Vec3(-gap_half_m - 0.01, -0.04, -0.04), Vec3(-gap_half_m, 0.04, 0.04));
  return geom::concatenate({&a, &b});
}

TEST(Simulation, PinchedBallStaysAndAFreeOneFalls) {
  const geom::Mesh ball = testing::sphere(Vec3(0, 0, 0), 0.03, 3);
  const GraspSimulator sim(convex_decomposition(ball), z_up());
  const auto held = sim.simulate(plates(0.029));
  EXPECT_LT(held.displacement_cm, 0.5) << held.displacement_cm;
  const auto loose = sim.simulate(plates(0.035));
  EXPECT_NEAR(loose.displacement_cm, free_fall_displacement_cm(z_up()), 1e-6);
  // The narrow phase's counts: the held ball's plates reach GJK and leave contacts; the
  // loose plates (5 mm from the ball) never pass the culling, and no contact remains.
  EXPECT_GT(held.triangle_tests, 0);
  EXPECT_GE(held.triangles_in_boxes, held.triangle_tests);
  EXPECT_GT(held.contact_points, 0);
  EXPECT_EQ(loose.triangle_tests, 0);
  EXPECT_EQ(loose.contact_points, 0);
  EXPECT_EQ(sim.simulate(geom::Mesh{}).triangles_in_boxes, 0);
}

// Non-finite or absurd options are refused (gravity 1e308 or NaN gave a displacement of NaN,
// reported as a result with exit status 0).
TEST(Simulation, RefusesNonFiniteAndAbsurdOptions) {
  const ConvexDecomposition ball = convex_decomposition(testing::sphere(Vec3(0, 0, 0), 0.03, 2));
  const double nan = std::numeric_limits<double>::quiet_NaN(), inf = std::numeric_limits<double>::infinity();
  for (const Vec3& g : {Vec3(nan, 0, 0), Vec3(0, 1e308, 0), Vec3(0, 0, -inf), Vec3(2000, 0, 0)}) {
    SimulationOptions o;
    o.gravity = g;
    try {
      GraspSimulator sim(ball, o);
      ADD_FAILURE() << "gravity " << g.transpose() << " accepted";
    } catch (const InvalidInputError& e) {
      EXPECT_NE(std::string(e.what()).find("gravity must be finite"), std::string::npos) << e.what();
    }
  }
  SimulationOptions o;
  o.object_mass_kg = inf;
  EXPECT_THROW(GraspSimulator(ball, o), InvalidInputError);
  o = SimulationOptions{};
  o.object_friction = nan;
  EXPECT_THROW(GraspSimulator(ball, o), InvalidInputError);
  o = SimulationOptions{};
  o.gravity = Vec3(0, 0, -98.0);  // 10 g is a legitimate stress test
  EXPECT_NO_THROW(GraspSimulator(ball, o));
}

TEST(Simulation, IsDeterministic) {
  const geom::Mesh ball = testing::sphere(Vec3(0, 0, 0), 0.03, 3);
  const GraspSimulator sim(convex_decomposition(ball), z_up());
  const geom::Mesh hand = plates(0.0285);
  const auto a = sim.simulate(hand), b = sim.simulate(hand);
  EXPECT_EQ(a.com_end, b.com_end);
  EXPECT_EQ(a.displacement_cm, b.displacement_cm);
}

// A cup (axis z, open at the top) under gravity -z, against its decomposition and its single
// convex hull. The cup is built once for both tests.
struct CupBodies {
  testing::CupShape cup;
  ConvexDecomposition decomposed, hull;
  CupBodies() {
    const geom::Mesh mesh = testing::cup_mesh(cup);
    decomposed = convex_decomposition(mesh);
    hull = single_convex_hull(mesh);
  }
};
const CupBodies& cup_bodies() {
  static const CupBodies bodies;
  return bodies;
}

TEST(Simulation, RodInTheCavityDoesNotTouchTheDecomposedCup) {
  // A static rod reaching 1 cm into the cavity from above touches nothing while the cup
  // falls: free fall exactly. The single hull fills the cavity and collides with it.
  const auto& c = cup_bodies();
  const geom::Mesh rod = testing::box(Vec3(-0.008, -0.008, c.cup.height - 0.01), Vec3(0.008, 0.008, 0.25));
  const double free_fall = free_fall_displacement_cm(z_up());
  EXPECT_NEAR(GraspSimulator(c.decomposed, z_up()).simulate(rod).displacement_cm, free_fall, 1e-6);
  EXPECT_GT(std::abs(GraspSimulator(c.hull, z_up()).simulate(rod).displacement_cm - free_fall), 0.5);
}

TEST(Simulation, CupPinchedAtItsWallStays) {
  // A "finger" inside the cavity and a "thumb" outside press 0.5 mm into the +x wall.
  const auto& c = cup_bodies();
  const geom::Mesh finger = testing::box(Vec3(c.cup.r_in - 0.01, -0.01, 0.06), Vec3(c.cup.r_in + 0.0005, 0.01, 0.09));
  const geom::Mesh thumb = testing::box(Vec3(c.cup.r_out - 0.0005, -0.01, 0.06), Vec3(c.cup.r_out + 0.01, 0.01, 0.09));
  const geom::Mesh pinch = geom::concatenate({&finger, &thumb});
  const auto held = GraspSimulator(c.decomposed, z_up()).simulate(pinch);
  EXPECT_LT(held.displacement_cm, 0.5) << held.displacement_cm;
  // The finger is deep inside the single hull, which is thrown out of the grasp.
  EXPECT_GT(GraspSimulator(c.hull, z_up()).simulate(pinch).displacement_cm, 2.0);
}

TEST(Simulation, TriangleCullingChangesNothing) {
  // The plane test before Bullet's per-triangle GJK only skips triangles that cannot make a
  // contact: with and without it every step is the same, bit for bit. Scenes with many hand
  // triangles near the object: two finely tessellated "fingertips" (spheres of 1 cm, 1280
  // triangles each) pinching a ball 0.6 mm deep, and the fingertips pressing the cup's wall
  // from inside and outside, where the object slips and turns a little.
  auto tips = [](const Vec3& a, const Vec3& b) {
    const geom::Mesh s = testing::sphere(a, 0.01, 3), t = testing::sphere(b, 0.01, 3);
    return geom::concatenate({&s, &t});
  };
  SimulationOptions culled = z_up(), plain = z_up();
  plain.cull_separated_triangles = false;
  const geom::Mesh ball = testing::sphere(Vec3(0, 0, 0), 0.03, 3);
  const ConvexDecomposition ball_parts = convex_decomposition(ball);
  const geom::Mesh pinch = tips(Vec3(0.0394, 0, 0.002), Vec3(-0.0394, 0, 0.002));
  const auto a = GraspSimulator(ball_parts, culled).simulate(pinch);
  const auto b = GraspSimulator(ball_parts, plain).simulate(pinch);
  EXPECT_EQ(a.com_end, b.com_end);
  EXPECT_EQ(a.rotation_deg, b.rotation_deg);
  // The tips touch the ball (it slips between them, so the contacts are many and changing):
  // not a free fall, which would move it free_fall_displacement_cm exactly.
  EXPECT_LT(a.displacement_cm, free_fall_displacement_cm(z_up()) - 0.1);

  const auto& c = cup_bodies();
  const geom::Mesh wall = tips(Vec3(c.cup.r_in - 0.0096, 0, 0.07), Vec3(c.cup.r_out + 0.0096, 0.003, 0.075));
  const auto d = GraspSimulator(c.decomposed, culled).simulate(wall);
  const auto e = GraspSimulator(c.decomposed, plain).simulate(wall);
  EXPECT_EQ(d.com_end, e.com_end);
  EXPECT_EQ(d.rotation_deg, e.rotation_deg);
  EXPECT_GT(std::abs(d.displacement_cm - free_fall_displacement_cm(z_up())), 1e-3);  // the tips touch it
}

TEST(Simulation, OneOffFunction) {
  const geom::Mesh ball = testing::sphere(Vec3(0, 0, 0), 0.03, 2);
  EXPECT_NEAR(simulation_displacement_cm(geom::Mesh{}, ball), free_fall_displacement_cm(), 1e-6);
}

}  // namespace
}  // namespace oakink::metrics
