// Label transfer measurements (issue 18, part 3): per category a small DeepSdf trained on the
// first N-1 of N procedural objects; the N-th is held out (its code fitted, never trained on)
// and labelled from the others by tink::transfer_labels; per-part IoU against its generator
// labels, compared with the same vote without the shape path (nearest neighbour from each
// source straight onto the target). Then, when the YCB scans exist, each scan is labelled from
// its category's objects (best of four yaw turns by fit loss, see below) and drawn coloured by
// label from four views.
//
//   bench_label_transfer [--out DIR] [--objects 6] [--steps 400] [--resolution 32] [--count 4]
//                        [--categories mug,knife,...] [--ycb DIR] [--no-ycb] [--threads 1]
//
// Models are cached under DIR/models (reruns skip training). Progress on stderr; the Markdown
// tables on stdout and DIR/label_transfer.md; pictures DIR/<name>.png.
#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <map>
#include <numbers>
#include <sstream>
#include <string>
#include <vector>

#include "bench_args.hpp"
#include "oakink/geom/checks.hpp"
#include "oakink/geom/io.hpp"
#include "oakink/geom/sampling.hpp"
#include "oakink/geom/watertight.hpp"
#include "oakink/learn/learn.hpp"
#include "oakink/oak/library.hpp"
#include "oakink/oak/taxonomy.hpp"
#include "oakink/render/render.hpp"
#include "oakink/tink/label_transfer.hpp"

using namespace oakink;
namespace fs = std::filesystem;

namespace {

using bench::Clock;
using bench::since;

struct Args {
  std::string out = "/tmp/oakink-bench-label-transfer";
  std::vector<std::string> categories = {"mug",  "knife", "trigger sprayer", "hammer", "cylinder bottle",
                                         "drill", "banana", "box",            "can"};
  int objects = 6, steps = 400, resolution = 32, count = 4, threads = 1, vertices = 3000;
  std::string ycb = std::string(OAKINK_SOURCE_DIR) + "/../shared/data/ycb";
  bool run_ycb = true;
};

Args parse(int argc, char** argv) {
  Args a;
  for (int i = 1; i < argc; ++i) {
    const std::string k = argv[i];
    auto next = [&]() -> std::string {
      if (i + 1 >= argc) throw std::runtime_error("missing value after " + k);
      return argv[++i];
    };
    if (k == "--out") a.out = next();
    else if (k == "--objects") a.objects = std::stoi(next());
    else if (k == "--steps") a.steps = std::stoi(next());
    else if (k == "--resolution") a.resolution = std::stoi(next());
    else if (k == "--count") a.count = std::stoi(next());
    else if (k == "--threads") a.threads = std::stoi(next());
    else if (k == "--vertices") a.vertices = std::stoi(next());
    else if (k == "--categories") a.categories = bench::split_commas(next());
    else if (k == "--ycb") a.ycb = next();
    else if (k == "--no-ycb") a.run_ycb = false;
    else throw std::runtime_error("unknown option " + k);
  }
  if (a.objects < 2) throw std::runtime_error("--objects must be at least 2");
  return a;
}

struct Category {
  std::string name;
  std::vector<oak::Object> objects;  // all N; the last is held out
  learn::DeepSdf model;
  std::vector<tink::LabelledSource> sources;  // the N-1 trained ones
  double train_s = 0;
};

Category prepare(const std::string& cat, const Args& a, Clock::time_point t_all) {
  Category c{cat, {}, learn::DeepSdf(), {}, 0};
  oak::GenerateOptions g;
  g.target_vertices = a.vertices;
  for (int i = 0; i < a.objects; ++i) c.objects.push_back(oak::generate_object(cat, oak::instance_seed(0, cat, i), g));
  const int n_train = a.objects - 1;
  const std::string model_path = a.out + "/models/" + oak::slug(cat) + ".deepsdf";
  const auto t0 = Clock::now();
  if (fs::exists(model_path)) {
    c.model = learn::DeepSdf::load(model_path);
  } else {
    std::vector<const geom::Mesh*> meshes;
    for (int i = 0; i < n_train; ++i) meshes.push_back(&c.objects[std::size_t(i)].mesh);
    const learn::Normalization norm = learn::category_normalization(meshes);
    std::vector<learn::SdfSamples> samples;
    for (int i = 0; i < n_train; ++i) {
      learn::SampleOptions so;
      so.count = 40000;
      so.seed = std::uint64_t(i) + 1;
      samples.push_back(learn::sample_sdf(c.objects[std::size_t(i)].mesh, norm, so, c.objects[std::size_t(i)].id));
    }
    learn::DecoderOptions d;
    d.depth = 6;
    d.width = 96;
    d.code_size = 16;
    c.model = learn::DeepSdf(d, 1);
    learn::TrainOptions t;
    t.steps = a.steps;
    t.samples_per_shape = 1024;
    t.lr_decay_every = std::max(1, a.steps * 2 / 3);
    t.progress = false;
    t.threads = a.threads;
    std::fprintf(stderr, "[%6.0f s] %s: training %d steps on %d shapes\n", since(t_all), cat.c_str(), a.steps, n_train);
    const learn::TrainReport rep = c.model.train(samples, norm, t);
    std::fprintf(stderr, "[%6.0f s] %s: %s\n", since(t_all), cat.c_str(), rep.summary().c_str());
    fs::create_directories(fs::path(model_path).parent_path());
    c.model.save(model_path);
  }
  c.train_s = since(t0);
  for (int i = 0; i < n_train; ++i)
    c.sources.push_back(tink::labelled_source(c.objects[std::size_t(i)], c.model.code(i)));
  return c;
}

tink::LabelTransferOptions transfer_options(const Args& a) {
  tink::LabelTransferOptions o;
  o.fit.iterations = 200;
  o.fit.samples_per_iteration = 4000;
  o.fit.threads = a.threads;
  o.fit_samples = 30000;
  o.path.count = a.count;
  o.path.reconstruct.resolution = a.resolution;
  o.path.reconstruct.threads = a.threads;
  o.mapping.surface_samples = 3000;
  o.source_samples = 5000;
  return o;
}

std::vector<tink::PartLabel> part_labels(const oak::Object& o) {
  std::vector<tink::PartLabel> p;
  for (const auto& q : o.parts) p.push_back({q.name, q.phrases});
  return p;
}

// Four views of `mesh` coloured by `labels`, with a legend of the part names.
void draw(const std::string& path, const geom::Mesh& mesh_in, const std::vector<int>& labels,
          const std::vector<tink::PartLabel>& parts, const std::string& caption) {
  geom::Mesh mesh = mesh_in;
  mesh.labels = labels;
  mesh.colors.resize(0, 3);
  render::Scene scene;
  scene.add(mesh, render::Coloring::Label);
  const render::Intrinsics in = render::intrinsics_from_fov(384, 384, 30);
  render::OrbitOptions orbit;
  orbit.margin = 1.05;
  const auto cams = render::orbit_cameras(in, render::bounding_sphere(scene.meshes()), 4, 20, 0, orbit);
  std::vector<std::string> titles;
  for (int i = 0; i < 4; ++i) titles.push_back("az " + std::to_string(90 * i) + " el 20");
  render::RenderOptions opt;
  opt.supersample = 2;
  render::Image img = render::render_views(scene, cams, opt, titles, 4, 4);
  img = render::add_caption(img, caption, render::Color(0.1f, 0.1f, 0.1f), opt.background, 1);
  // legend: a swatch and the name of every part, bottom left
  const int line = 12;
  const int y0 = img.height - line * int(parts.size()) - 4;
  for (std::size_t i = 0; i < parts.size(); ++i) {
    const int y = y0 + line * int(i);
    render::fill_rect(img, 4, y, 10, 10, render::palette_color(int(i)));
    render::draw_text(img, 18, y + 1, parts[i].name, render::Color(0.1f, 0.1f, 0.1f), 1);
  }
  render::write_png(path, img);
}

std::string fmt(double x) {
  char b[32];
  std::snprintf(b, sizeof b, "%.3f", x);
  return b;
}

}  // namespace

int main(int argc, char** argv) {
  try {
    const Args a = parse(argc, argv);
    fs::create_directories(a.out);
    const auto t_all = Clock::now();
    std::ostringstream md;
    md << "## Held-out procedural objects\n\n"
       << "Per category: DeepSdf 6 x 96, code 16, " << a.steps << " steps on " << a.objects - 1
       << " objects; the held-out object's code fitted (200 iterations); path of " << a.count
       << " shapes at resolution " << a.resolution << "; IoU over the held-out object's vertices.\n\n"
       << "| category | part | IoU (path, icp+nn) | IoU (path, nn) | IoU (no path) |\n|---|---|---|---|---|\n";
    std::ostringstream means;
    means << "\n| category | mean IoU (path, icp+nn) | mean IoU (path, nn) | mean IoU (no path) | fit loss | time (s) |\n"
          << "|---|---|---|---|---|---|\n";
    std::map<std::string, Category> cats;
    const std::map<std::string, std::string> ycb_category = {{"035_power_drill", "drill"},
                                                             {"006_mustard_bottle", "cylinder bottle"},
                                                             {"011_banana", "banana"},
                                                             {"003_cracker_box", "box"},
                                                             {"005_tomato_soup_can", "can"}};
    for (const std::string& cat : a.categories) {
      Category c = prepare(cat, a, t_all);
      const oak::Object& held = c.objects.back();
      geom::Mesh target = held.mesh;
      target.labels.clear();
      const auto t0 = Clock::now();
      const tink::LabelTransferOptions o = transfer_options(a);
      const tink::LabelTransferResult r = tink::transfer_labels(c.model, c.sources, target, o);
      const double secs = since(t0);
      tink::LabelTransferOptions direct = o;
      direct.path.count = 0;
      const tink::LabelTransferResult r0 = tink::transfer_labels(c.model, c.sources, target, direct, r.target_code);
      tink::LabelTransferOptions nn = o;
      nn.mapping.method = tink::MappingMethod::NearestOnly;
      const tink::LabelTransferResult rn = tink::transfer_labels(c.model, c.sources, target, nn, r.target_code);
      const auto gt = part_labels(held);
      const auto ioun = tink::part_iou(rn.labels, rn.parts, held.mesh.labels, gt);
      const auto iou = tink::part_iou(r.labels, r.parts, held.mesh.labels, gt);
      const auto iou0 = tink::part_iou(r0.labels, r0.parts, held.mesh.labels, gt);
      for (std::size_t i = 0; i < iou.size(); ++i) {
        if (iou[i].reference_vertices == 0) continue;
        md << "| " << cat << " | " << iou[i].name << " (" << iou[i].reference_vertices << " v) | " << fmt(iou[i].iou)
           << " | " << fmt(ioun[i].iou) << " | " << fmt(iou0[i].iou) << " |\n";
      }
      means << "| " << cat << " | " << fmt(tink::mean_iou(iou)) << " | " << fmt(tink::mean_iou(ioun)) << " | "
            << fmt(tink::mean_iou(iou0)) << " | "
            << fmt(r.report.fit_loss) << " | " << fmt(secs) << " |\n";
      std::fprintf(stderr, "[%6.0f s] %s held out %s: mean IoU %.3f (no path %.3f)\n%s\n", since(t_all), cat.c_str(),
                   held.id.c_str(), tink::mean_iou(iou), tink::mean_iou(iou0), r.report.summary().c_str());
      draw(a.out + "/heldout_" + oak::slug(cat) + "_pred.png", target, r.labels, r.parts,
           cat + " held out: transferred (mean IoU " + fmt(tink::mean_iou(iou)) + ")");
      draw(a.out + "/heldout_" + oak::slug(cat) + "_truth.png", target, held.mesh.labels, gt,
           cat + " held out: generator labels");
      cats.emplace(cat, std::move(c));
    }
    md << means.str();

    if (a.run_ycb && fs::is_directory(a.ycb)) {
      md << "\n## YCB scans\n\n"
         << "Scan welded, made watertight (2 mm grid), centred on its bounding box; code fitted for yaw 0, 90, 180, "
            "270 deg about z, the lowest fit loss kept; labels from the category's trained objects, carried back "
            "to the scan's vertices by nearest vertex.\n\n"
         << "| scan | category | yaw (deg) | fit loss per yaw | parts (vertices) | time (s) |\n|---|---|---|---|---|---|\n";
      for (const auto& [file, cat] : ycb_category) {
        const std::string path = a.ycb + "/" + file + ".obj";
        if (!fs::exists(path)) continue;
        if (!cats.count(cat)) {
          std::fprintf(stderr, "%s: category %s not in --categories; skipped\n", file.c_str(), cat.c_str());
          continue;
        }
        const Category& c = cats.at(cat);
        const auto t0 = Clock::now();
        geom::ReadOptions ro;
        ro.weld = true;
        ro.weld_tolerance_m = 1e-6;
        geom::Mesh scan = geom::read_mesh(path, ro);
        scan.colors.resize(0, 3);
        scan.N.resize(0, 3);
        const geom::Vec3 shift = oak::center_on_bounding_box(scan);
        (void)shift;
        geom::Mesh closed = scan;
        if (!geom::check_topology(scan).watertight) {
          geom::WatertightOptions wo;
          wo.pitch_m = 0.002;
          closed = geom::make_watertight(scan, wo);
        }
        // Yaw search: the scans are z-up but their heading about z is arbitrary.
        tink::LabelTransferOptions o = transfer_options(a);
        double best_loss = 1e9;
        int best_yaw = 0;
        std::vector<float> best_code;
        std::string losses;
        for (int yaw = 0; yaw < 360; yaw += 90) {
          geom::Mesh m = closed;
          geom::transform(m, Eigen::AngleAxisd(yaw * std::numbers::pi / 180, geom::Vec3::UnitZ()).toRotationMatrix(),
                          geom::Vec3::Zero());
          learn::SampleOptions so;
          so.count = o.fit_samples;
          so.seed = o.fit_seed;
          const learn::SdfSamples s = learn::sample_sdf(m, c.model.normalization(), so, file);
          learn::FitReport fr;
          std::vector<float> code = c.model.fit_code(s, o.fit, &fr);
          losses += (losses.empty() ? "" : ", ") + fmt(fr.final_loss);
          if (fr.final_loss < best_loss) best_loss = fr.final_loss, best_yaw = yaw, best_code = code;
        }
        const Eigen::Matrix3d R = Eigen::AngleAxisd(best_yaw * std::numbers::pi / 180, geom::Vec3::UnitZ()).toRotationMatrix();
        geom::Mesh target = closed;
        geom::transform(target, R, geom::Vec3::Zero());
        const tink::LabelTransferResult r = tink::transfer_labels(c.model, c.sources, target, o, best_code);
        // back to the scan's own vertices (rotated the same way)
        geom::Mesh shown = scan;
        geom::transform(shown, R, geom::Vec3::Zero());
        const geom::KdTree tree(target.V);
        std::vector<int> labels(std::size_t(shown.num_vertices()));
        for (int v = 0; v < shown.num_vertices(); ++v) labels[std::size_t(v)] = r.labels[std::size_t(tree.nearest(shown.vertex(v)))];
        std::vector<int> counts(r.parts.size(), 0);
        for (int l : labels)
          if (l >= 0) ++counts[std::size_t(l)];
        std::string parts;
        for (std::size_t i = 0; i < r.parts.size(); ++i)
          parts += (i ? ", " : "") + r.parts[i].name + " (" + std::to_string(counts[i]) + ")";
        const double secs = since(t0);
        md << "| " << file << " | " << cat << " | " << best_yaw << " | " << losses << " | " << parts << " | " << fmt(secs)
           << " |\n";
        std::fprintf(stderr, "[%6.0f s] %s (%s): yaw %d, losses %s\n%s\n", since(t_all), file.c_str(), cat.c_str(),
                     best_yaw, losses.c_str(), r.report.summary().c_str());
        draw(a.out + "/" + file + ".png", shown, labels, r.parts, file + " (" + cat + "), yaw " + std::to_string(best_yaw));
        draw(a.out + "/" + file + "_closed.png", target, r.labels, r.parts, file + " watertight, as labelled");
        // the category's first training object from the same views, for comparison
        draw(a.out + "/" + file + "_reference.png", c.sources[0].mesh, c.sources[0].labels, c.sources[0].parts,
             cat + " training object " + c.sources[0].id);
      }
    }
    md << "\n" << "total " << fmt(since(t_all)) << " s\n";
    std::printf("%s", md.str().c_str());
    std::ofstream(a.out + "/label_transfer.md") << md.str();
    return 0;
  } catch (const std::exception& e) {
    std::fprintf(stderr, "bench_label_transfer: %s\n", e.what());
    return 1;
  }
}
