// `oakink image info` (an OakInk-Image style dataset) and `oakink bench hmr|hope` (the image
// benchmarks' evaluators, docs/image.md).
#include <filesystem>
#include <iostream>
#include <nlohmann/json.hpp>

#include "commands.hpp"
#include "oakink/core/errors.hpp"
#include "oakink/core/files.hpp"
#include "oakink/core/progress.hpp"
#include "oakink/image/layout.hpp"
#include "oakink/image/metrics.hpp"
#include "oakink/image/splits.hpp"

namespace fs = std::filesystem;
using nlohmann::json;

namespace oakink::cli {
namespace {

using image::Points;

struct BenchArgs {
  std::string data, split = "SP0", pred, convention = "oakink";
  bool json = false, no_progress = false;
};

json read_predictions(const std::string& path) {
  json j;
  try {
    j = json::parse(read_file(path, "prediction file"));
  } catch (const json::exception& e) {
    throw IOError("prediction file " + path + " is not valid JSON (" + e.what() + ")");
  }
  if (!j.is_object())
    throw InvalidInputError("prediction file " + path + ": expected an object {\"<sample stem>\": {\"joints\": 21 x 3, "
                            "\"verts\": 778 x 3, \"corners\": 8 x 3}, ...} (camera frame, metres)");
  return j;
}

// rows x 3 numbers of a prediction's field; the message names the sample and the field.
Points rows_of(const json& p, const char* field, int rows, const std::string& stem) {
  const auto it = p.find(field);
  if (it == p.end()) throw InvalidInputError("prediction of sample " + stem + " has no \"" + field + "\"");
  const json& a = *it;
  if (!a.is_array() || int(a.size()) != rows)
    throw InvalidInputError("prediction of sample " + stem + ": \"" + field + "\" must be " + std::to_string(rows) +
                            " x 3 numbers, not " + (a.is_array() ? std::to_string(a.size()) + " rows" : a.type_name()));
  Points out(rows, 3);
  for (int r = 0; r < rows; ++r) {
    if (!a[r].is_array() || a[r].size() != 3)
      throw InvalidInputError("prediction of sample " + stem + ": \"" + field + "\" row " + std::to_string(r) +
                              " is not 3 numbers");
    for (int c = 0; c < 3; ++c) {
      if (!a[r][c].is_number())
        throw InvalidInputError("prediction of sample " + stem + ": \"" + field + "\" row " + std::to_string(r) +
                                " holds " + a[r][c].dump() + ", not a number");
      out(r, c) = a[r][c].get<double>();
      if (!std::isfinite(out(r, c)))
        throw InvalidInputError("prediction of sample " + stem + ": \"" + field + "\" row " + std::to_string(r) +
                                " is not finite");
    }
  }
  return out;
}

void run_bench(const BenchArgs& a, bool hope) {
  const image::Dataset data(a.data);
  const json pred = read_predictions(a.pred);
  const std::vector<image::SampleKey> samples = data.split(a.split, "test");
  if (samples.empty()) throw InvalidInputError("split " + a.split + " has no test samples in " + a.data);
  image::HmrEvaluator hmr(image::parse_convention(a.convention));
  image::HopeEvaluator hope_eval;
  Progress progress(hope ? "bench hope" : "bench hmr", samples.size(), !a.no_progress && !a.json);
  for (const image::SampleKey& k : samples) {
    const std::string stem = k.stem();
    const auto it = pred.find(stem);
    if (it == pred.end())
      throw InvalidInputError("prediction file " + a.pred + " has no prediction for sample " + stem + " of split " +
                              a.split + " (test)");
    const image::Joints21 pj = rows_of(*it, "joints", 21, stem), gj = data.hand_joints(k);
    if (hope) {
      const image::SequenceId seq = image::SequenceId::parse(k.seq_id());
      const image::Corners8 gc = image::box_corners(data.object_mesh(seq.object), data.object_transform(k));
      hope_eval.add(stem, data.object_category(seq.object), pj, gj, rows_of(*it, "corners", 8, stem), gc);
    } else {
      const auto visible = image::joints_in_image(gj, data.intrinsics(k));
      if (it->contains("verts")) {
        const Points pv = rows_of(*it, "verts", 778, stem), gv = data.hand_verts(k);
        hmr.add(stem, pj, gj, &pv, &gv, visible.data());
      } else {
        hmr.add(stem, pj, gj, nullptr, nullptr, visible.data());
      }
    }
    progress.advance(1);
  }
  progress.finish();
  if (hope) {
    const image::HopeScores s = hope_eval.scores();
    if (a.json) {
      json j = s.to_json();
      j["split"] = a.split;
      print_line(j.dump(2));
    } else {
      std::string text = "HOPE on " + a.split + " (test): " + s.summary() + "\n";
      for (const auto& [name, c] : s.per_category) {
        char buf[200];
        std::snprintf(buf, sizeof buf, "  %-20s %6ld samples  MPJPE %7.2f mm  MPCPE %7.2f mm\n", name.c_str(), c.samples,
                      c.mpjpe_mm, c.mpcpe_mm);
        text += buf;
      }
      print_line(text.substr(0, text.size() - 1));
    }
  } else {
    const image::HmrScores s = hmr.scores();
    if (a.json) {
      json j = s.to_json();
      j["split"] = a.split;
      print_line(j.dump(2));
    } else {
      print_line("HMR on " + a.split + " (test): " + s.summary());
    }
  }
}

void run_info(const std::string& dir, bool as_json) {
  const image::Dataset data(dir);
  json splits = json::object();
  for (const std::string& p : data.protocols()) {
    json part = json::object();
    for (const char* which : {"train", "test"}) {
      try {
        part[which] = data.split(p, which).size();
      } catch (const IOError&) {
        part[which] = nullptr;
      }
    }
    splits[p] = part;
  }
  std::size_t images = 0, sequences = 0;
  const fs::path stream = fs::path(data.image_root()) / "stream_release_v2";
  if (fs::is_directory(stream))
    for (const auto& e : fs::recursive_directory_iterator(stream)) {
      if (e.is_regular_file() && e.path().extension() == ".png") ++images;
      if (e.is_directory() && e.path().parent_path() == stream) ++sequences;
    }
  std::size_t objects = 0;
  if (fs::is_directory(fs::path(data.image_root()) / "obj"))
    for (const auto& e : fs::directory_iterator(fs::path(data.image_root()) / "obj"))
      if (e.path().extension() == ".obj" || e.path().extension() == ".ply") ++objects;
  const json j = {{"image_root", data.image_root()}, {"sequences", sequences}, {"images", images}, {"objects", objects},
                  {"splits", splits}};
  if (as_json) {
    print_line(j.dump(2));
    return;
  }
  std::string text = data.image_root() + ": " + std::to_string(sequences) + " sequences, " + std::to_string(images) +
                     " images, " + std::to_string(objects) + " objects";
  for (const auto& [p, part] : splits.items())
    text += "\n  " + p + ": " + (part["train"].is_null() ? "-" : part["train"].dump()) + " train, " +
            (part["test"].is_null() ? "-" : part["test"].dump()) + " test samples";
  print_line(text);
}

void add_image_commands(CLI::App& app) {
  auto* img = app.add_subcommand("image", "OakInk-Image style datasets (docs/image.md)");
  img->require_subcommand(1);
  auto* info = img->add_subcommand("info", "What a dataset holds: sequences, images, objects, the splits' sizes");
  static std::string info_dir;
  static bool info_json = false;
  info->add_option("DIR", info_dir, "The dataset (the folder holding image/, or image/ itself)")->required();
  info->add_flag("--json", info_json, "JSON output");
  info->callback([] { run_info(info_dir, info_json); });

  auto* split = img->add_subcommand("split", "Write a benchmark split by the paper's rules (SP0: a random camera per "
                                             "sequence to test; SP1: by subject; SP2: by object; SP0-HO: SP0 with the "
                                             "hand within 5 mm of the object)");
  static std::string split_dir, split_protocol;
  static std::uint64_t split_seed = 0;
  static bool split_json = false;
  split->add_option("--data", split_dir, "The dataset (the folder holding image/)")->required();
  split->add_option("--protocol", split_protocol, "SP0, SP1, SP2 or SP0-HO")
      ->required()
      ->check(CLI::IsMember({"SP0", "SP1", "SP2", "SP0-HO"}));
  split->add_option("--seed", split_seed, "Seed of the random choices (the same seed, the same split)")->capture_default_str();
  split->add_flag("--json", split_json, "JSON output");
  split->callback([] {
    const image::Dataset data(split_dir);
    image::SplitOptions o;
    o.seed = split_seed;
    const image::Split s = image::make_split(data, split_protocol, o);
    image::write_split(data, s);
    if (split_json) {
      print_line(s.to_json().dump(2));
    } else {
      print_line(split_protocol + ": " + std::to_string(s.train.size()) + " train, " + std::to_string(s.val.size()) +
                 " val, " + std::to_string(s.test.size()) + " test samples written to " + data.image_root() +
                 "/anno/split/" + image::split_folder(split_protocol) + " (left out: " +
                 std::to_string(s.dropped_outside_image) + " with under half the joints in the image, " +
                 std::to_string(s.dropped_overlap) + " across subject parts, " + std::to_string(s.dropped_far) +
                 " with the hand over 5 mm from the object)");
    }
  });

  auto* bench = app.add_subcommand("bench", "The image benchmarks' evaluators: hand mesh recovery (hmr) and "
                                            "hand-object pose (hope) on a split's test samples (docs/image.md)");
  bench->require_subcommand(1);
  static BenchArgs a;
  for (const char* name : {"hmr", "hope"}) {
    const bool hope = std::string(name) == "hope";
    auto* c = bench->add_subcommand(name, hope ? "MPJPE and MPCPE (8 box corners), all and per category, mm"
                                               : "MPJPE / PA-MPJPE, MPVPE / PA-MPVPE (mm) and the AUC of the PCK");
    c->add_option("--data", a.data, "The dataset (the folder holding image/)")->required();
    c->add_option("--split", a.split, "SP0, SP1, SP2 or SP0-HO")->capture_default_str();
    c->add_option("--pred", a.pred,
                  "Predictions: {\"<sample stem>\": {\"joints\": 21 x 3, \"verts\": 778 x 3, \"corners\": 8 x 3}} in "
                  "the camera frame, metres")
        ->required();
    if (!hope)
      c->add_option("--convention", a.convention,
                    "oakink (OakInk-HMR: camera frame, AUC over 20 steps, visible joints) or dexycb (root = wrist, "
                    "absolute / root-relative / Procrustes, 100 steps)")
          ->check(CLI::IsMember({"oakink", "dexycb"}))
          ->capture_default_str();
    c->add_flag("--json", a.json, "JSON output (units in the names)");
    c->add_flag("--no-progress", a.no_progress, "No progress bar");
    c->callback([hope] { run_bench(a, hope); });
  }
}

}  // namespace

OAKINK_REGISTER_COMMANDS(85, add_image_commands);

}  // namespace oakink::cli
