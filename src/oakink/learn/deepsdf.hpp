#pragma once
// DeepSDF auto-decoder (Park et al. 2019), one per object category, as Tink uses it (paper
// Sec. 3.3 "Implicit Shape Interpolation"): an MLP f(code, x) -> signed distance, trained
// jointly with one latent code per training shape; codes of new shapes by optimising the code
// with the network frozen. CPU only (libtorch, private to this module: no torch type here).
#include <cstdint>
#include <functional>
#include <memory>
#include <string>
#include <vector>

#include "oakink/learn/samples.hpp"

namespace oakink::learn {

// Network shape. Reference (upstream DeepSDF): 8 x 512, code 256, input re-injected at layer
// 4, weight norm, dropout 0.2. The default is a CPU size that trains a category in minutes.
struct DecoderOptions {
  int depth = 6;            // hidden fully connected layers (>= 2)
  int width = 128;          // units per hidden layer
  int code_size = 32;       // latent code dimension (>= 1)
  int latent_in = -1;       // hidden layer whose input is [h, code, x] (-1: depth / 2; 0: none)
  bool weight_norm = true;  // weight normalisation of the hidden layers (Salimans & Kingma)
  double dropout = 0.0;     // dropout probability after each hidden layer (training only)
  static DecoderOptions reference() { return {8, 512, 256, 4, true, 0.2}; }
};

// Training of a category's auto-decoder.
struct TrainOptions {
  int steps = 2000;                 // optimiser steps
  int shapes_per_batch = 8;         // shapes in one step (all when fewer)
  int samples_per_shape = 1024;     // random samples of each of them per step
  double clamp = 0.1;               // L1 on SDF clamped to +-clamp (normalised units)
  double decoder_lr = 1e-3;         // Adam
  double code_lr = 2e-3;            // Adam, the codes' own group
  double lr_decay = 0.5;            // multiply both rates by this ...
  int lr_decay_every = 800;         // ... every this many steps (0: never)
  // lambda of DeepSDF's code term: the batch codes' norm |z| averaged over the samples,
  // ramped in linearly over the first 100 steps (upstream: 100 epochs)
  double code_regularization = 1e-4;
  double code_init_std = -1;        // initial codes ~ N(0, std); -1: 1 / sqrt(code_size)
  std::uint64_t seed = 0;           // everything random is a function of the seed and the step
  // at::set_num_threads. 1: Debian's libtorch multiplies matrices with the system BLAS (single-
  // threaded ATLAS here), and a second thread made steps 2.5x slower (docs/learn.md)
  int threads = 1;
  std::string checkpoint_path;      // empty: no checkpoints; present file: resume from it
  int checkpoint_every = 100;       // steps between checkpoints (and at the end)
  bool progress = true;             // progress bar on stderr (loss, time left)
  // Called after every step; return false to stop early (the run can be resumed from the
  // last checkpoint as if it had never stopped).
  std::function<bool(int step, double loss)> on_step;
};

struct TrainReport {
  int steps_done = 0;          // total steps of the run including resumed ones
  int resumed_from_step = 0;   // 0 when started fresh
  double first_loss = 0;       // loss of the first step of this call
  double final_loss = 0;       // loss of the last step of this call (clamped L1 + code term)
  double final_l1 = 0;         // the clamped L1 part alone (normalised units)
  double seconds = 0;
  std::string termination;     // why it stopped
  std::string summary() const;
};

// Code optimisation for a new shape (auto-decoding, DeepSDF's reconstruct.py).
struct FitOptions {
  int iterations = 400;
  int samples_per_iteration = 8000;
  double lr = 5e-3;             // Adam, divided by 10 halfway
  double code_regularization = 1e-4;  // lambda * mean(z^2)
  double code_init_std = 0.01;
  double clamp = 0.1;
  std::uint64_t seed = 0;
  int threads = 1;  // at::set_num_threads (see TrainOptions::threads)
};

struct FitReport {
  int iterations = 0;
  double first_loss = 0, final_loss = 0;  // clamped L1 (normalised units)
  double seconds = 0;
};

// A trained (or training) auto-decoder with its category normalisation and code table.
class DeepSdf {
 public:
  // An untrained network. \pre depth >= 2, width >= 1, code_size >= 1, width > code_size + 3
  // when latent_in is used, 0 <= dropout < 1, latent_in in [-1, depth - 1].
  explicit DeepSdf(const DecoderOptions& options = {}, std::uint64_t seed = 0);
  ~DeepSdf();
  DeepSdf(DeepSdf&&) noexcept;
  DeepSdf& operator=(DeepSdf&&) noexcept;

  // Trains on all shapes of a category (one code per entry of `shapes`, in order), starting
  // from the network's current weights (those of the constructor for a new run) and fresh
  // codes. With a checkpoint path whose file exists, continues that run instead (same shapes,
  // options and seed required, else InvalidInputError). Blocks; reports on stderr when
  // options.progress. \pre shapes non-empty, each with >= 1 sample, finite values
  TrainReport train(const std::vector<SdfSamples>& shapes, const Normalization& normalization,
                    const TrainOptions& options);
  // The code of a new shape by optimising it with the network frozen.
  std::vector<float> fit_code(const SdfSamples& shape, const FitOptions& options = {},
                              FitReport* report = nullptr) const;

  // Signed distances (normalised units) of #P points (#P * 3 floats, normalised frame) for
  // one code; evaluated in batches, no dropout; threads > 0 sets at::set_num_threads first.
  // \pre code.size() == code_size
  std::vector<float> decode(const std::vector<float>& code, const std::vector<float>& points,
                            int threads = 0) const;

  const DecoderOptions& options() const;
  const Normalization& normalization() const;
  int num_codes() const;
  // The trained code of shape i and its id. \pre 0 <= i < num_codes()
  std::vector<float> code(int i) const;
  const std::string& code_id(int i) const;
  // Index of the code with this id, or -1.
  int find_code(const std::string& id) const;
  // Number of trainable network parameters (codes excluded).
  std::int64_t num_parameters() const;
  // 16 hex digits identifying the network weights, normalisation and options (cache keys).
  std::string fingerprint() const;

  // Model file: network, options, normalisation, codes and ids. Throws IOError.
  void save(const std::string& path) const;
  static DeepSdf load(const std::string& path);

 private:
  struct Impl;
  std::unique_ptr<Impl> impl_;
};

}  // namespace oakink::learn
