// Grasp generation inference (issue 12, "Measurements"): one grasp sampled at batch 1 on one
// thread (gen::sample_grasps: the object's BPS over 2,048 surface samples, CoarseNet's decode,
// 3 RefineNet iterations with the hand layer and the k-d tree distances before each, the final
// hand), against the same work in Debian's python3-torch (bench/gen_peer.py: the independent
// PyTorch networks of tests/gen/make_reference_nets.py, an smplx-style skinning of the same
// vertex count, torch.cdist for BPS and distances), run in the same invocation, alternately, so
// the ratio compares like with like on whatever the machine is doing.
//
//   bench_gen [--repeats 50] [--rounds 3] [--points 2048] [--python /usr/bin/python3]
//   bench_gen --train [--batch 32] [--steps 4] [--points 2048]
//
// --train: one training step of both networks (gen::Trainer: CoarseNet and RefineNet on the
// same batch, OakInk's losses, Adam each; no augmentation) at batch B on one thread, against
// bench/gen_train_peer.py doing the same step in python3-torch (distances by cdist + argmin
// without gradient, then gathered with gradient, as a knn extension gives them). The dataset:
// 8 procedural mugs of the train split, 8 grasps each (random finger bends and rotations, the
// knuckle 1 cm off the object).
//
// Networks have random weights (time does not depend on their values), the hand is the open
// hand (1,754 vertices; RefineNet sized for it), the object a procedural mug. Prints per round
// the median of each side and the ratio; the claim is the median of the rounds' ratios.
#include <algorithm>
#include <cstdio>
#include <cstdlib>
#include <nlohmann/json.hpp>
#include <random>
#include <string>
#include <vector>

#include "bench_args.hpp"
#include "oakink/gen/bps.hpp"
#include "oakink/gen/dataset.hpp"
#include "oakink/gen/sample.hpp"
#include "oakink/gen/trainer.hpp"
#include "oakink/hand/layer.hpp"
#include "oakink/hand/open_hand.hpp"
#include "oakink/oak/library.hpp"

using namespace oakink;
using bench::Clock;
using bench::since;

namespace {

double median(std::vector<double> v) {
  std::sort(v.begin(), v.end());
  return v[v.size() / 2];
}

std::string run_capture(const std::string& cmd) {
  std::string out;
  FILE* p = popen(cmd.c_str(), "r");
  if (!p) return out;
  char buf[4096];
  while (fgets(buf, sizeof buf, p)) out += buf;
  if (pclose(p) != 0) return {};
  return out;
}

// One step of both networks, C++ and Python, `rounds` times; returns 0.
int train_benchmark(int batch, int steps, int points, int rounds, const std::string& python) {
  const hand::HandModel hm = hand::open_hand();
  const hand::HandLayer layer(hm);
  std::vector<gen::DatasetObject> objects;
  std::vector<gen::DatasetGrasp> grasps;
  std::mt19937 rng(7);
  std::normal_distribution<double> n01(0, 1);
  for (int k = 0; int(objects.size()) < 8; ++k) {
    const std::string id = "bench-mug-" + std::to_string(k);
    if (gen::object_split(id) != gen::Split::Train) continue;
    objects.push_back({id, oak::generate_object("mug", oak::instance_seed(0, "mug", k)).mesh, {}});
  }
  hand::HandOutput out = layer.make_output();
  for (int o = 0; o < 8; ++o)
    for (int g = 0; g < 8; ++g) {
      gen::DatasetGrasp d;
      d.object = o;
      for (int i = 3; i < 48; ++i) d.pose[i] = 0.3 * n01(rng);
      for (int i = 0; i < 3; ++i) d.pose[i] = 1.5 * n01(rng);
      layer.forward(d.pose, Eigen::VectorXd::Zero(hm.num_shape()), Eigen::Vector3d::Zero(), out);
      const Eigen::Vector3d dir = Eigen::Vector3d(n01(rng), n01(rng), n01(rng)).normalized();
      const geom::Mesh& m = objects[std::size_t(o)].mesh;
      const Eigen::Vector3d c = 0.5 * (m.V.colwise().minCoeff() + m.V.colwise().maxCoeff()).transpose();
      const double r = 0.5 * (m.V.colwise().maxCoeff() - m.V.colwise().minCoeff()).norm();
      d.transl = c + (r + 0.01) * dir - out.joints.row(4).transpose();
      grasps.push_back(d);
    }
  gen::DatasetOptions dopt;
  dopt.num_points = points;
  const gen::GraspDataset ds = gen::build_grasp_dataset(objects, grasps, hm, dopt);
  const std::string peer = std::string(OAKINK_SOURCE_DIR) + "/bench/gen_train_peer.py";
  std::printf("| round | oakink step (s) | python3-torch, cdist neighbours (s, ratio) | python3-torch, k-d tree neighbours (s, ratio) |\n|---|---:|---:|---:|\n");
  std::vector<double> ratios;
  for (int round = 0; round < rounds; ++round) {
    gen::TrainerOptions o;
    o.batch_size = batch;
    o.epochs = 1 + (steps + (64 / batch) - 1) / (64 / batch);
    o.augment_coarse_deg = o.augment_refine_deg = 0;
    o.seed = std::uint64_t(round);
    gen::Trainer t(ds, hm, o);
    std::vector<double> per_step;
    t.train([&](const gen::EpochReport& e) {
      if (e.epoch > 1) per_step.push_back(e.seconds / e.steps);  // the first epoch warms up
      return true;
    });
    const double ours = median(per_step);
    // The peer twice: neighbours by torch.cdist, and by scipy's k-d tree (the fastest CPU way).
    double py[2] = {-1, -1};
    const char* knn[2] = {"cdist", "kdtree"};
    for (int k = 0; k < 2; ++k) {
      const std::string outp = run_capture("'" + python + "' '" + peer + "' " + std::to_string(hm.num_vertices()) + " " +
                                           std::to_string(hm.faces.rows()) + " " + std::to_string(points) + " " +
                                           std::to_string(batch) + " " + std::to_string(steps) + " " + knn[k] +
                                           " 2>/dev/null");
      if (!outp.empty()) py[k] = nlohmann::json::parse(outp).at("median_step_s").get<double>();
    }
    if (py[1] > 0) ratios.push_back(py[1] / ours);
    auto cell = [&](double v) { return v > 0 ? std::to_string(v) + " (" + std::to_string(v / ours) + "x)" : std::string("-"); };
    std::printf("| %d | %.3f | %s | %s |\n", round + 1, ours, cell(py[0]).c_str(), cell(py[1]).c_str());
    std::fflush(stdout);
  }
  if (!ratios.empty())
    std::printf("\nmedian ratio python3-torch (k-d tree neighbours) / oakink: %.1fx (one step of CoarseNet and RefineNet, batch %d, %d points, "
                "%d vertices, one thread)\n",
                median(ratios), batch, points, hm.num_vertices());
  return 0;
}

}  // namespace

int main(int argc, char** argv) {
  int repeats = 50, rounds = 3, points = 2048, batch = 32, steps = 4;
  bool train = false;
  std::string python = std::getenv("OAKINK_PYTHON") ? std::getenv("OAKINK_PYTHON") : "/usr/bin/python3";
  for (int i = 1; i < argc; ++i)
    if (std::string(argv[i]) == "--train") {
      train = true;
      for (int j = i; j + 1 < argc; ++j) argv[j] = argv[j + 1];
      --argc;
      break;
    }
  for (int i = 1; i + 1 < argc; i += 2) {
    const std::string k = argv[i], v = argv[i + 1];
    if (k == "--repeats") repeats = std::stoi(v);
    else if (k == "--batch") batch = std::stoi(v);
    else if (k == "--steps") steps = std::stoi(v);
    else if (k == "--rounds") rounds = std::stoi(v);
    else if (k == "--points") points = std::stoi(v);
    else if (k == "--python") python = v;
    else {
      std::fprintf(stderr, "unknown option %s\n", k.c_str());
      return 2;
    }
  }
  if (train) return train_benchmark(batch, steps, points, rounds, python);
  const hand::HandModel hm = hand::open_hand();
  const hand::HandLayer layer(hm);
  gen::ModelInfo info;
  info.variant = gen::Variant::GraspGen;
  info.hand_model = hm.name;
  info.hand_vertices = hm.num_vertices();
  info.basis_fingerprint = gen::bps_fingerprint(gen::default_bps_basis());
  const gen::GenModel model{"random", info, gen::CoarseNet(gen::CoarseNetConfig{}, 1),
                            gen::RefineNet(gen::RefineNetConfig{gen::Variant::GraspGen, 3, 1, hm.num_vertices()}, 2),
                            gen::default_bps_basis()};
  const oak::Object mug = oak::generate_object("mug", oak::instance_seed(0, "mug", 0));
  const std::string peer = std::string(OAKINK_SOURCE_DIR) + "/bench/gen_peer.py";

  std::printf("| round | oakink median (ms) | BPS / Coarse / Refine (ms) | python3-torch, cdist: median (BPS / Coarse / Refine) ms, ratio | python3-torch, k-d tree: the same |\n");
  std::printf("|---|---:|---:|---:|---:|\n");
  std::vector<double> ratios;
  for (int round = 0; round < rounds; ++round) {
    std::vector<double> t;
    double bps = 0, coarse = 0, refine = 0;
    for (int r = 0; r < repeats + 3; ++r) {
      gen::SampleOptions so;
      so.count = 1;
      so.seed = std::uint64_t(r);
      so.num_points = points;
      const auto t0 = Clock::now();
      const gen::SampleResult s = gen::sample_grasps(model, layer, mug.mesh, so);
      const double dt = since(t0);
      if (r < 3) continue;  // warm-up
      t.push_back(dt);
      bps += s.object_seconds;
      coarse += s.coarse_seconds;
      refine += s.refine_seconds;
    }
    // The peer twice: nearest neighbours by torch.cdist, and by scipy's k-d tree.
    double py[2] = {-1, -1};
    nlohmann::json j[2];
    const char* knn[2] = {"cdist", "kdtree"};
    for (int k = 0; k < 2; ++k) {
      const std::string out = run_capture("'" + python + "' '" + peer + "' " + std::to_string(hm.num_vertices()) + " " +
                                          std::to_string(points) + " " + std::to_string(repeats) + " " + knn[k] +
                                          " 2>/dev/null");
      if (out.empty()) continue;
      j[k] = nlohmann::json::parse(out);
      py[k] = j[k].at("median_ms").get<double>();
    }
    const double ours = 1e3 * median(t);
    if (py[1] > 0) ratios.push_back(py[1] / ours);
    auto cell = [&](int k) {
      if (py[k] <= 0) return std::string("(no python3-torch)");
      char b[160];
      std::snprintf(b, sizeof b, "%.1f (%.1f / %.1f / %.1f) %.1fx", py[k], j[k].at("bps_ms").get<double>(),
                    j[k].at("coarse_ms").get<double>(), j[k].at("refine_ms").get<double>(), py[k] / ours);
      return std::string(b);
    };
    std::printf("| %d | %.2f | %.2f / %.2f / %.2f | %s | %s |\n", round + 1, ours, 1e3 * bps / repeats,
                1e3 * coarse / repeats, 1e3 * refine / repeats, cell(0).c_str(), cell(1).c_str());
    std::fflush(stdout);
  }
  if (!ratios.empty())
    std::printf("\nmedian ratio python3-torch (k-d tree) / oakink over %zu rounds: %.1fx (one grasp, batch 1, one thread, %d points, %d vertices)\n",
                ratios.size(), median(ratios), points, hm.num_vertices());
  return 0;
}
