// `oakink render FILES... -o OUT.png`: pictures of meshes from several orbit views.
#include <chrono>
#include <filesystem>
#include <nlohmann/json.hpp>
#include <sstream>

#include "commands.hpp"
#include "oakink/core/errors.hpp"
#include "oakink/geom/io.hpp"
#include "oakink/render/render.hpp"

namespace oakink::cli {
namespace {

struct RenderArgs {
  std::vector<std::string> files;
  std::string output;
  int views = 4;
  int size = 512;
  double azimuth_deg = 0;
  double elevation_deg = 20;
  std::string color_by = "label";
  int supersample = 2;
  double fov_deg = 30;
  bool titles = true;
  bool json = false;
};

// A light version of palette colour i, so that shading stays readable.
render::Color file_color(int i, int count) {
  if (count == 1) return render::Color(0.78f, 0.74f, 0.70f);
  return 0.65f * render::palette_color(i) + render::Color::Constant(0.35f);
}

std::string fit_to_width(std::string text, int width_px, int scale) {
  const int max_chars = std::max(4, width_px / (render::kGlyphAdvance * scale) - 2);
  if (int(text.size()) > max_chars) text = text.substr(0, max_chars - 3) + "...";
  return text;
}

void run_render(const RenderArgs& a) {
  const auto t0 = std::chrono::steady_clock::now();
  std::vector<geom::Mesh> meshes;
  meshes.reserve(a.files.size());
  for (const std::string& f : a.files) meshes.push_back(geom::read_mesh(f));

  render::Scene scene;
  long faces = 0;
  std::string names;
  for (std::size_t i = 0; i < meshes.size(); ++i) {
    render::SceneObject& obj = scene.add(meshes[i]);
    obj.color = file_color(int(i), int(meshes.size()));
    if (a.color_by == "normal")
      obj.coloring = render::Coloring::Normal;
    else if (a.color_by == "none")
      obj.coloring = render::Coloring::Uniform;
    else  // label: part labels when the file has them, else its vertex colours, else uniform
      obj.coloring = render::Coloring::Auto;
    faces += meshes[i].num_faces();
    names += (i ? ", " : "") + std::filesystem::path(a.files[i]).filename().string();
  }

  const render::Intrinsics in = render::intrinsics_from_fov(a.size, a.size, a.fov_deg);
  const render::Sphere sphere = render::bounding_sphere(scene.meshes());
  render::OrbitOptions orbit;
  orbit.margin = 1.05;  // the bounding sphere is loose around most shapes: frame it tightly
  const std::vector<render::Camera> cams =
      render::orbit_cameras(in, sphere, a.views, a.elevation_deg, a.azimuth_deg, orbit);
  std::vector<std::string> titles;
  if (a.titles)
    for (int i = 0; i < a.views; ++i) {
      std::ostringstream t;
      t << "az " << std::lround(a.azimuth_deg + 360.0 * i / a.views) % 360 << "  el " << std::lround(a.elevation_deg);
      titles.push_back(t.str());
    }
  render::RenderOptions opt;
  opt.supersample = a.supersample;
  render::Image picture = render::render_views(scene, cams, opt, titles, 0, 4);
  if (a.titles) {
    const int scale = std::clamp(picture.width / 512, 1, 3);
    picture = render::add_caption(picture, fit_to_width(names, picture.width, scale), render::Color(0.1f, 0.1f, 0.1f),
                                  opt.background, scale);
  }
  render::write_png(a.output, picture);
  const double ms = std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - t0).count();

  if (a.json) {
    nlohmann::json j;
    j["output"] = a.output;
    j["files"] = a.files;
    j["views"] = a.views;
    j["width_px"] = picture.width;
    j["height_px"] = picture.height;
    j["faces"] = faces;
    j["bounding_radius_m"] = sphere.radius;
    j["camera_distance_m"] = (cams.front().center() - sphere.center).norm();
    j["time_ms"] = ms;
    print_line(j.dump());
    return;
  }
  std::ostringstream out;
  out << "wrote " << a.output << ": " << a.views << " view" << (a.views > 1 ? "s" : "") << " of " << a.size << "x"
      << a.size << " px (" << picture.width << "x" << picture.height << " in all), " << meshes.size() << " mesh"
      << (meshes.size() > 1 ? "es" : "") << ", " << faces << " faces, " << std::lround(ms) << " ms";
  print_line(out.str());
}

void add_render_command(CLI::App& app) {
  static RenderArgs args;
  auto* cmd = app.add_subcommand(
      "render", "Render meshes (OBJ, PLY) together from several orbit views into one PNG (z-up, azimuth 0 from -y)");
  cmd->add_option("FILES", args.files, "OBJ or PLY files, drawn in one scene")->required();
  cmd->add_option("-o,--output", args.output, "Output PNG")->required();
  cmd->add_option("--views", args.views, "Number of views, at evenly spaced azimuths")->check(CLI::Range(1, 64));
  cmd->add_option("--size", args.size, "Size of each (square) view in pixels")->check(CLI::Range(16, 4096));
  cmd->add_option("--azimuth", args.azimuth_deg, "Azimuth of the first view (degrees, counter-clockwise about +z)");
  cmd->add_option("--elevation", args.elevation_deg, "Elevation of the views above the horizontal (degrees)")
      ->check(CLI::Range(-90.0, 90.0));
  cmd->add_option("--color-by", args.color_by,
                  "label: part labels (PLY `label`), else vertex colours, else one colour per file; "
                  "normal: world normal as RGB; none: one colour per file")
      ->check(CLI::IsMember({"label", "normal", "none"}));
  cmd->add_option("--supersample", args.supersample, "Anti-aliasing samples per pixel side (1 = off)")
      ->check(CLI::Range(1, 4));
  cmd->add_option("--fov", args.fov_deg, "Vertical field of view (degrees)")->check(CLI::Range(5.0, 120.0));
  cmd->add_flag("!--no-titles", args.titles, "Leave out the view titles and the file-name caption");
  cmd->add_flag("--json", args.json, "Print a JSON summary instead of a sentence");
  cmd->callback([] { run_render(args); });
}

}  // namespace

OAKINK_REGISTER_COMMANDS(20, add_render_command);

}  // namespace oakink::cli
