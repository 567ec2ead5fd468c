#pragma once
// A trained generator on disk: a self-describing folder that `oakink gen train` writes and
// `oakink gen sample` / `gen eval` read, without the training data or the optimiser state
// (those stay in the trainer's checkpoint, trainer.hpp).
//
//   MODEL_DIR/model.json     what the networks are and were trained on (ModelInfo, below)
//   MODEL_DIR/coarsenet.pt   CoarseNet's state dict, as torch.save(model.state_dict()) writes it
//   MODEL_DIR/refinenet.pt   RefineNet's state dict
//   MODEL_DIR/bps_basis.npy  the BPS basis the networks read (4096 x 3 float64, m)
//
// The .pt files carry the reference parameter names (networks.hpp), so Python loads them into
// GrabNet's / OakInk's modules with model.load_state_dict(torch.load(path)) (tested with
// python3-torch when it is installed); the basis is np.load-able. model.json (format
// "oakink-gen-model", version 1) names: the task (graspgen / intgen), intents, RefineNet's
// iterations, the hand model (name and vertex count: RefineNet's input size depends on it), the
// translation convention, the basis fingerprint, the training data (split law, train / val
// digests and sizes, category, repository), the training run (epochs, steps, seed, the trainer's
// signature) and the last validation losses. Loading checks the files against it: another task,
// another hand model, another basis or weights of the wrong shapes are refused with a message
// that says what differs.
#include <cstdint>
#include <optional>
#include <string>
#include <vector>

#include "oakink/gen/distances.hpp"
#include "oakink/gen/losses.hpp"
#include "oakink/gen/networks.hpp"
#include "oakink/geom/mesh.hpp"
#include "oakink/hand/model.hpp"

namespace oakink::gen {

constexpr int kModelFormatVersion = 1;

struct ModelInfo {
  Variant variant = Variant::GraspGen;
  int num_intents = 0;              // IntGen: rows of intent_embed (0 for GraspGen)
  int refine_iterations = 3;
  std::string hand_model;           // HandModel::name the networks were trained with
  int hand_vertices = 0;            // its vertex count (RefineNet reads one distance per vertex)
  TranslConvention convention = TranslConvention::OakInk;
  std::uint64_t basis_fingerprint = 0;  // bps_fingerprint of bps_basis.npy
  int train_points = 0;             // surface points per object in training
  // Training data: the split law of dataset.hpp, the digests and sizes of its splits.
  std::string category, repository;
  std::string train_digest, val_digest;
  int train_grasps = 0, val_grasps = 0, train_objects = 0, val_objects = 0;
  // The run.
  int epochs = 0;
  std::int64_t steps = 0;
  std::uint64_t seed = 0;
  std::string trainer_signature;    // Trainer::signature() (JSON text: every option that shaped the weights)
  bool has_val = false;
  LossTerms coarse_val, refine_val; // the last epoch's validation losses (losses.hpp units)
  std::string created;              // UTC time of writing, ISO 8601
  // Networks trained elsewhere (import_model): the files they came from; empty when trained here.
  std::string imported_coarse, imported_refine, imported_bps;

  // "graspgen on mug (open hand, 1754 vertices): 35 train / 12 val grasps, 40 epochs"
  std::string summary() const;
};

// A loaded model: its description, the two networks (eval mode) and the basis.
struct GenModel {
  std::string dir;
  ModelInfo info;
  CoarseNet coarse;
  RefineNet refine;
  geom::MatX3d basis;  // 4096 x 3 (m)
};

// Writes the folder (created when missing; files replaced atomically one by one). \pre the
// networks match info (variant, intents, iterations, vertex count) and basis is 4096 x 3.
// Throws InvalidInputError (mismatch) or IOError (unwritable).
void save_model(const std::string& dir, const CoarseNet& coarse, const RefineNet& refine, const ModelInfo& info,
                const geom::MatX3d& basis);

// Reads model.json only (cheap: for listing models). Throws IOError (missing, not a model
// folder, a newer format version).
ModelInfo read_model_info(const std::string& dir);

// Reads the folder. `hand` is the hand model the caller will pose the networks' hands with:
// refused unless it is the one the model was trained with (name and vertex count);
// `expected` (optional) the task the caller wants. threads: libtorch's for the networks.
// Throws InvalidInputError (other hand model, other task) or IOError (files missing, corrupt,
// weights that do not fit, a basis that is not the one model.json names).
GenModel load_model(const std::string& dir, const hand::HandModel& hand, std::optional<Variant> expected = std::nullopt,
                    int threads = 1);

// Reference networks trained elsewhere (GrabNet's or OakInk's released coarsenet.pt /
// refinenet.pt, or any state dicts with the reference names) wrapped into a model folder, so
// that `gen sample` and `gen eval` use them. The caller says what the files are: the task
// (and IntGen's intents), the translation convention of their family (GrabNet: after
// skinning; OakInk: joint 9, distances.hpp), the hand they were trained with (MANO for the
// released ones: RefineNet reads 778 distances) and the BPS basis (the reference bps.npz,
// key `basis`; empty: this module's basis, right only for networks trained with it).
struct ImportOptions {
  std::string coarse_path, refine_path, bps_path;
  Variant variant = Variant::GraspGen;
  int num_intents = 2;              // IntGen (OakInk's shipped config: 2)
  int refine_iterations = 3;
  TranslConvention convention = TranslConvention::GrabNet;
};
// Loads both files (refusing, with the state dict loader's messages, weights that do not fit
// the task or the hand's vertex count), writes the folder and returns its description.
// Throws InvalidInputError / IOError.
ModelInfo import_model(const std::string& dir, const hand::HandModel& hand, const ImportOptions& options);

// "graspgen", "intgen", "hovergen" -> Variant; InvalidInputError listing them otherwise.
Variant parse_variant(const std::string& name);

}  // namespace oakink::gen
