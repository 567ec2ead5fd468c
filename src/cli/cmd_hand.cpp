// `oakink hand ...`: the hand model. export-open writes the open hand (MANO pickle and the
// own format), forward runs the layer on parameter sets, info describes a model file,
// check reports anatomical limit violations, render draws a posed hand coloured by region.
#include <filesystem>
#include <fstream>
#include <iostream>
#include <nlohmann/json.hpp>

#include "commands.hpp"
#include "oakink/core/errors.hpp"
#include "oakink/geom/checks.hpp"
#include "oakink/geom/io.hpp"
#include "oakink/hand/anatomy.hpp"
#include "oakink/hand/layer.hpp"
#include "oakink/hand/model_io.hpp"
#include "oakink/hand/open_hand.hpp"
#include "oakink/hand/params_json.hpp"
#include "oakink/hand/regions.hpp"
#include "oakink/render/raster.hpp"
#include "oakink/render/views.hpp"

namespace fs = std::filesystem;
using nlohmann::json;

namespace oakink::cli {
namespace {

using namespace oakink::hand;

// `open` / `open-left` are the embedded open hand; anything else is a file (MANO pickle or
// .oakhand). assets_dir: manotorch region/anchor files for models that lack them.
HandModel resolve_model(const std::string& spec, const std::string& assets_dir) {
  HandModel m = model_from_spec(spec);
  if (!assets_dir.empty()) apply_region_assets(m, load_region_assets(assets_dir, m.num_vertices()));
  return m;
}

// Parameter sets of a JSON file (params_json.hpp: "pose" 48 | "quat" 64 | "pca" N, "shape", "tsl").
using ParamSet = HandParams;
std::vector<ParamSet> read_params(const HandModel& m, const std::string& path) { return read_hand_params(m, path); }

template <class T>
json rows_json(const T* data, int rows) {
  json a = json::array();
  for (int r = 0; r < rows; ++r) a.push_back({data[3 * r], data[3 * r + 1], data[3 * r + 2]});
  return a;
}

// PLY path of parameter set b: PATH itself for one set, else PATH's stem + "_<b>.ply".
std::string ply_path(const std::string& path, int b, int B) {
  if (B == 1) return path;
  const fs::path p(path);
  return (p.parent_path() / (p.stem().string() + "_" + std::to_string(b) + ".ply")).string();
}

// The sets in chunks of kChunk through forward_many in precision T, each chunk's hands written
// out before the next is computed: memory stays at one chunk's vertices however many sets the
// file holds (100,000 sets as HandOutputs were 12 GB).
template <class T>
void forward_sets(const HandModel& m, const std::vector<ParamSet>& sets, std::ostream& out, const std::string& ply) {
  constexpr int kChunk = 1024;
  const HandLayer layer(m);
  const int B = int(sets.size()), S = m.num_shape(), V = m.num_vertices();
  const bool anchors = m.anchor_vertices.size() == std::size_t(kNumAnchors);
  std::vector<double> poses, shapes, tsls;
  std::vector<T> verts, kps, a(3 * kNumAnchors);
  out << "[";
  for (int b0 = 0; b0 < B; b0 += kChunk) {
    const int n = std::min(kChunk, B - b0);
    pack_hand_params(sets, std::size_t(b0), std::size_t(n), S, poses, shapes, tsls);
    verts.resize(std::size_t(n) * V * 3), kps.resize(std::size_t(n) * 63);
    layer.forward_many(n, poses.data(), shapes.data(), tsls.data(), verts.data(), kps.data());
    for (int i = 0; i < n; ++i) {
      const T* v = verts.data() + std::size_t(i) * V * 3;
      json e;
      e["verts_m"] = rows_json(v, V);
      e["joints21_m"] = rows_json(kps.data() + std::size_t(63) * i, 21);
      if (anchors) {
        anchor_positions(m, v, a.data());  // in the output's precision
        e["anchors_m"] = rows_json(a.data(), kNumAnchors);
      }
      out << (b0 + i ? "," : "") << e.dump();
      if (!ply.empty()) {  // the posed mesh, labelled by region, for `oakink render`
        geom::Mesh mesh;
        mesh.V = Eigen::Map<const Eigen::Matrix<T, Eigen::Dynamic, 3, Eigen::RowMajor>>(v, V, 3).template cast<double>();
        mesh.F = m.faces;
        mesh.labels = m.vertex_regions;
        geom::write_mesh(ply_path(ply, b0 + i, B), mesh);
      }
    }
  }
  out << "]\n";
}

void hand_forward(const std::string& model_spec, const std::string& assets, const std::string& params_path,
                  const std::string& out_path, const std::string& ply, const std::string& precision) {
  const Precision prec = parse_precision(precision);
  const HandModel m = resolve_model(model_spec, assets);
  const std::vector<ParamSet> sets = read_params(m, params_path);
  const int B = int(sets.size());
  const bool anchors = m.anchor_vertices.size() == std::size_t(kNumAnchors);
  const std::string tmp = out_path + ".tmp";  // renamed onto out_path when whole
  {
    std::ofstream out(tmp);
    if (!out) throw IOError("cannot write " + out_path + ".");
    auto drop_tmp = [&] {
      std::error_code ec;
      fs::remove(tmp, ec);
    };
    try {
      if (prec == Precision::Float32)
        forward_sets<float>(m, sets, out, ply);
      else
        forward_sets<double>(m, sets, out, ply);
    } catch (...) {  // nothing half written is left behind
      out.close();
      drop_tmp();
      throw;
    }
    out.close();
    if (!out) {
      drop_tmp();
      throw IOError("failed writing " + out_path + " (is the disk full?).");
    }
  }
  fs::rename(tmp, out_path);
  std::cerr << "wrote " << out_path << ": " << B << " hand" << (B == 1 ? "" : "s") << " of " << m.num_vertices()
            << " vertices in " << precision_name(prec)
            << (anchors ? " with 32 anchors" : " (no anchors: pass --assets DIR for a MANO file)") << "\n";
}

json open_hand_info(const HandModel& m) {
  const Mat16x3 J = m.J_regressor * m.v_template;
  geom::Mesh mesh;
  mesh.V = m.v_template;
  mesh.F = m.faces;
  const auto topo = geom::check_topology(mesh);
  json names = json::array();
  for (const auto& n : open_hand_shape_names()) names.push_back(n);
  return {{"name", m.name},
          {"format", "embedded open hand"},
          {"side", m.side == Side::Right ? "right" : "left"},
          {"vertices", m.num_vertices()},
          {"faces", int(m.faces.rows())},
          {"joints", m.num_joints()},
          {"shape_components", names},
          {"pose_components", int(m.hands_components.rows())},
          {"pose_blend_shapes", false},
          {"tip_vertex_ids", m.tip_vertex_ids},
          {"regions", kNumRegions},
          {"anchors", int(m.anchor_vertices.size())},
          {"watertight", topo.watertight},
          {"volume_cm3", geom::signed_volume(mesh) * 1e6},
          {"wrist_to_middle_tip_cm", (m.v_template.row(m.tip_vertex_ids[2]) - J.row(0)).norm() * 100}};
}

void hand_info(const std::string& spec) {
  if (spec == "open" || spec == "open-right" || spec == "open-left") {
    print_line(open_hand_info(open_hand(spec == "open-left" ? Side::Left : Side::Right)).dump(2));
    return;
  }
  if (!fs::exists(spec)) throw IOError("model file " + spec + " does not exist.");
  const HandFileInfo info = describe_hand_file(spec);
  print_line(to_json(info).dump(2));
  // The description is printed either way; a file that does not load is a refusal (exit 1).
  if (!info.loads) throw InvalidInputError(info.error);
}

void hand_export_open(const std::string& dir) {
  fs::create_directories(dir);
  json written = json::array();
  for (Side side : {Side::Right, Side::Left}) {
    const HandModel m = open_hand(side);
    const std::string stem = (fs::path(dir) / (side == Side::Right ? "open_hand_right" : "open_hand_left")).string();
    save_mano_pickle(m, stem + ".pkl");
    save_model(m, stem + ".oakhand");
    save_region_assets(stem + "_assets", m);
    geom::Mesh mesh;
    mesh.V = m.v_template;
    mesh.F = m.faces;
    mesh.labels = m.vertex_regions;
    geom::write_mesh(stem + ".ply", mesh);
    for (const char* ext : {".pkl", ".oakhand", ".ply", "_assets"}) written.push_back(stem + ext);
  }
  print_line(json{{"written", written},
                  {"note", "MANO-format pickles load in manopth / manotorch / smplx (with chumpy); *_assets hold "
                           "face_vertex_idx.txt, anchor_weight.txt, merged_vertex_assignment.txt"}}
                 .dump(2));
}

void hand_check(const std::string& model_spec, const std::string& params_path) {
  const HandModel m = resolve_model(model_spec, "");
  const Anatomy anatomy(m);
  json out = json::array();
  for (const ParamSet& p : read_params(m, params_path)) {
    const AnatomyReport r = anatomy.check(p.pose);
    json v = json::array();
    for (const auto& x : r.violations)
      v.push_back({{"joint", x.joint}, {"joint_name", joint_name(x.joint)}, {"angle", x.angle},
                   {"value_deg", x.value_deg}, {"limit_deg", x.limit_deg}, {"excess_deg", x.excess_deg}});
    out.push_back({{"ok", r.ok()}, {"summary", r.summary()}, {"cost_rad2", anatomy.cost(p.pose)}, {"violations", v}});
  }
  print_line(out.dump(2));
}

void hand_render(const std::string& model_spec, const std::string& pose_spec, const std::string& out_path, int size,
                 const std::string& title) {
  const HandModel m = resolve_model(model_spec, "");
  Pose48 pose = Pose48::Zero();
  Eigen::VectorXd shape = Eigen::VectorXd::Zero(m.num_shape());
  if (pose_spec == "fist") {
    pose = Anatomy(m).fist_pose();
  } else if (pose_spec == "mean") {
    pose.tail<45>() = m.hands_mean;
  } else if (pose_spec != "rest") {
    const auto sets = read_params(m, pose_spec);
    pose = sets[0].pose;
    shape = sets[0].shape;
  }
  const HandLayer layer(m);
  HandOutput out = layer.make_output();
  layer.forward(pose, shape, Eigen::Vector3d::Zero(), out);
  geom::Mesh mesh;
  mesh.V = out.verts;
  mesh.F = m.faces;
  if (!m.vertex_regions.empty()) mesh.labels = m.vertex_regions;
  render::Scene scene;
  scene.add(mesh, mesh.labels.empty() ? render::Coloring::Uniform : render::Coloring::Label);
  const render::Sphere sphere = render::bounding_sphere(scene.meshes());
  const render::Intrinsics K = render::intrinsics_from_fov(size, size, 30);
  // MANO axes: fingers -x (up in the pictures), back of the hand +y, thumb +z.
  render::OrbitOptions o;
  o.up = Eigen::Vector3d(-1, 0, 0);
  o.front = Eigen::Vector3d(0, 1, 0);
  std::vector<render::Camera> cams{render::orbit_camera(K, sphere, 0, 0, o), render::orbit_camera(K, sphere, 180, 0, o),
                                   render::orbit_camera(K, sphere, 270, 0, o), render::orbit_camera(K, sphere, 215, 35, o)};
  render::RenderOptions ro;
  ro.supersample = 2;
  render::Image img = render::render_views(scene, cams, ro, {"back", "palm", "thumb side", "three-quarter"}, 4, 4);
  if (!title.empty()) img = render::add_caption(img, title);
  render::write_png(out_path, img);
  std::cerr << "wrote " << out_path << "\n";
}

void add_hand_commands(CLI::App& app) {
  auto* hand = app.add_subcommand("hand", "Hand model: MANO files and the open hand; forward pass, anatomy, pictures");
  hand->require_subcommand(1);
  const std::string model_help =
      "Hand model: a MANO_RIGHT.pkl / MANO_LEFT.pkl, an .oakhand file, or 'open' / 'open-left' (embedded)";

  auto* exp = hand->add_subcommand("export-open", "Write the open hand (right and left) as MANO pickles, .oakhand, PLY "
                                                  "and region/anchor assets");
  static std::string exp_dir;
  exp->add_option("--out", exp_dir, "Output folder")->required();
  exp->callback([] { hand_export_open(exp_dir); });

  auto* fwd = hand->add_subcommand("forward", "Posed vertices, 21 keypoints and anchors (m) of parameter sets");
  static std::string fwd_model = "open", fwd_params, fwd_out, fwd_assets, fwd_ply, fwd_precision = "float64";
  fwd->add_option("--model", fwd_model, model_help)->capture_default_str();
  fwd->add_option("--params", fwd_params,
                  "JSON list of {\"pose\": 48 | \"quat\": 64 | \"pca\": N (+ \"root\": 3), \"shape\": 10, \"tsl\": 3, "
                  "\"flat_hand_mean\": true}")
      ->required();
  fwd->add_option("--out", fwd_out, "Output JSON: list of {verts_m, joints21_m, anchors_m}")->required();
  fwd->add_option("--assets", fwd_assets, "manotorch anchor assets folder (face_vertex_idx.txt, anchor_weight.txt, "
                                          "merged_vertex_assignment.txt) for a MANO model");
  fwd->add_option("--ply", fwd_ply, "Also write each posed mesh as PLY with a per-vertex region `label` (PATH for one "
                                    "set, PATH-stem_<i>.ply for several), e.g. for `oakink render`");
  fwd->add_option("--precision", fwd_precision,
                  "float64, or float32: blend shapes and skinning in single precision (about 1e-7 m from float64; "
                  "the output's numbers are floats)")
      ->check(CLI::IsMember({"float64", "float32"}))
      ->capture_default_str();
  fwd->callback([] { hand_forward(fwd_model, fwd_assets, fwd_params, fwd_out, fwd_ply, fwd_precision); });

  auto* info = hand->add_subcommand("info", "What a hand model file holds (keys, shapes, side, tips) as JSON");
  static std::string info_model = "open";
  info->add_option("--model", info_model, model_help)->capture_default_str();
  info->callback([] { hand_info(info_model); });

  auto* check = hand->add_subcommand("check", "Anatomical limit violations (twist / spread / bend) of parameter sets");
  static std::string check_model = "open", check_params;
  check->add_option("--model", check_model, model_help)->capture_default_str();
  check->add_option("--params", check_params, "JSON parameter sets, as for `hand forward`")->required();
  check->callback([] { hand_check(check_model, check_params); });

  auto* ren = hand->add_subcommand("render", "Picture of a posed hand coloured by region (four views, PNG)");
  static std::string ren_model = "open", ren_pose = "rest", ren_out, ren_title;
  static int ren_size = 400;
  ren->add_option("--model", ren_model, model_help)->capture_default_str();
  ren->add_option("--pose", ren_pose, "rest, fist, mean (the PCA mean pose) or a parameter JSON file (first set)")
      ->capture_default_str();
  ren->add_option("--out", ren_out, "Output PNG")->required();
  ren->add_option("--size", ren_size, "Pixels per view")->check(CLI::Range(64, 4096))->capture_default_str();
  ren->add_option("--title", ren_title, "Caption above the views");
  ren->callback([] { hand_render(ren_model, ren_pose, ren_out, ren_size, ren_title); });
}

}  // namespace

OAKINK_REGISTER_COMMANDS(30, add_hand_commands);

}  // namespace oakink::cli
