// `oakink image export | show | info | split` (OakInk-Image style datasets) and `oakink bench
// hmr|hope` (the image benchmarks' evaluators), docs/image.md.
#include <filesystem>
#include <iostream>
#include <optional>
#include <nlohmann/json.hpp>

#include "commands.hpp"
#include "oakink/annotate/capture.hpp"
#include "oakink/core/errors.hpp"
#include "oakink/core/files.hpp"
#include "oakink/core/parallel.hpp"
#include "oakink/core/progress.hpp"
#include "oakink/image/baseline.hpp"
#include "oakink/image/export.hpp"
#include "oakink/image/layout.hpp"
#include "oakink/image/metrics.hpp"
#include "oakink/image/overlay.hpp"
#include "oakink/image/predictions.hpp"
#include "oakink/image/splits.hpp"
#include "oakink/ink/posed_hand.hpp"
#include "oakink/render/image.hpp"
#include "oakink/render/text.hpp"
#include "oakink/repo/store.hpp"

namespace fs = std::filesystem;
using nlohmann::json;

namespace oakink::cli {
namespace {

using image::Points;

struct BenchArgs {
  std::string data, split = "SP0", pred, convention = "oakink";
  bool json = false, no_progress = false;
};

void run_bench(const BenchArgs& a, bool hope) {
  const image::Dataset data(a.data);
  const std::vector<image::SampleKey> samples = data.split(a.split, "test");
  if (samples.empty()) throw InvalidInputError("split " + a.split + " has no test samples in " + a.data);
  const image::Predictions pred(a.pred, samples);
  image::HmrEvaluator hmr(image::parse_convention(a.convention));
  image::HopeEvaluator hope_eval;
  Progress progress(hope ? "bench hope" : "bench hmr", samples.size(), !a.no_progress && !a.json);
  // Chunks of samples are read on all cores (the files, the checks), then scored in order, so
  // the sums are those of one sample after the other.
  struct Read {
    image::Prediction p;
    image::Joints21 gj;
    Points gv;
    Eigen::Matrix3d K;
    Eigen::Matrix4d T_co;
    std::string error;
  };
  const std::size_t chunk = 1024;
  std::vector<Read> reads;
  for (std::size_t at = 0; at < samples.size(); at += chunk) {
    const std::size_t n = std::min(chunk, samples.size() - at);
    reads.assign(n, Read{});
    parallel_for(int(n), 0, [&](int i, int) {
      const image::SampleKey& k = samples[at + std::size_t(i)];
      Read& r = reads[std::size_t(i)];
      try {  // the first error in sample order is the one reported
        r.p = pred.get(at + std::size_t(i), k);
        r.gj = data.hand_joints(k);
        if (hope) {
          r.T_co = data.object_transform(k);
        } else {
          r.K = data.intrinsics(k);
          if (r.p.verts) r.gv = data.hand_verts(k);
        }
      } catch (const std::exception& e) {
        r.error = e.what();
      }
    });
    for (std::size_t i = 0; i < n; ++i) {
      const image::SampleKey& k = samples[at + i];
      Read& r = reads[i];
      const std::string stem = k.stem();
      if (!r.error.empty()) throw InvalidInputError(r.error);
      if (hope) {
        if (!r.p.corners)
          throw InvalidInputError("prediction of sample " + stem + " has no \"corners\" (8 x 3), which HOPE scores");
        const image::SequenceId seq = image::SequenceId::parse(k.seq_id());
        const image::Corners8 gc = image::box_corners(data.object_mesh(seq.object), r.T_co);
        hope_eval.add(stem, data.object_category(seq.object), r.p.joints, r.gj, *r.p.corners, gc);
      } else {
        const auto visible = image::joints_in_image(r.gj, r.K);
        if (r.p.verts) {
          if (r.p.verts->rows() != r.gv.rows())
            throw InvalidInputError("prediction of sample " + stem + ": \"verts\" has " + std::to_string(r.p.verts->rows()) +
                                    " rows, the annotation " + std::to_string(r.gv.rows()));
          hmr.add(stem, r.p.joints, r.gj, &*r.p.verts, &r.gv, visible.data());
        } else {
          hmr.add(stem, r.p.joints, r.gj, nullptr, nullptr, visible.data());
        }
      }
    }
    progress.advance(n);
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

struct TrainArgs {
  std::string data, split = "SP0", out, pred, model = "open";
  image::BaselineOptions o;
  bool no_progress = false;
};

// The test part predicted into a.pred, then scored as `bench hmr|hope` scores it.
void predict_and_score(const TrainArgs& a, const image::Dataset& data, const hand::HandLayer& layer, bool hope) {
  const int n = image::predict_baseline(data, a.split, layer, a.out, a.pred, a.o.threads);
  print_line("predicted " + std::to_string(n) + " test samples of " + a.split + " into " + a.pred);
  BenchArgs b;
  b.data = a.data;
  b.split = a.split;
  b.pred = a.pred;
  b.no_progress = true;
  run_bench(b, hope);
}

void run_train(const TrainArgs& a) {
  const image::Dataset data(a.data);
  const ink::OwnedHandLayers layers = ink::hand_layers_from_spec(a.model);
  image::BaselineReport rep;
  {
    std::optional<Progress> progress;  // made at the first batch, when the number of batches is known
    rep = image::train_baseline(data, a.split, *layers.right, a.out, a.o, [&](int, int total) {
      if (!progress) progress.emplace("train-baseline " + a.o.task, std::size_t(total), !a.no_progress);
      progress->advance(1);
    });
    if (progress) progress->finish();
  }
  char buf[300];
  std::snprintf(buf, sizeof buf, "trained the %s baseline on %s (%d samples): epochs %d..%d in %.0f s, loss %.4f -> %.4f; %s/checkpoint.pt",
                a.o.task.c_str(), a.split.c_str(), rep.train_samples, rep.first_epoch + 1, rep.epochs, rep.seconds,
                rep.epoch_loss.empty() ? 0.0 : rep.epoch_loss.front(), rep.epoch_loss.empty() ? 0.0 : rep.epoch_loss.back(),
                a.out.c_str());
  print_line(buf);
  if (!a.pred.empty()) predict_and_score(a, data, *layers.right, a.o.task == "hope");
}

struct ExportArgs {
  std::string repo, out, model = "open";
  int sequences = 8, handovers = -1;  // -1: a quarter of --sequences, rounded up
  image::ExportOptions o;
  bool no_progress = false, json = false;
};

void run_export(const ExportArgs& a) {
  if (a.sequences < 1) throw InvalidInputError("image export: --sequences must be at least 1");
  const repo::Repository r = repo::Repository::open(a.repo);
  const std::vector<annotate::SimGrasp> grasps = annotate::grasps_for_simulation(r, a.sequences);
  const std::vector<annotate::SimHandover> handovers =
      annotate::handovers_for_simulation(r, a.handovers >= 0 ? a.handovers : (a.sequences + 3) / 4);
  const ink::OwnedHandLayers layers = ink::hand_layers_from_spec(a.model);
  Progress progress("image export",
                    (grasps.size() + handovers.size()) * std::size_t(a.o.frames) * std::size_t(a.o.views),
                    !a.no_progress && !a.json);
  const image::ExportReport rep = image::export_dataset(*layers.right, grasps, handovers, a.out, a.o,
                                                        [&](int, int) { progress.advance(std::size_t(a.o.views)); });
  progress.finish();
  const double per_s = rep.written / std::max(rep.seconds, 1e-9);
  const json j = {{"out", a.out},
                  {"sequences", rep.sequences},
                  {"handovers", rep.handovers},
                  {"samples", rep.samples},
                  {"annotations", rep.annotations},
                  {"written", rep.written},
                  {"kept", rep.kept},
                  {"render_seconds", rep.seconds},
                  {"images_per_second", per_s},
                  {"image_folder_bytes", rep.bytes},
                  {"mb_per_1000_frames", rep.samples ? rep.bytes / 1e6 / rep.samples * 1000 : 0.0},
                  {"sequence_ids", rep.sequence_ids}};
  if (a.json) {
    print_line(j.dump(2));
    return;
  }
  char buf[400];
  std::snprintf(buf, sizeof buf,
                "exported %d sequences (%d of them handovers) x %d frames x %d views = %d images, %d hand annotations, "
                "into %s/image (%d rendered, %d kept from an earlier run; %.1f images/s; %.1f MB, %.0f MB per 1,000 "
                "frames)%s",
                rep.sequences, rep.handovers, a.o.frames, a.o.views, rep.samples, rep.annotations, a.out.c_str(),
                rep.written, rep.kept, per_s, rep.bytes / 1e6,
                rep.samples ? rep.bytes / 1e6 / rep.samples * 1000 : 0.0,
                a.o.capture ? "; lab inputs in capture/" : "");
  print_line(buf);
}

struct ShowArgs {
  std::string data, out, model = "open", split, pred, sequence;
  int samples = 8;
};

// A contact sheet of samples spread over the dataset (or a split's test part), each at half
// size with its annotations drawn (overlay.hpp) and its stem as the caption.
void run_show(const ShowArgs& a) {
  if (a.samples < 1) throw InvalidInputError("image show: --samples must be at least 1");
  const image::Dataset data(a.data);
  std::vector<image::SampleKey> all = a.split.empty() ? data.samples() : data.split(a.split, "test");
  if (!a.sequence.empty()) std::erase_if(all, [&](const image::SampleKey& k) { return k.seq_id() != a.sequence; });
  if (all.empty())
    throw InvalidInputError(a.data + ": no annotated samples to show" + (a.sequence.empty() ? "" : " of sequence " + a.sequence));
  std::optional<image::Predictions> pred;
  if (!a.pred.empty()) pred.emplace(a.pred, all);
  const ink::OwnedHandLayers layers = ink::hand_layers_from_spec(a.model);
  const auto& faces = layers.right->model().faces;
  std::vector<render::Image> tiles;
  const int n = std::min<int>(a.samples, int(all.size()));
  for (int i = 0; i < n; ++i) {
    const std::size_t at = std::size_t(double(i) * double(all.size()) / n);
    image::OverlayOptions o;
    o.hand_faces = &faces;
    image::Joints21 pj;
    if (pred) {
      pj = pred->get(at, all[at]).joints;
      o.predicted = &pj;
    }
    render::Image img = render::downsample(image::sample_overlay(data, all[at], o), 2);
    render::draw_text(img, 4, 4, all[at].stem(), render::Color(1, 1, 1), 1);
    tiles.push_back(std::move(img));
  }
  render::write_png(a.out, render::tile(tiles, 2));
  print_line("wrote " + std::to_string(n) + " samples to " + a.out +
             " (white: the hand mesh's outline; green: hand_j; yellow: the object's box" + (pred ? "; red: the prediction" : "") + ")");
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

  auto* ex = img->add_subcommand("export", "Render a repository's grasps as an OakInk-Image style dataset: the capture "
                                           "simulator's sequences, 848 x 480 colour, masks, depth (mm) and annotations");
  static ExportArgs ea;
  ex->add_option("--repo", ea.repo, "Repository whose grasps are animated (accepted right-hand grasps)")->required();
  ex->add_option("--out", ea.out, "Output folder (image/ and export.json are written in it; run again to resume)")
      ->required();
  ex->add_option("--sequences", ea.sequences, "Number of sequences (one grasp each, categories in turn)")
      ->capture_default_str();
  ex->add_option("--handovers", ea.handovers,
                 "Number of handover sequences (two hands: the giver sbj_flag 0, the receiver 1; default a quarter of "
                 "--sequences, rounded up, as many as the repository has)");
  ex->add_option("--views", ea.o.views, "Cameras per frame (1-4: north_east, south_east, north_west, south_west)")
      ->capture_default_str();
  ex->add_option("--frames", ea.o.frames, "Frames per sequence (approach, grasp, lift)")->capture_default_str();
  ex->add_option("--subjects", ea.o.subjects, "Subject ids cycle through 0001 .. this")->capture_default_str();
  ex->add_option("--seed", ea.o.seed, "Random seed (rig, motion, appearance)")->capture_default_str();
  ex->add_option("--timestamp", ea.o.timestamp, "Timestamp part of every sample id")->capture_default_str();
  ex->add_option("--model", ea.model, "Hand model (MANO pickle, .oakhand or 'open')")->capture_default_str();
  ex->add_option("--threads", ea.o.threads, "Worker threads (0: all cores)")->capture_default_str();
  ex->add_flag("--capture", ea.o.capture, "Also the lab inputs of the same sequences under capture/ (keypoints, masks, "
                                          "MoCap: `oakink annotate fit --capture OUT/capture`)");
  ex->add_flag("--json", ea.json, "JSON output");
  ex->add_flag("--no-progress", ea.no_progress, "No progress bar");
  ex->callback([] { run_export(ea); });

  auto* show = img->add_subcommand("show", "A picture of samples with their annotations drawn (hand outline, joints, "
                                            "object box; a prediction's joints in red)");
  static ShowArgs sh;
  show->add_option("DIR", sh.data, "The dataset (the folder holding image/)")->required();
  show->add_option("--out", sh.out, "PNG to write")->required();
  show->add_option("--samples", sh.samples, "How many samples, spread over the dataset")->capture_default_str();
  show->add_option("--sequence", sh.sequence, "Only this sequence's samples (a seq id)");
  show->add_option("--split", sh.split, "Take them from this split's test part (SP0, SP1, SP2, SP0-HO)");
  show->add_option("--pred", sh.pred, "Predictions to draw (as bench hmr reads them; with --split)");
  show->add_option("--model", sh.model, "Hand model whose faces outline hand_v (MANO pickle, .oakhand or 'open')")
      ->capture_default_str();
  show->callback([] { run_show(sh); });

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
                  "Predictions in the camera frame, metres: JSON {\"<sample stem>\": {\"joints\": 21 x 3, \"verts\": V x 3, "
                  "\"corners\": 8 x 3}}, an .npz (joints (N, 21, 3), verts, corners; rows in the split's test order) or an "
                  "annotation folder (anno/hand_j, hand_v: e.g. annotate fit's oakink_image/)")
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
  auto* tb = bench->add_subcommand("train-baseline", "Train the small libtorch HMR or HOPE baseline on a split's train part "
                                                     "(CPU; checkpoint after every epoch) and score its test part");
  static TrainArgs ta;
  tb->add_option("--task", ta.o.task, "hmr or hope")->check(CLI::IsMember({"hmr", "hope"}))->capture_default_str();
  tb->add_option("--data", ta.data, "The dataset (the folder holding image/, e.g. from `oakink image export`)")->required();
  tb->add_option("--split", ta.split, "SP0, SP1, SP2 or SP0-HO")->capture_default_str();
  tb->add_option("--out", ta.out, "Folder of the checkpoint (checkpoint.pt) and baseline.json")->required();
  tb->add_option("--pred", ta.pred, "Predict the test part into this .npz and score it (as bench hmr|hope)");
  tb->add_option("--epochs", ta.o.epochs, "Epochs in all (a resumed run goes on to this number)")->capture_default_str();
  tb->add_option("--batch", ta.o.batch, "Batch size")->capture_default_str();
  tb->add_option("--lr", ta.o.lr, "Adam learning rate")->capture_default_str();
  tb->add_option("--crop", ta.o.crop_px, "Crop size in px (the input of the network)")->capture_default_str();
  tb->add_option("--seed", ta.o.seed, "Random seed")->capture_default_str();
  tb->add_option("--threads", ta.o.threads, "Threads (0: all cores)")->capture_default_str();
  tb->add_option("--model", ta.model, "Hand model whose layer makes the vertices (MANO pickle, .oakhand or 'open'; "
                                      "the one the dataset was exported with)")
      ->capture_default_str();
  tb->add_flag("--resume", ta.o.resume, "Go on from OUT/checkpoint.pt");
  tb->add_flag("--no-progress", ta.no_progress, "No progress bar");
  tb->callback([] { run_train(ta); });
  auto* pb = bench->add_subcommand("predict-baseline", "Predict a split's test part with a trained baseline (RUN/checkpoint.pt) "
                                                       "into an .npz, and score it");
  static TrainArgs pa;
  pb->add_option("--data", pa.data, "The dataset (the folder holding image/)")->required();
  pb->add_option("--split", pa.split, "SP0, SP1, SP2 or SP0-HO")->capture_default_str();
  pb->add_option("--out", pa.out, "The baseline's folder (checkpoint.pt)")->required();
  pb->add_option("--pred", pa.pred, "The .npz to write")->required();
  pb->add_option("--threads", pa.o.threads, "Threads (0: all cores)")->capture_default_str();
  pb->add_option("--model", pa.model, "Hand model whose layer makes the vertices")->capture_default_str();
  pb->callback([] {
    const image::Dataset data(pa.data);
    const ink::OwnedHandLayers layers = ink::hand_layers_from_spec(pa.model);
    const auto meta = nlohmann::json::parse(read_file(pa.out + "/baseline.json", "baseline description"));
    predict_and_score(pa, data, *layers.right, meta.at("signature").at("task") == "hope");
  });
}

}  // namespace

OAKINK_REGISTER_COMMANDS(85, add_image_commands);

}  // namespace oakink::cli
