// `oakink mesh ...`: inspect, query and repair mesh files.
#include <fstream>
#include <iomanip>
#include <iostream>
#include <nlohmann/json.hpp>
#include <sstream>

#include "commands.hpp"
#include "oakink/core/errors.hpp"
#include "oakink/core/files.hpp"
#include "oakink/geom/checks.hpp"
#include "oakink/geom/io.hpp"
#include "oakink/geom/sdf.hpp"
#include "oakink/geom/watertight.hpp"

namespace oakink::cli {
namespace {

using geom::MatX3d;

std::vector<double> to_vec(const geom::Vec3& v) { return {v.x(), v.y(), v.z()}; }

void mesh_info(const std::string& file, bool weld, bool json) {
  geom::ReadOptions opt;
  opt.weld = weld;
  geom::Mesh mesh = geom::read_mesh(file, opt);
  geom::TopologyReport topo = geom::check_topology(mesh);
  geom::AABB box = geom::bounding_box(mesh);
  double volume = geom::signed_volume(mesh);
  double area = geom::surface_area(mesh);
  if (json) {
    nlohmann::json j;
    j["file"] = file;
    j["vertices"] = mesh.num_vertices();
    j["faces"] = mesh.num_faces();
    j["welded"] = weld;
    j["watertight"] = topo.watertight;
    j["manifold"] = topo.manifold;
    j["consistently_oriented"] = topo.oriented;
    j["boundary_edges"] = topo.boundary_edges;
    j["nonmanifold_edges"] = topo.nonmanifold_edges;
    j["degenerate_faces"] = topo.degenerate_faces;
    j["components"] = topo.components;
    j["volume_m3"] = volume;
    j["area_m2"] = area;
    j["bbox_min_m"] = to_vec(box.min);
    j["bbox_max_m"] = to_vec(box.max);
    j["bbox_size_m"] = to_vec(box.extent());
    if (volume != 0) j["center_of_mass_m"] = to_vec(geom::center_of_mass(mesh));
    print_line(j.dump(2));
    return;
  }
  std::ostringstream out;
  out << std::setprecision(6);
  out << file << "\n"
      << "  vertices " << mesh.num_vertices() << ", faces " << mesh.num_faces() << (weld ? " (welded)" : "") << "\n"
      << "  watertight " << (topo.watertight ? "yes" : "no") << ", manifold " << (topo.manifold ? "yes" : "no")
      << ", consistently oriented " << (topo.oriented ? "yes" : "no") << "\n"
      << "  " << topo.summary() << "\n"
      << "  volume " << volume * 1e6 << " cm^3" << (topo.watertight ? "" : " (mesh not closed: approximate)") << "\n"
      << "  area " << area * 1e4 << " cm^2\n"
      << "  bbox min (m) " << box.min.transpose() << "\n"
      << "  bbox max (m) " << box.max.transpose() << "\n"
      << "  bbox size (cm) " << (box.extent() * 100).transpose();
  print_line(out.str());
}

MatX3d read_points(const std::string& path) {
  std::istringstream in(read_file(path, "points file"));
  std::vector<double> xyz;
  std::string line;
  int line_no = 0;
  while (std::getline(in, line)) {
    ++line_no;
    for (char& c : line)
      if (c == ',') c = ' ';
    auto hash = line.find('#');
    if (hash != std::string::npos) line.resize(hash);
    std::istringstream ls(line);
    double v[3];
    int n = 0;
    while (n < 3 && ls >> v[n]) ++n;
    if (n == 0 && line.find_first_not_of(" \t\r") == std::string::npos) continue;
    std::string rest;
    if (n != 3 || (ls >> rest))
      throw IOError(path + ":" + std::to_string(line_no) + ": expected three numbers x y z (metres)");
    for (double c : v)
      if (!std::isfinite(c)) throw IOError(path + ":" + std::to_string(line_no) + ": non-finite coordinate");
    xyz.insert(xyz.end(), v, v + 3);
  }
  MatX3d P(Eigen::Index(xyz.size() / 3), 3);
  for (Eigen::Index i = 0; i < P.rows(); ++i) P.row(i) << xyz[3 * i], xyz[3 * i + 1], xyz[3 * i + 2];
  return P;
}

void mesh_sdf(const std::string& file, const std::string& points_file, const std::string& method) {
  geom::ReadOptions opt;
  opt.weld = true;
  geom::Mesh mesh = geom::read_mesh(file, opt);
  MatX3d P = read_points(points_file);
  geom::SignMethod m = method == "pseudonormal" ? geom::SignMethod::PseudoNormal : geom::SignMethod::WindingNumber;
  Eigen::VectorXd d = geom::signed_distance(mesh, P, m);
  std::ostringstream out;
  out << std::setprecision(9);
  for (Eigen::Index i = 0; i < d.size(); ++i) out << d[i] << "\n";
  std::cout << out.str();
}

void mesh_watertight(const std::string& in, const std::string& out, double pitch_mm, bool quiet) {
  geom::ReadOptions opt;
  opt.weld = true;
  geom::Mesh mesh = geom::read_mesh(in, opt);
  geom::WatertightOptions w;
  w.pitch_m = pitch_mm * 1e-3;
  geom::WatertightReport report;
  geom::Mesh closed = geom::make_watertight(mesh, w, &report);
  geom::write_mesh(out, closed);
  if (!quiet) {
    geom::TopologyReport topo = geom::check_topology(closed);
    std::cerr << "wrote " << out << ": " << closed.num_vertices() << " vertices, " << closed.num_faces()
              << " faces, watertight " << (topo.watertight ? "yes" : "no") << "; " << report.summary() << "\n";
  }
}

void add_mesh_commands(CLI::App& app) {
  auto* mesh = app.add_subcommand("mesh", "Inspect, query and repair mesh files (OBJ, PLY)");
  mesh->require_subcommand(1);

  auto* info = mesh->add_subcommand("info", "Counts, watertightness, volume and bounding box of a mesh");
  static std::string info_file;
  static bool info_json = false, info_weld = false;
  info->add_option("FILE", info_file, "OBJ or PLY file")->required();
  info->add_flag("--json", info_json, "Print JSON (units in field names)");
  info->add_flag("--weld", info_weld, "Merge vertices split at texture seams before checking");
  info->callback([] { mesh_info(info_file, info_weld, info_json); });

  auto* sdf = mesh->add_subcommand("sdf", "Signed distance (m, negative inside) of points to a mesh, one per line");
  static std::string sdf_file, sdf_points, sdf_method = "winding";
  sdf->add_option("FILE", sdf_file, "OBJ or PLY file")->required();
  sdf->add_option("--points", sdf_points, "Text file with one point 'x y z' (m) per line")->required();
  sdf->add_option("--sign", sdf_method, "Sign method: winding (robust on open scans) or pseudonormal")
      ->check(CLI::IsMember({"winding", "pseudonormal"}));
  sdf->callback([] { mesh_sdf(sdf_file, sdf_points, sdf_method); });

  auto* wt = mesh->add_subcommand("watertight", "Write a closed, manifold, outward-oriented copy of a scan");
  static std::string wt_in, wt_out;
  static double wt_pitch_mm = 2.0;
  static bool wt_quiet = false;
  wt->add_option("IN", wt_in, "Input OBJ or PLY")->required();
  wt->add_option("OUT", wt_out, "Output OBJ or PLY")->required();
  wt->add_option("--pitch-mm", wt_pitch_mm, "Grid pitch in millimetres (holes narrower than ~2 pitches close)")
      ->check(CLI::PositiveNumber);
  wt->add_flag("--quiet", wt_quiet, "No report on stderr");
  wt->callback([] { mesh_watertight(wt_in, wt_out, wt_pitch_mm, wt_quiet); });
}

}  // namespace

OAKINK_REGISTER_COMMANDS(10, add_mesh_commands);

}  // namespace oakink::cli
