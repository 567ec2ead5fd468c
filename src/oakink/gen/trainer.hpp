#pragma once
// Training of GraspGen's CoarseNet and RefineNet (and IntGen's CoarseIntentNet) on a
// GraspDataset, as GENERATION.md section 2 describes GrabNet's and OakInk's recipes:
//
//   optimiser   one Adam per network, lr 5e-4, L2 weight decay (OGG 0; GN 5e-4, "reg_coef"),
//               batch 256, shuffled each epoch, drop_last (GN trainer.py#L111-112, L409-412;
//               OGG train_{Coarse,Refine}Net_OIShape.yml#L48-60, net_utils.py#L57-110)
//   schedule    OGG: MultiStepLR(milestones [268], gamma 0.1) over 268 epochs (in effect none);
//               GN: ReduceLROnPlateau('min', factor 0.1, patience 10) on the validation total
//               loss, early stopping with patience 8, 500 epochs (TrainerOptions::grabnet())
//   CoarseNet   z = mu + std eps (the posterior's reparameterised sample, eps ~ N(0, I)),
//               decode, 6D -> rotations -> the hand layer with the ground truth's shape (OGG
//               coarse_net.py#L181-185), coarse_loss (losses.hpp)
//   RefineNet   input: the ground truth perturbed online as OGG's PoseDisturber does
//               (pose_disturber.py#L8-27): translation + N(0, 0.02 m), root axis-angle +
//               N(0, 0.004), finger axis-angle + N(0, 0.2) per component; its 6D start state
//               R[:, :2], h2o of the perturbed hand; 3 iterations, h2o recomputed through the
//               hand layer before iterations 2 and 3 (with gradient, as GN models.py#L181-184);
//               refine_loss on the final hand (OakInk's weights 35 / 35 / 30)
//   contact     w from ContactCounter over the train split (GrabNet ships rhand_weight.npy,
//   weights     recipe unpublished; losses.hpp)
// Both networks train in the same loop on the same batches (as GN; OGG runs each alone, which
// train_coarse / train_refine reproduce), each with its own optimiser and schedule. Dropout 0.3
// in RefineNet and BatchNorm's batch statistics are active in training (train mode), off in
// validation (eval mode).
//
//   augmentation OGG's random rotation of object and hand together (sigma 60 deg for
//               CoarseNet's samples, 20 deg for RefineNet's, grabnet_transform.py#L25, L47-61)
//   HoverGen     CoarseHandoverNet conditioned on the giver's global rotation and translation
//               (GraspSample::giver_*), CoarseNet's loss; RefineHandoverNet reads h2h (each
//               vertex to the nearest giver vertex) beside h2o, recomputed before iterations 2
//               and 3, with RefineLossWeights::handover() (OGG coarse_handover_net.py,
//               refine_handover_net.py#L40-226; TrainerOptions::hovergen()); the giver rotates
//               with object and hand in the augmentation
// Not reproduced (docs/gen.md section 10): the best-validation snapshot (the final weights are
// kept); validation samples are not rotated.
//
// Determinism: everything random is a function of (seed, epoch, step): the epoch's order
// (SplitMix64 Fisher-Yates), the augmentation's angles (SplitMix64, Box-Muller), and torch's
// generator is re-seeded before every step (z, the perturbation, dropout) and before validation. So a run resumed from a checkpoint continues
// exactly as if it had never stopped, without storing generator states: the checkpoint holds
// both modules (parameters and BatchNorm buffers), both Adam states, the epoch, the seed, the
// schedules' state and the loss history. Same seed, same threads, same machine: same weights
// (libtorch's CPU kernels may differ across CPUs; README "Same input, same result").
//
// Units: metres, radians; losses as losses.hpp defines them (metres inside the terms).
// Torch is private to the module: no torch type in this header (pimpl).
#include <cstdint>
#include <functional>
#include <memory>
#include <string>
#include <vector>

#include "oakink/gen/dataset.hpp"
#include "oakink/gen/losses.hpp"
#include "oakink/gen/model_dir.hpp"
#include "oakink/gen/networks.hpp"

namespace oakink::gen {

// OGG PoseDisturber (pose_disturber.py#L8-27): Gaussian noise added to the ground truth.
struct Perturbation {
  double transl_sigma_m = 0.02;
  double root_sigma_rad = 0.004;    // per axis-angle component of the global rotation
  double finger_sigma_rad = 0.2;    // per axis-angle component of the 15 finger joints
};

enum class LrSchedule {
  MultiStep,  // lr * gamma^(number of milestones <= epoch) (OGG)
  Plateau,    // ReduceLROnPlateau('min', factor, patience) on the validation total loss (GN)
};

struct TrainerOptions {
  Variant variant = Variant::GraspGen;  // HoverGen: start from hovergen() (its loss weights)
  int num_intents = 2;                  // IntGen: rows of intent_embed (dataset intents must be below it)
  int refine_iterations = 3;            // RefineNet n_iters
  bool train_coarse = true, train_refine = true;

  int epochs = 268;                     // OGG 268, GN 500
  int batch_size = 256;                 // drop_last: an epoch has floor(#train / batch_size) steps
  double lr = 5e-4;
  double weight_decay = 0;              // Adam's L2 term (OGG 0, GN 5e-4)
  LrSchedule schedule = LrSchedule::MultiStep;
  std::vector<int> lr_milestones{268};  // epochs (0-based: from epoch m on, one more factor gamma)
  double lr_gamma = 0.1;
  double plateau_factor = 0.1;          // Plateau: lr *= factor after `patience` epochs without improvement
  int plateau_patience = 10;
  double plateau_threshold = 1e-4;      // PyTorch's default: improvement means < best * (1 - threshold)
  int early_stop_patience = 0;          // 0: never; GN 8 (epochs without a better validation loss)

  CoarseLossWeights coarse_loss{};
  RefineLossWeights refine_loss{};      // OakInk's 35 / 35 / 30 (GrabNet: RefineLossWeights::grabnet())
  Perturbation perturbation{};
  // RefineNet's start from CoarseNet's own samples (not in the references): this fraction of
  // each RefineNet batch (the first round(f B) samples) starts from CoarseNet's decode of
  // z ~ N(0, I) for the sample's object (eval mode, no gradient), as at sampling time, instead
  // of the perturbed ground truth; the target stays the ground truth. Against RefineNet's
  // extrapolation from CoarseNet's hands, which lie outside the perturbation it learnt from
  // (docs/gen.md section 16). 0: off (the references).
  double refine_from_coarse = 0;
  // RefineNet's correction heads (out_p, out_t) start at zero (not in the references, which
  // keep PyTorch's default initialisation): an untrained RefineNet then leaves the hand where
  // it is, and training starts from "change nothing" instead of from random corrections of
  // tens of centimetres, which ~150 steps (a small repository) do not unlearn
  // (docs/gen.md section 16). false: the references' initialisation.
  bool zero_init_refine_heads = false;
  // OGG's augmentation (grabnet_transform.py#L25, L47-61): every sample of every step rotated
  // with its object about the object's centre by xyz Euler angles ~ N(0, sigma) each, clamped
  // to +-min(180, 3 sigma) degrees (rotate_sample, euler_xyz); 0: none.
  double augment_coarse_deg = 60;
  double augment_refine_deg = 20;
  double contact_radius_m = 0.005;      // ContactCounter radius over the train split
  // KL warm-up (not in the references; against the posterior collapse of small datasets, where
  // the encoder falls to the prior and the decoder ignores z): CoarseNet's training KL weight
  // is kl_coef * min(1, epoch / kl_warmup_epochs) (0 in the first epoch); validation uses the
  // full weight. 0: off (the references).
  int kl_warmup_epochs = 0;

  std::uint64_t seed = 23;              // OGG's seed (GN 4815)
  int threads = 1;                      // at::set_num_threads and OpenBLAS's

  std::string checkpoint_path;          // empty: none; an existing file: resume from it
  int checkpoint_every = 1;             // epochs between checkpoints (and after the last one)
  // Called with one line of progress (a step, or an epoch's summary) at most every
  // progress_interval_s seconds, and with the last epoch's summary always; none when empty.
  std::function<void(const std::string& line)> on_progress;
  double progress_interval_s = 5;

  // GN's recipe (grabnet_cfg.yaml): weight decay 5e-4, plateau schedule, early stopping 8,
  // 500 epochs, seed 4815, RefineNet loss weights 35 / 20 / 10, no augmentation (GN trains on
  // frames that carry their recorded object rotations).
  static TrainerOptions grabnet();
  // OGG's HoverGen recipe (handover/train_*HandoverNet_OIShape.yml): Variant::HoverGen,
  // RefineLossWeights::handover(), 512 epochs, augmentation 20 degrees for both networks.
  static TrainerOptions hovergen();
};

// The mean weighted losses of an epoch (train: over its steps; validation: over the val split).
struct EpochReport {
  int epoch = 0;          // 1-based: the number of epochs done
  int steps = 0;          // optimiser steps in this epoch
  LossTerms coarse_train, refine_train, coarse_val, refine_val;
  bool has_val = false;
  double coarse_lr = 0, refine_lr = 0;
  double seconds = 0;
  std::string summary() const;
};

struct TrainReport {
  int epochs_done = 0;          // including the resumed ones
  int resumed_from_epoch = 0;   // 0 when started fresh
  std::int64_t steps_done = 0;  // optimiser steps of the whole run
  std::vector<EpochReport> history;  // every epoch of the run (resumed ones from the checkpoint)
  std::string train_digest, val_digest;
  int train_grasps = 0, val_grasps = 0;
  double seconds = 0;           // this call
  std::string termination;
  std::string summary() const;
};

class Trainer {
 public:
  // Fresh networks (seeded from options.seed), the contact weights of the train split.
  // `dataset` must outlive the trainer; `model` is the hand model the dataset was built with.
  // \pre the train split holds >= batch_size >= 2 grasps; the model has the dataset's vertex
  // count; IntGen: every train / val grasp has an intent below num_intents; HoverGen: every
  // sample has a giver (and refine_loss.h2h > 0), other variants none; options in range.
  // Violations throw InvalidInputError saying what to change.
  Trainer(const GraspDataset& dataset, const hand::HandModel& model, const TrainerOptions& options = {});
  ~Trainer();
  Trainer(Trainer&&) noexcept;
  Trainer& operator=(Trainer&&) noexcept;

  // Trains up to options.epochs (continuing from options.checkpoint_path when that file
  // exists, else from the trainer's current state); blocks. `on_epoch` (optional) is called
  // after each epoch; returning false stops the run there (a checkpoint is written first when
  // a path is set). A non-finite loss stops the run before the update of the network that
  // gave it (termination "diverged: ..."); that epoch is neither counted nor saved, so go back
  // to the last checkpoint (with a lower lr: a new run).
  TrainReport train(const std::function<bool(const EpochReport&)>& on_epoch = {});

  // The whole training state (see the top of this header). Throws IOError naming the file.
  void save_checkpoint(const std::string& path) const;
  // Restores it; throws InvalidInputError when the checkpoint belongs to another run (other
  // dataset split, hand model, variant or options), IOError when unreadable.
  void load_checkpoint(const std::string& path);

  int epochs_done() const;
  // The run's signature (JSON text): the dataset's digests, hand model, points, basis and
  // convention, the variant and every option that shapes the weights (what load_checkpoint
  // compares; model files keep it, model_dir.hpp).
  std::string signature() const;
  // The model folder's description of the networks as they are now (model_dir.hpp): task,
  // hand model, basis, splits, epochs and steps done, the signature, the last epoch's
  // validation losses. category and repository are left empty for the caller to fill.
  ModelInfo model_info() const;
  // save_model(dir, coarse(), refine(), info, the dataset's basis).
  void save_model(const std::string& dir, const ModelInfo& info) const;
  const ContactWeights& contact_weights() const;
  // The networks being trained (in eval mode between calls), e.g. to sample or to compare.
  const CoarseNet& coarse() const;
  const RefineNet& refine() const;

  // The mean losses over a split (eval mode; z = the posterior's sample and the perturbation
  // drawn from a generator seeded by options.seed, the same every call).
  LossTerms evaluate_coarse(Split split) const;
  LossTerms evaluate_refine(Split split) const;

 private:
  struct Impl;
  std::unique_ptr<Impl> impl_;
};

}  // namespace oakink::gen
