// `oakink demo`: a short tour of the geometry core on an analytic shape and, when the
// shared YCB scans are present, a real scan: mesh it / load it, close it, query it, draw it.
#include <chrono>
#include <filesystem>
#include <fstream>
#include <iostream>
#include <nlohmann/json.hpp>
#include <numbers>

#include "commands.hpp"
#include "oakink/core/errors.hpp"
#include "oakink/geom/checks.hpp"
#include "oakink/geom/io.hpp"
#include "oakink/geom/marching_cubes.hpp"
#include "oakink/geom/sdf.hpp"
#include "oakink/geom/watertight.hpp"
#include "oakink/render/raster.hpp"
#include "oakink/render/views.hpp"

namespace fs = std::filesystem;

namespace oakink::cli {
namespace {

using geom::Vec3;
using Clock = std::chrono::steady_clock;

double seconds_since(Clock::time_point t0) { return std::chrono::duration<double>(Clock::now() - t0).count(); }

// Torus around z: major radius R, minor r (m), sampled on a grid padded by 2 cells.
geom::Grid3 torus_grid(double R, double r, double pitch) {
  geom::Grid3 g;
  double half = R + r + 2 * pitch;
  g.origin = Vec3(-half, -half, -(r + 2 * pitch));
  g.pitch = pitch;
  g.nx = g.ny = int(std::ceil(2 * half / pitch)) + 1;
  g.nz = int(std::ceil(2 * (r + 2 * pitch) / pitch)) + 1;
  g.values.resize(std::size_t(g.nx) * g.ny * g.nz);
  for (int k = 0; k < g.nz; ++k)
    for (int j = 0; j < g.ny; ++j)
      for (int i = 0; i < g.nx; ++i) {
        Vec3 p = g.point(i, j, k);
        double q = std::hypot(p.x(), p.y()) - R;
        g.values[g.index(i, j, k)] = std::hypot(q, p.z()) - r;
      }
  return g;
}

nlohmann::json mesh_summary(const geom::Mesh& mesh) {
  geom::TopologyReport topo = geom::check_topology(mesh);
  geom::AABB box = geom::bounding_box(mesh);
  return {{"vertices", mesh.num_vertices()},
          {"faces", mesh.num_faces()},
          {"watertight", topo.watertight},
          {"boundary_edges", topo.boundary_edges},
          {"components", topo.components},
          {"volume_cm3", geom::signed_volume(mesh) * 1e6},
          {"area_cm2", geom::surface_area(mesh) * 1e4},
          {"bbox_size_cm", {box.extent().x() * 100, box.extent().y() * 100, box.extent().z() * 100}}};
}

// Max |grid - exact| over random points inside the grid box, and mean lookup cost.
nlohmann::json compare_grid(const geom::SignedDistance& exact, const geom::SdfGrid& grid, int samples) {
  const geom::Grid3& g = grid.grid();
  Vec3 hi = g.point(g.nx - 1, g.ny - 1, g.nz - 1);
  std::uint64_t state = 12345;
  auto uniform = [&] {
    state = state * 6364136223846793005ULL + 1442695040888963407ULL;
    return double(state >> 11) / double(1ULL << 53);
  };
  double max_err = 0, exact_s = 0, grid_s = 0;
  for (int s = 0; s < samples; ++s) {
    Vec3 p = g.origin + Vec3(uniform(), uniform(), uniform()).cwiseProduct(hi - g.origin);
    auto t0 = Clock::now();
    double e = exact(p);
    exact_s += seconds_since(t0);
    t0 = Clock::now();
    double v = grid.value(p);
    grid_s += seconds_since(t0);
    max_err = std::max(max_err, std::abs(e - v));
  }
  return {{"samples", samples},
          {"max_abs_error_mm", max_err * 1e3},
          {"exact_query_us", exact_s / samples * 1e6},
          {"grid_lookup_us", grid_s / samples * 1e6}};
}

void write_views(const std::string& path, const std::vector<const geom::Mesh*>& meshes, const std::string& title) {
  render::Scene scene;
  for (const geom::Mesh* m : meshes) scene.add(*m);
  auto intr = render::intrinsics_from_fov(384, 384, 35);
  auto cams = render::orbit_cameras(intr, render::bounding_sphere(scene.meshes()), 4, 25);
  render::RenderOptions opt;
  opt.supersample = 2;
  render::Image img = render::render_views(scene, cams, opt, {"front", "left", "back", "right"}, 4);
  render::write_png(path, render::add_caption(img, title));
}

void run_demo(const std::string& out_dir, const std::string& data_dir) {
  fs::create_directories(out_dir);
  nlohmann::json report;
  auto t_all = Clock::now();

  // 1. Analytic shape: a torus (R = 4 cm, r = 1.5 cm) meshed by marching cubes.
  std::cerr << "demo: meshing an analytic torus (R 4 cm, r 1.5 cm) at 1 mm pitch\n";
  auto t0 = Clock::now();
  const double R = 0.04, r = 0.015;
  geom::Mesh torus = geom::marching_cubes(torus_grid(R, r, 0.001));
  double mc_s = seconds_since(t0);
  nlohmann::json jt = mesh_summary(torus);
  jt["analytic_volume_cm3"] = 2 * std::numbers::pi * std::numbers::pi * R * r * r * 1e6;
  jt["analytic_area_cm2"] = 4 * std::numbers::pi * std::numbers::pi * R * r * 1e4;
  jt["marching_cubes_s"] = mc_s;
  geom::SignedDistance torus_sdf(torus);
  jt["sdf_at_center_of_tube_mm"] = torus_sdf(Vec3(R, 0, 0)) * 1e3;
  jt["sdf_at_origin_mm"] = torus_sdf(Vec3(0, 0, 0)) * 1e3;
  jt["analytic_sdf_at_origin_mm"] = (R - r) * 1e3;
  geom::write_mesh(out_dir + "/torus.ply", torus);
  write_views(out_dir + "/torus.png", {&torus}, "analytic torus, marching cubes");
  report["torus"] = jt;

  // 2. A real scan, when the shared data is there.
  fs::path scan = fs::path(data_dir) / "ycb" / "035_power_drill.obj";
  if (fs::exists(scan)) {
    std::cerr << "demo: loading " << scan.string() << "\n";
    geom::ReadOptions ro;
    ro.weld = true;
    t0 = Clock::now();
    geom::Mesh raw = geom::read_mesh(scan.string(), ro);
    double read_s = seconds_since(t0);
    nlohmann::json js;
    js["file"] = scan.string();
    js["read_s"] = read_s;
    js["as_loaded"] = mesh_summary(raw);
    std::cerr << "demo: making a watertight copy (2 mm pitch)\n";
    t0 = Clock::now();
    geom::WatertightReport wr;
    geom::Mesh closed = geom::make_watertight(raw, {}, &wr);
    js["watertight_s"] = seconds_since(t0);
    js["watertight"] = mesh_summary(closed);
    geom::write_mesh(out_dir + "/power_drill_watertight.ply", closed);
    std::cerr << "demo: signed distance grid (2 mm pitch) vs exact queries\n";
    t0 = Clock::now();
    geom::SignedDistance exact(raw);
    geom::SdfGrid grid(exact, geom::bounding_box(raw), 0.002, 0.01);
    js["sdf_grid_build_s"] = seconds_since(t0);
    js["sdf_grid_vs_exact"] = compare_grid(exact, grid, 2000);
    write_views(out_dir + "/power_drill.png", {&raw}, "YCB 035 power drill scan");
    report["scan"] = js;
  } else {
    std::cerr << "demo: " << scan.string() << " not found: skipping the real scan (pass --data DIR)\n";
    report["scan"] = nullptr;
  }
  report["total_s"] = seconds_since(t_all);
  std::ofstream(out_dir + "/demo.json") << report.dump(2) << "\n";
  print_line(report.dump(2));
  std::cerr << "demo: pictures and meshes in " << out_dir << "/ (torus.png" << (report["scan"].is_null() ? "" : ", power_drill.png")
            << "), summary in " << out_dir << "/demo.json\n";
}

void add_demo_command(CLI::App& app) {
  auto* demo = app.add_subcommand("demo", "Tour of the geometry core: mesh, close, query and draw shapes");
  static std::string out_dir = "oakink-demo", data_dir = "../shared/data";
  demo->add_option("--out", out_dir, "Output folder (created)")->capture_default_str();
  demo->add_option("--data", data_dir, "Folder holding ycb/*.obj scans")->capture_default_str();
  demo->callback([] { run_demo(out_dir, data_dir); });
}

}  // namespace

OAKINK_REGISTER_COMMANDS(1, add_demo_command);

}  // namespace oakink::cli
