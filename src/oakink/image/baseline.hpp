#pragma once
// The image benchmarks' baselines (issue 14, section 4): two small networks trained on CPU on
// an exported dataset, to show that the data, the splits and the evaluators work together.
// They are not meant to compete with I2L-MeshNet or HandTailor.
//
// Input: a square crop around the hand, 1.5 x the box of its projected joints (the ground
// truth box, as the OakInk-HMR evaluation crops), resampled to crop_px x crop_px.
// Network: five stride-2 3x3 convolutions with batch norm and ReLU (24 ... 192 channels), a
// global mean, a 256-wide layer and one linear head. It regresses
//   - the 21 joints relative to the root joint 9 (the middle finger's MCP, OakInk-HMR's
//     CENTER_IDX), in decimetres;
//   - the root's position in the crop ([-1, 1]);
//   - the hand layer's parameters in the camera frame: 48 axis-angle values and 10 betas;
//   - HOPE only: the 8 object box corners relative to the root, in decimetres.
// Loss: L1 on joints, root and corners, 0.1 x MSE on the pose, 0.01 x MSE on the betas; Adam.
// Prediction: the root is lifted from its pixel with the true root depth (as OakInk-HMR's
// protocol does: z = z_root,gt), the joints are root + offsets, and the vertices come out of
// the hand layer at the predicted parameters, placed rigidly on the predicted joints
// (Umeyama without scale, as hybrid inverse-kinematics methods such as HandTailor place their
// mesh). So MPJPE measures the joint head, MPVPE the parameters' articulation and shape on top.
// libtorch is private to this file's implementation (baseline.cpp).
#include <cstdint>
#include <functional>
#include <string>
#include <vector>

#include "oakink/hand/layer.hpp"
#include "oakink/image/layout.hpp"

namespace oakink::image {

struct BaselineOptions {
  std::string task = "hmr";  // "hmr" or "hope"
  int epochs = 20;
  int batch = 32;
  double lr = 1e-3;
  int crop_px = 128;
  std::uint64_t seed = 1;
  int threads = 0;           // 0: all cores
  bool resume = false;       // go on from OUT/checkpoint.pt
};

struct BaselineReport {
  int train_samples = 0;
  int first_epoch = 0;       // 0, or where a resumed run started
  int epochs = 0;            // finished in all
  std::vector<double> epoch_loss;  // mean training loss of each epoch (all runs)
  double seconds = 0;        // this run's training time
};

// Trains on the split's train part; writes OUT/checkpoint.pt after every epoch and
// OUT/baseline.json (options, loss curve) at the end. `progress(done, total)` after each
// batch of this run. \throws InvalidInputError for bad options or a split without training
// samples, IOError when a file cannot be read or written
BaselineReport train_baseline(const Dataset& data, const std::string& protocol, const hand::HandLayer& layer,
                              const std::string& out_dir, const BaselineOptions& options,
                              const std::function<void(int, int)>& progress = {});

// Predicts the split's test part with OUT/checkpoint.pt and writes `pred_path` as an .npz
// (joints (N, 21, 3), verts (N, V, 3), corners (N, 8, 3) for HOPE; camera frame, m; the rows
// in the test list's order), which `oakink bench hmr|hope --pred` reads. Returns N.
int predict_baseline(const Dataset& data, const std::string& protocol, const hand::HandLayer& layer,
                     const std::string& out_dir, const std::string& pred_path, int threads = 0,
                     const std::function<void(int, int)>& progress = {});

}  // namespace oakink::image
