#include "oakink/gen/trainer.hpp"

#include <torch/optim/adam.h>
#include <torch/serialize/input-archive.h>
#include <torch/serialize/output-archive.h>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <limits>
#include <nlohmann/json.hpp>
#include <sstream>
#include <tuple>

#include "oakink/core/errors.hpp"
#include "oakink/gen/bps.hpp"
#include "oakink/gen/random.hpp"
#include "oakink/gen/torch_hand.hpp"
#include "oakink/gen/torch_internal.hpp"

namespace oakink::gen {
namespace {

using detail::LossTensorsOut;
using Json = nlohmann::json;

constexpr const char* kFormat = "oakink.gen.trainer/1";

// A seed that depends only on (seed, what, index): what 1 = a training step (index = global
// step), 2 = evaluation, 3 = an epoch's order (index = epoch).
std::uint64_t stream_seed(std::uint64_t seed, std::uint64_t what, std::uint64_t index) {
  std::uint64_t x = seed;
  std::uint64_t a = splitmix(x) ^ (what * 0xd1b54a32d192ed03ULL);
  a ^= splitmix(a) + index * 0x8cb92ba72f3d8dd7ULL;
  return splitmix(a);
}

using learn::torch_support::read_string;
using learn::torch_support::write_string;

// Fisher-Yates with SplitMix64 (std::shuffle's algorithm is implementation-defined).
std::vector<int> shuffled(std::vector<int> v, std::uint64_t seed) {
  std::uint64_t x = seed;
  for (std::size_t i = v.size(); i > 1; --i) {
    const auto j = std::size_t(splitmix(x) % i);  // bias below i / 2^64, negligible
    std::swap(v[i - 1], v[j]);
  }
  return v;
}


Json terms_json(const LossTerms& t) { return Json::array({t.kl, t.h2o, t.o2h, t.vertex, t.edge, t.total, t.h2h}); }
LossTerms terms_from_json(const Json& j) {  // 6 entries before HoverGen's h2h
  return {j.at(0).get<double>(), j.at(1).get<double>(), j.at(2).get<double>(),
          j.at(3).get<double>(), j.at(4).get<double>(), j.at(5).get<double>(),
          j.size() > 6 ? j.at(6).get<double>() : 0.0};
}
Json epoch_json(const EpochReport& e) {
  return {{"epoch", e.epoch},
          {"steps", e.steps},
          {"coarse_train", terms_json(e.coarse_train)},
          {"refine_train", terms_json(e.refine_train)},
          {"coarse_val", terms_json(e.coarse_val)},
          {"refine_val", terms_json(e.refine_val)},
          {"has_val", e.has_val},
          {"coarse_lr", e.coarse_lr},
          {"refine_lr", e.refine_lr},
          {"seconds", e.seconds}};
}
EpochReport epoch_from_json(const Json& j) {
  EpochReport e;
  e.epoch = j.at("epoch");
  e.steps = j.at("steps");
  e.coarse_train = terms_from_json(j.at("coarse_train"));
  e.refine_train = terms_from_json(j.at("refine_train"));
  e.coarse_val = terms_from_json(j.at("coarse_val"));
  e.refine_val = terms_from_json(j.at("refine_val"));
  e.has_val = j.at("has_val");
  e.coarse_lr = j.at("coarse_lr");
  e.refine_lr = j.at("refine_lr");
  e.seconds = j.at("seconds");
  return e;
}

// One batch as tensors (float32; intent int64).
struct Batch {
  torch::Tensor bps, rot, transl, pose, shape, verts, object, h2o, o2h, intent;
  torch::Tensor giver_rot, giver_transl, giver_verts, h2h;  // HoverGen: B x 9, B x 3, B x V x 3, B x V
};

// Rotations of the B samples of a step by xyz Euler angles ~ N(0, sigma) each, clamped to
// +-min(pi, 3 sigma) (OGG grabnet_transform.py#L47-61); normals by Box-Muller from SplitMix64.
std::vector<Eigen::Matrix3d> augment_rotations(std::uint64_t seed, int B, double sigma_deg) {
  const double sigma = sigma_deg * M_PI / 180, limit = std::min(M_PI, 3 * sigma);
  std::uint64_t x = seed;
  std::vector<Eigen::Matrix3d> out;
  for (int k = 0; k < B; ++k) {
    Eigen::Vector3d a;
    for (int c = 0; c < 3; ++c) a[c] = std::clamp(sigma * standard_normal(x), -limit, limit);
    out.push_back(euler_xyz(a));
  }
  return out;
}

// rotations: empty for none, else one per sample (rotate_sample; the BPS recomputed when with_bps).
Batch gather(const GraspDataset& ds, const int* idx, int B, const std::vector<Eigen::Matrix3d>& rotations = {},
             bool with_bps = true) {
  const std::int64_t V = ds.num_vertices, N = ds.num_points, S = ds.samples[std::size_t(idx[0])].shape.size();
  Batch b;
  b.bps = torch::zeros({B, kBpsSize}, torch::kFloat32);
  b.rot = torch::empty({B, 9}, torch::kFloat32);
  b.transl = torch::empty({B, 3}, torch::kFloat32);
  b.pose = torch::empty({B, hand::kPoseDim}, torch::kFloat32);
  b.shape = torch::empty({B, S}, torch::kFloat32);
  b.verts = torch::empty({B, V, 3}, torch::kFloat32);
  b.object = torch::empty({B, N, 3}, torch::kFloat32);
  b.h2o = torch::empty({B, V}, torch::kFloat32);
  b.o2h = torch::empty({B, N}, torch::kFloat32);
  b.intent = torch::empty({B}, torch::kLong);
  const bool giver = ds.samples[std::size_t(idx[0])].has_giver;  // all or none (the trainer checks)
  if (giver) {
    b.giver_rot = torch::empty({B, 9}, torch::kFloat32);
    b.giver_transl = torch::empty({B, 3}, torch::kFloat32);
    b.giver_verts = torch::empty({B, V, 3}, torch::kFloat32);
    b.h2h = torch::empty({B, V}, torch::kFloat32);
  }
  float *bps = b.bps.data_ptr<float>(), *rot = b.rot.data_ptr<float>(), *tr = b.transl.data_ptr<float>(),
        *pose = b.pose.data_ptr<float>(), *shape = b.shape.data_ptr<float>(), *verts = b.verts.data_ptr<float>(),
        *obj = b.object.data_ptr<float>(), *h2o = b.h2o.data_ptr<float>(), *o2h = b.o2h.data_ptr<float>();
  std::int64_t* intent = b.intent.data_ptr<std::int64_t>();
  RotatedSample rotated;
  for (int k = 0; k < B; ++k) {
    const GraspSample* sp = &ds.samples[std::size_t(idx[k])];
    const geom::MatX3d* points = &ds.objects[std::size_t(sp->object)].points;
    const Eigen::VectorXd* bps_values = &ds.objects[std::size_t(sp->object)].bps;
    if (!rotations.empty()) {
      rotated = rotate_sample(ds, idx[k], rotations[std::size_t(k)], with_bps);
      sp = &rotated.sample;
      points = &rotated.points;
      bps_values = &rotated.bps;
    }
    const GraspSample& s = *sp;
    if (bps_values->size() == kBpsSize)
      for (int j = 0; j < kBpsSize; ++j) *bps++ = float((*bps_values)[j]);
    else
      bps += kBpsSize;  // not read (RefineNet's batch)
    for (int r = 0; r < 3; ++r)
      for (int c = 0; c < 3; ++c) *rot++ = float(s.global_rotation(r, c));  // row-major (GN L97)
    for (int c = 0; c < 3; ++c) *tr++ = float(s.transl[c]);
    for (int j = 0; j < hand::kPoseDim; ++j) *pose++ = float(s.pose[j]);
    for (std::int64_t j = 0; j < S; ++j) *shape++ = float(s.shape[j]);
    for (Eigen::Index j = 0; j < s.verts.size(); ++j) *verts++ = float(s.verts.data()[j]);
    for (Eigen::Index j = 0; j < points->size(); ++j) *obj++ = float(points->data()[j]);
    for (std::int64_t j = 0; j < V; ++j) *h2o++ = float(s.h2o[j]);
    for (std::int64_t j = 0; j < N; ++j) *o2h++ = float(s.o2h[j]);
    intent[k] = std::max(0, s.intent);
    if (giver) {
      float *grot = b.giver_rot.data_ptr<float>() + 9 * k, *gt = b.giver_transl.data_ptr<float>() + 3 * k,
            *gv = b.giver_verts.data_ptr<float>() + 3 * V * k, *gh = b.h2h.data_ptr<float>() + V * k;
      for (int r = 0; r < 3; ++r)
        for (int c = 0; c < 3; ++c) *grot++ = float(s.giver_rotation(r, c));  // row-major, as the hand's
      for (int c = 0; c < 3; ++c) *gt++ = float(s.giver_transl[c]);
      for (Eigen::Index j = 0; j < s.giver_verts.size(); ++j) *gv++ = float(s.giver_verts.data()[j]);
      for (std::int64_t j = 0; j < V; ++j) *gh++ = float(s.h2h[j]);
    }
  }
  return b;
}

// The state of one network's schedule and early stopping.
struct Schedule {
  double lr = 0;
  double plateau_best = std::numeric_limits<double>::infinity();
  int plateau_bad = 0;
  double stop_best = std::numeric_limits<double>::infinity();
  int stop_bad = 0;
  bool stopped = false;
  Json json() const {
    return {{"lr", lr},
            {"plateau_best", std::isfinite(plateau_best) ? Json(plateau_best) : Json(nullptr)},
            {"plateau_bad", plateau_bad},
            {"stop_best", std::isfinite(stop_best) ? Json(stop_best) : Json(nullptr)},
            {"stop_bad", stop_bad},
            {"stopped", stopped}};
  }
  void from_json(const Json& j) {
    const double inf = std::numeric_limits<double>::infinity();
    lr = j.at("lr");
    plateau_best = j.at("plateau_best").is_null() ? inf : j.at("plateau_best").get<double>();
    plateau_bad = j.at("plateau_bad");
    stop_best = j.at("stop_best").is_null() ? inf : j.at("stop_best").get<double>();
    stop_bad = j.at("stop_bad");
    stopped = j.at("stopped");
  }
};

}  // namespace

TrainerOptions TrainerOptions::grabnet() {
  TrainerOptions o;
  o.epochs = 500;
  o.weight_decay = 5e-4;
  o.schedule = LrSchedule::Plateau;
  o.early_stop_patience = 8;
  o.seed = 4815;
  o.refine_loss = RefineLossWeights::grabnet();
  o.augment_coarse_deg = o.augment_refine_deg = 0;  // GN's frames come with their recorded object rotations
  return o;
}

TrainerOptions TrainerOptions::hovergen() {
  TrainerOptions o;
  o.variant = Variant::HoverGen;
  o.epochs = 512;  // OGG handover/train_{Coarse,Refine}HandoverNet_OIShape.yml
  o.lr_milestones = {512};
  o.refine_loss = RefineLossWeights::handover();
  o.augment_coarse_deg = o.augment_refine_deg = 20;  // OGG GrabNetTransformHandover RAND_DEG_STD 20
  return o;
}

std::string EpochReport::summary() const {
  std::ostringstream s;
  s.precision(5);
  s << "epoch " << epoch << ": " << steps << " steps, train loss coarse " << coarse_train.total << " refine "
    << refine_train.total;
  if (has_val) s << ", val coarse " << coarse_val.total << " refine " << refine_val.total;
  s << ", lr " << coarse_lr << " / " << refine_lr << ", " << seconds << " s";
  return s.str();
}

std::string TrainReport::summary() const {
  std::ostringstream s;
  s.precision(5);
  s << "gen training: " << epochs_done << " epochs, " << steps_done << " steps";
  if (resumed_from_epoch > 0) s << " (resumed after epoch " << resumed_from_epoch << ")";
  s << " on " << train_grasps << " train grasps (md5 " << train_digest << "), " << val_grasps << " val grasps (md5 "
    << val_digest << ")";
  if (!history.empty()) s << "; last " << history.back().summary();
  s << "; " << seconds << " s; " << termination;
  return s.str();
}

struct Trainer::Impl {
  const GraspDataset* ds = nullptr;
  TrainerOptions opt;
  TorchHandLayer hand;
  CoarseNet coarse;
  RefineNet refine;
  std::shared_ptr<detail::CoarseModule> cm;
  std::shared_ptr<detail::RefineModule> rm;
  std::unique_ptr<torch::optim::Adam> adam_c, adam_r;
  ContactWeights contact;
  detail::LossContext ctx;
  std::vector<int> train_idx, val_idx;
  int epoch = 0;
  std::int64_t steps = 0;
  Schedule sc, sr;
  std::vector<EpochReport> history;
  Json signature;

  Impl(const GraspDataset& d, const hand::HandModel& model, const TrainerOptions& o)
      : ds(&d),
        opt(o),
        hand(model),
        coarse(CoarseNetConfig{o.variant, o.num_intents, o.threads}, o.seed),
        refine(RefineNetConfig{o.variant == Variant::HoverGen ? Variant::HoverGen : Variant::GraspGen,
                               o.refine_iterations, o.threads, model.num_vertices()},
               o.seed + 1) {
    cm = detail::NetworkAccess::module(coarse);
    rm = detail::NetworkAccess::module(refine);
    if (o.zero_init_refine_heads) {
      torch::NoGradGuard no_grad;
      for (torch::nn::Linear* head : {&rm->out_p, &rm->out_t}) {
        (*head)->weight.zero_();
        (*head)->bias.zero_();
      }
    }
    adam_c = std::make_unique<torch::optim::Adam>(cm->parameters(),
                                                  torch::optim::AdamOptions(o.lr).weight_decay(o.weight_decay));
    adam_r = std::make_unique<torch::optim::Adam>(rm->parameters(),
                                                  torch::optim::AdamOptions(o.lr).weight_decay(o.weight_decay));
    sc.lr = sr.lr = o.lr;
    train_idx = d.split_indices(Split::Train);
    val_idx = d.split_indices(Split::Val);
    contact = d.contact_weights(Split::Train, o.contact_radius_m);
    ctx = detail::make_loss_context(contact.weights, hand_edges(model.faces), model.faces);
    signature = {
        {"dataset",
         {{"train", d.split_digest(Split::Train)},
          {"val", d.split_digest(Split::Val)},
          {"vertices", d.num_vertices},
          {"hand_model", d.hand_model},
          {"points", d.num_points},
          {"basis", d.basis_fingerprint},
          {"convention", convention_name(d.convention)}}},
        {"variant", variant_name(o.variant)},
        {"num_intents", o.num_intents},
        {"refine_iterations", o.refine_iterations},
        {"train_coarse", o.train_coarse},
        {"train_refine", o.train_refine},
        {"batch_size", o.batch_size},
        {"lr", o.lr},
        {"weight_decay", o.weight_decay},
        {"schedule", o.schedule == LrSchedule::Plateau ? "plateau" : "multistep"},
        {"lr_milestones", o.lr_milestones},
        {"lr_gamma", o.lr_gamma},
        {"plateau", {o.plateau_factor, o.plateau_patience, o.plateau_threshold}},
        {"early_stop_patience", o.early_stop_patience},
        {"coarse_loss",
         {o.coarse_loss.kl_coef, o.coarse_loss.h2o, o.coarse_loss.o2h, o.coarse_loss.vertex, o.coarse_loss.edge,
          o.coarse_loss.band_low_m, o.coarse_loss.band_high_m, o.coarse_loss.far_weight, o.coarse_loss.inside_weight}},
        {"refine_loss", {o.refine_loss.kl_coef, o.refine_loss.h2o, o.refine_loss.vertex, o.refine_loss.edge}},
        {"perturbation",
         {o.perturbation.transl_sigma_m, o.perturbation.root_sigma_rad, o.perturbation.finger_sigma_rad}},
        {"contact_radius_m", o.contact_radius_m},
        {"augment_deg", {o.augment_coarse_deg, o.augment_refine_deg}},
        {"kl_warmup_epochs", o.kl_warmup_epochs},
        {"seed", o.seed}};
    if (o.refine_from_coarse > 0) signature["refine_from_coarse"] = o.refine_from_coarse;  // as below
    if (o.zero_init_refine_heads) signature["zero_init_refine_heads"] = true;
    if (o.variant == Variant::HoverGen)  // only there, so the signatures of earlier runs stay as they were
      signature["refine_loss_handover"] = {o.refine_loss.h2h, o.refine_loss.h2o_raw_weights};
  }

  // Predicted vertices B x V x 3 under the dataset's translation convention.
  torch::Tensor hand_verts(const torch::Tensor& R, const torch::Tensor& shape, const torch::Tensor& transl) const {
    auto [v, j] = hand.impl().forward_rotmat(R, shape, torch::Tensor());
    if (ds->convention == TranslConvention::OakInk) v = v - j.narrow(1, 4, 1);
    return v + transl.unsqueeze(1);
  }

  torch::Tensor condition(const Batch& b) const {
    if (opt.variant == Variant::IntGen) return cm->intent_embed->weight.index_select(0, b.intent);
    if (opt.variant == Variant::HoverGen) return torch::cat({b.giver_rot, b.giver_transl}, 1);  // OGG alt_* inputs
    return {};
  }

  // kl_scale: the KL warm-up's factor in training (TrainerOptions::kl_warmup_epochs), 1 in validation.
  LossTensorsOut coarse_forward(const Batch& b, double kl_scale = 1) const {
    const torch::Tensor cond = condition(b);
    const auto [mu, std] = cm->encode(b.bps, b.rot, b.transl, cond);
    const torch::Tensor z = mu + std * torch::randn_like(std);  // Normal(mu, std).rsample()
    const auto [pose6d, transl] = cm->decode(z, b.bps, cond);
    detail::LossTensors in;
    in.verts = hand_verts(detail::rotmat_from_6d(pose6d), b.shape, transl);
    in.gt_verts = b.verts;
    in.object = b.object;
    in.gt_h2o = b.h2o;
    in.gt_o2h = b.o2h;
    in.mu = mu;
    in.std = std;
    CoarseLossWeights w = opt.coarse_loss;
    w.kl_coef *= kl_scale;
    return detail::coarse_loss(in, ctx, w);
  }

  torch::Tensor h2o_of(const torch::Tensor& verts, const torch::Tensor& object) const {
    return detail::point2point_signed(verts, torch::zeros_like(verts), object).h2o;  // the sign is not needed
  }

  LossTensorsOut refine_forward(const Batch& b) const {
    const std::int64_t B = b.pose.size(0);
    const bool handover = opt.variant == Variant::HoverGen;
    torch::Tensor pose6d, transl, h2o, h2h;
    {
      // OGG PoseDisturber on the ground truth, then the start state and its distances.
      torch::NoGradGuard no_grad;
      torch::Tensor sigma = torch::full({1, hand::kPoseDim}, float(opt.perturbation.finger_sigma_rad));
      sigma.narrow(1, 0, 3).fill_(float(opt.perturbation.root_sigma_rad));
      const torch::Tensor aa = b.pose + torch::randn_like(b.pose) * sigma;
      transl = b.transl + torch::randn_like(b.transl) * float(opt.perturbation.transl_sigma_m);
      torch::Tensor R0 = detail::rodrigues(aa.reshape({B, 16, 3}));
      pose6d = detail::rotmat_to_6d(R0);
      const std::int64_t from_coarse = std::llround(opt.refine_from_coarse * double(B));
      if (from_coarse > 0) {
        // CoarseNet's samples for the first samples' objects, as sampling makes them.
        const bool was_training = cm->is_training();
        cm->eval();
        const torch::Tensor cond = condition(b).defined() ? condition(b).narrow(0, 0, from_coarse) : torch::Tensor();
        const auto [p6, t] = cm->decode(torch::randn({from_coarse, kLatentSize}), b.bps.narrow(0, 0, from_coarse), cond);
        cm->train(was_training);
        pose6d = torch::cat({p6, pose6d.narrow(0, from_coarse, B - from_coarse)}, 0);
        transl = torch::cat({t, transl.narrow(0, from_coarse, B - from_coarse)}, 0);
        R0 = detail::rotmat_from_6d(pose6d);
      }
      const torch::Tensor v0 = hand_verts(R0, b.shape, transl);
      h2o = h2o_of(v0, b.object);
      if (handover) h2h = h2o_of(v0, b.giver_verts);
    }
    for (int it = 0; it < opt.refine_iterations; ++it) {
      if (it > 0) {
        const torch::Tensor v = hand_verts(detail::rotmat_from_6d(pose6d), b.shape, transl);
        h2o = h2o_of(v, b.object);
        if (handover) h2h = h2o_of(v, b.giver_verts);  // OGG refine_handover_net.py#L178-180
      }
      std::tie(pose6d, transl) = rm->iterate(h2o, h2h, pose6d, transl);
    }
    detail::LossTensors in;
    in.verts = hand_verts(detail::rotmat_from_6d(pose6d), b.shape, transl);
    in.gt_verts = b.verts;
    in.object = b.object;
    in.gt_h2o = b.h2o;
    in.gt_o2h = b.o2h;
    in.giver = b.giver_verts;
    in.gt_h2h = b.h2h;
    return detail::refine_loss(in, ctx, opt.refine_loss);
  }

  LossTerms evaluate(const std::vector<int>& idx, bool coarse_net) const {
    torch::NoGradGuard no_grad;
    torch::manual_seed(stream_seed(opt.seed, 2, 0));
    cm->eval();
    rm->eval();
    LossTerms sum;
    const int n = int(idx.size());
    for (int s = 0; s < n; s += opt.batch_size) {
      const int B = std::min(opt.batch_size, n - s);
      const Batch b = gather(*ds, idx.data() + s, B);
      const LossTerms t = (coarse_net ? coarse_forward(b) : refine_forward(b)).values();
      sum += t * (double(B) / n);
    }
    return sum;
  }

  double lr_for(const Schedule& s) const {
    if (opt.schedule == LrSchedule::Plateau) return s.lr;
    int passed = 0;
    for (int m : opt.lr_milestones) passed += m <= epoch;
    return opt.lr * std::pow(opt.lr_gamma, passed);
  }

  // ReduceLROnPlateau('min', threshold_mode 'rel', cooldown 0) and early stopping, after an
  // epoch's validation loss v.
  void update_schedule(Schedule& s, double v) const {
    if (opt.schedule == LrSchedule::Plateau) {
      if (v < s.plateau_best * (1 - opt.plateau_threshold)) {
        s.plateau_best = v;
        s.plateau_bad = 0;
      } else if (++s.plateau_bad > opt.plateau_patience) {
        s.lr *= opt.plateau_factor;
        s.plateau_bad = 0;
      }
    }
    if (opt.early_stop_patience > 0) {
      if (v < s.stop_best) {
        s.stop_best = v;
        s.stop_bad = 0;
      } else if (++s.stop_bad >= opt.early_stop_patience) {
        s.stopped = true;
      }
    }
  }

  bool coarse_active() const { return opt.train_coarse && !sc.stopped; }
  bool refine_active() const { return opt.train_refine && !sr.stopped; }

  static void set_lr(torch::optim::Adam& adam, double lr) {
    for (auto& g : adam.param_groups()) static_cast<torch::optim::AdamOptions&>(g.options()).lr(lr);
  }

  Json meta() const {
    Json h = Json::array();
    for (const EpochReport& e : history) h.push_back(epoch_json(e));
    return {{"format", kFormat}, {"signature", signature}, {"epoch", epoch}, {"steps", steps},
            {"coarse_schedule", sc.json()}, {"refine_schedule", sr.json()}, {"history", h}};
  }
};

Trainer::Trainer(const GraspDataset& dataset, const hand::HandModel& model, const TrainerOptions& o) {
  const std::string T = "Trainer: ";
  if (dataset.samples.empty() || dataset.objects.empty())
    throw InvalidInputError(T + "the dataset is empty (no grasps); build it with build_grasp_dataset");
  hand::validate(model);
  if (model.num_vertices() != dataset.num_vertices)
    throw InvalidInputError(T + "the dataset's hands have " + std::to_string(dataset.num_vertices) +
                            " vertices (hand model '" + dataset.hand_model + "'), the given hand model '" + model.name +
                            "' has " + std::to_string(model.num_vertices()) +
                            "; train with the model the dataset was built with");
  if (dataset.num_points < 1) throw InvalidInputError(T + "the dataset's objects have no points");
  for (std::size_t o2 = 0; o2 < dataset.objects.size(); ++o2) {
    const ObjectData& od = dataset.objects[o2];
    if (od.points.rows() != dataset.num_points || od.bps.size() != kBpsSize)
      throw InvalidInputError(T + "object " + std::to_string(o2) + " ('" + od.id + "') has " +
                              std::to_string(od.points.rows()) + " points and " + std::to_string(od.bps.size()) +
                              " BPS values, the dataset says " + std::to_string(dataset.num_points) + " and " +
                              std::to_string(kBpsSize));
  }
  const int S = model.num_shape();
  for (std::size_t i = 0; i < dataset.samples.size(); ++i) {
    const GraspSample& s = dataset.samples[i];
    const std::string where = T + "sample " + std::to_string(i) + " ('" + s.id + "')";
    if (s.object < 0 || std::size_t(s.object) >= dataset.objects.size())
      throw InvalidInputError(where + " names object " + std::to_string(s.object) + ", outside the dataset's " +
                              std::to_string(dataset.objects.size()));
    if (s.verts.rows() != dataset.num_vertices || s.h2o.size() != dataset.num_vertices ||
        s.surface_distance.size() != dataset.num_vertices)
      throw InvalidInputError(where + " has " + std::to_string(s.verts.rows()) + " vertices, " +
                              std::to_string(s.h2o.size()) + " h2o and " + std::to_string(s.surface_distance.size()) +
                              " surface distances; the hand model has " + std::to_string(dataset.num_vertices) +
                              " vertices (mismatched vertex counts)");
    if (s.o2h.size() != dataset.num_points)
      throw InvalidInputError(where + " has " + std::to_string(s.o2h.size()) + " o2h distances for objects of " +
                              std::to_string(dataset.num_points) + " points");
    if (s.shape.size() != S)
      throw InvalidInputError(where + " has " + std::to_string(s.shape.size()) + " shape coefficients, the hand model " +
                              std::to_string(S));
  }
  require(o.batch_size >= 2, T + "batch_size must be >= 2 (BatchNorm needs two samples in training)");
  require(o.kl_warmup_epochs >= 0, T + "kl_warmup_epochs must be >= 0 (0: off)");
  require(o.refine_from_coarse >= 0 && o.refine_from_coarse <= 1, T + "refine_from_coarse must be in [0, 1]");
  require(o.epochs >= 0, T + "epochs must be >= 0");
  require(std::isfinite(o.lr) && o.lr > 0, T + "lr must be > 0");
  require(std::isfinite(o.weight_decay) && o.weight_decay >= 0, T + "weight_decay must be >= 0");
  require(o.lr_gamma > 0 && std::isfinite(o.lr_gamma), T + "lr_gamma must be > 0");
  require(o.plateau_factor > 0 && o.plateau_factor < 1, T + "plateau_factor must be in (0, 1)");
  require(o.plateau_patience >= 0 && o.plateau_threshold >= 0, T + "plateau_patience and plateau_threshold must be >= 0");
  require(o.early_stop_patience >= 0, T + "early_stop_patience must be >= 0 (0: never)");
  require(o.refine_iterations >= 1, T + "refine_iterations must be >= 1");
  require(o.threads >= 1, T + "threads must be >= 1");
  require(o.checkpoint_every >= 1, T + "checkpoint_every must be >= 1 (epochs)");
  require(o.train_coarse || o.train_refine, T + "nothing to train: train_coarse and train_refine are both false");
  require(o.perturbation.transl_sigma_m >= 0 && o.perturbation.root_sigma_rad >= 0 && o.perturbation.finger_sigma_rad >= 0,
          T + "the perturbation's standard deviations must be >= 0");
  require(o.progress_interval_s >= 0, T + "progress_interval_s must be >= 0");
  require(o.augment_coarse_deg >= 0 && o.augment_refine_deg >= 0 && std::isfinite(o.augment_coarse_deg) &&
              std::isfinite(o.augment_refine_deg),
          T + "the augmentation's standard deviations must be >= 0 degrees (0: none)");
  if ((o.augment_coarse_deg > 0 || o.augment_refine_deg > 0) && dataset.basis.rows() != kBpsSize)
    throw InvalidInputError(T + "the augmentation recomputes the BPS, but the dataset holds no basis (build it with "
                            "build_grasp_dataset)");
  require(o.variant != Variant::IntGen || o.num_intents >= 1, T + "num_intents must be >= 1 for IntGen");
  const std::vector<int> train = dataset.split_indices(Split::Train), val = dataset.split_indices(Split::Val);
  if (int(train.size()) < o.batch_size)
    throw InvalidInputError(T + "the train split holds " + std::to_string(train.size()) + " grasps, fewer than batch_size " +
                            std::to_string(o.batch_size) + " (drop_last would leave no step); lower batch_size");
  if (val.empty() && (o.schedule == LrSchedule::Plateau || o.early_stop_patience > 0))
    throw InvalidInputError(T + "the plateau schedule and early stopping read the validation loss, but the val split "
                            "is empty; use LrSchedule::MultiStep and early_stop_patience = 0");
  if (o.variant == Variant::HoverGen && !(o.refine_loss.h2h > 0))
    throw InvalidInputError(T + "HoverGen trains RefineHandoverNet with its giver-distance term: set refine_loss.h2h > 0 "
                            "(RefineLossWeights::handover(), or start from TrainerOptions::hovergen())");
  if (o.variant != Variant::HoverGen && o.refine_loss.h2h != 0)
    throw InvalidInputError(T + "refine_loss.h2h is HoverGen's (the giver's hand); it must be 0 for " +
                            variant_name(o.variant));
  for (std::size_t i = 0; i < dataset.samples.size(); ++i) {
    const GraspSample& s = dataset.samples[i];
    if (o.variant == Variant::HoverGen && !s.has_giver)
      throw InvalidInputError(T + "HoverGen: sample " + std::to_string(i) + " ('" + s.id +
                              "') has no giver's hand (build the dataset with DatasetGrasp::giver for every grasp)");
    if (o.variant != Variant::HoverGen && s.has_giver)
      throw InvalidInputError(T + std::string(variant_name(o.variant)) + ": sample " + std::to_string(i) + " ('" + s.id +
                              "') has a giver's hand; that is HoverGen's input (train with Variant::HoverGen)");
    if (s.has_giver && (s.giver_verts.rows() != dataset.num_vertices || s.h2h.size() != dataset.num_vertices))
      throw InvalidInputError(T + "sample " + std::to_string(i) + " ('" + s.id + "'): the giver's hand has " +
                              std::to_string(s.giver_verts.rows()) + " vertices and " + std::to_string(s.h2h.size()) +
                              " h2h distances, the hand model " + std::to_string(dataset.num_vertices));
  }
  if (o.variant == Variant::IntGen)
    for (const std::vector<int>* idx : {&train, &val})
      for (int i : *idx) {
        const GraspSample& s = dataset.samples[std::size_t(i)];
        if (s.intent < 0 || s.intent >= o.num_intents)
          throw InvalidInputError(T + "IntGen: grasp '" + s.id + "' has intent " + std::to_string(s.intent) +
                                  ", outside 0.." + std::to_string(o.num_intents - 1) + " (num_intents " +
                                  std::to_string(o.num_intents) + ")");
      }
  detail::set_threads(o.threads);
  impl_ = std::make_unique<Impl>(dataset, model, o);
}

Trainer::~Trainer() = default;
Trainer::Trainer(Trainer&&) noexcept = default;
Trainer& Trainer::operator=(Trainer&&) noexcept = default;

std::string Trainer::signature() const { return impl_->signature.dump(); }

ModelInfo Trainer::model_info() const {
  const Impl& m = *impl_;
  const GraspDataset& d = *m.ds;
  ModelInfo info;
  info.variant = m.opt.variant;
  info.num_intents = m.opt.variant == Variant::IntGen ? m.opt.num_intents : 0;
  info.refine_iterations = m.opt.refine_iterations;
  info.hand_model = d.hand_model;
  info.hand_vertices = d.num_vertices;
  info.convention = d.convention;
  info.basis_fingerprint = d.basis_fingerprint;
  info.train_points = d.num_points;
  const SplitSummary tr = d.split_summary(Split::Train), va = d.split_summary(Split::Val);
  info.train_digest = tr.digest;
  info.val_digest = va.digest;
  info.train_grasps = tr.grasps;
  info.val_grasps = va.grasps;
  info.train_objects = tr.objects;
  info.val_objects = va.objects;
  info.epochs = m.epoch;
  info.steps = m.steps;
  info.seed = m.opt.seed;
  info.trainer_signature = m.signature.dump();
  if (!m.history.empty() && m.history.back().has_val) {
    info.has_val = true;
    info.coarse_val = m.history.back().coarse_val;
    info.refine_val = m.history.back().refine_val;
  }
  return info;
}

void Trainer::save_model(const std::string& dir, const ModelInfo& info) const {
  gen::save_model(dir, impl_->coarse, impl_->refine, info, impl_->ds->basis);
}

int Trainer::epochs_done() const { return impl_->epoch; }
const ContactWeights& Trainer::contact_weights() const { return impl_->contact; }
const CoarseNet& Trainer::coarse() const { return impl_->coarse; }
const RefineNet& Trainer::refine() const { return impl_->refine; }

LossTerms Trainer::evaluate_coarse(Split split) const {
  const std::vector<int> idx = impl_->ds->split_indices(split);
  if (idx.empty()) throw InvalidInputError(std::string("Trainer::evaluate_coarse: the ") + split_name(split) + " split is empty");
  if (impl_->opt.variant == Variant::IntGen)
    for (int i : idx) {
      const GraspSample& s = impl_->ds->samples[std::size_t(i)];
      if (s.intent < 0 || s.intent >= impl_->opt.num_intents)
        throw InvalidInputError("Trainer::evaluate_coarse (IntGen): grasp '" + s.id + "' has intent " +
                                std::to_string(s.intent) + ", outside 0.." + std::to_string(impl_->opt.num_intents - 1));
    }
  detail::set_threads(impl_->opt.threads);
  return impl_->evaluate(idx, true);
}

LossTerms Trainer::evaluate_refine(Split split) const {
  const std::vector<int> idx = impl_->ds->split_indices(split);
  if (idx.empty()) throw InvalidInputError(std::string("Trainer::evaluate_refine: the ") + split_name(split) + " split is empty");
  detail::set_threads(impl_->opt.threads);
  return impl_->evaluate(idx, false);
}

void Trainer::save_checkpoint(const std::string& path) const {
  const Impl& m = *impl_;
  torch::serialize::OutputArchive ar;
  write_string(ar, "checkpoint", m.meta().dump());
  torch::serialize::OutputArchive c, r, ac, arr;
  m.cm->save(c);
  m.rm->save(r);
  m.adam_c->save(ac);
  m.adam_r->save(arr);
  ar.write("coarse", c);
  ar.write("refine", r);
  ar.write("adam_coarse", ac);
  ar.write("adam_refine", arr);
  learn::torch_support::save_checkpoint_atomic(ar, path);
}

void Trainer::load_checkpoint(const std::string& path) {
  Impl& m = *impl_;
  if (!std::filesystem::exists(path)) throw IOError(path + ": no such checkpoint");
  torch::serialize::InputArchive ar;
  Json meta;
  try {
    ar.load_from(path);
    meta = Json::parse(read_string(ar, "checkpoint"));
  } catch (const std::exception& e) {
    throw IOError(path + ": not a readable generator training checkpoint (" + std::string(e.what()).substr(0, 200) + ")");
  }
  if (meta.value("format", "") != kFormat)
    throw IOError(path + ": unknown checkpoint format '" + meta.value("format", "") + "' (expected " + kFormat + ")");
  if (meta.at("signature") != m.signature) {
    std::string differs;
    for (const auto& [key, value] : m.signature.items())
      if (!meta.at("signature").contains(key) || meta.at("signature").at(key) != value) differs += (differs.empty() ? "" : ", ") + key;
    throw InvalidInputError(path + ": the checkpoint belongs to another run (it differs in: " + differs +
                            "); delete it or choose another checkpoint path");
  }
  try {
    torch::serialize::InputArchive c, r, ac, arr;
    ar.read("coarse", c);
    ar.read("refine", r);
    ar.read("adam_coarse", ac);
    ar.read("adam_refine", arr);
    m.cm->load(c);
    m.rm->load(r);
    m.adam_c->load(ac);
    m.adam_r->load(arr);
    m.epoch = meta.at("epoch");
    m.steps = meta.at("steps");
    m.sc.from_json(meta.at("coarse_schedule"));
    m.sr.from_json(meta.at("refine_schedule"));
    m.history.clear();
    for (const Json& e : meta.at("history")) m.history.push_back(epoch_from_json(e));
  } catch (const std::exception& e) {
    throw IOError(path + ": corrupt checkpoint (" + std::string(e.what()).substr(0, 200) + ")");
  }
  m.cm->eval();
  m.rm->eval();
}

TrainReport Trainer::train(const std::function<bool(const EpochReport&)>& on_epoch) {
  Impl& m = *impl_;
  const TrainerOptions& o = m.opt;
  const auto t0 = std::chrono::steady_clock::now();
  TrainReport report;
  if (!o.checkpoint_path.empty() && std::filesystem::exists(o.checkpoint_path)) {
    load_checkpoint(o.checkpoint_path);
    report.resumed_from_epoch = m.epoch;
  }
  detail::set_threads(o.threads);
  report.train_digest = m.ds->split_digest(Split::Train);
  report.val_digest = m.ds->split_digest(Split::Val);
  report.train_grasps = int(m.train_idx.size());
  report.val_grasps = int(m.val_idx.size());
  report.termination = "reached the requested number of epochs";
  const int steps_per_epoch = int(m.train_idx.size()) / o.batch_size;
  auto last_line = t0;
  bool printed_any = false;
  auto progress = [&](const std::string& line, bool force) {
    if (!o.on_progress) return;
    const auto now = std::chrono::steady_clock::now();
    if (!force && printed_any && std::chrono::duration<double>(now - last_line).count() < o.progress_interval_s) return;
    last_line = now;
    printed_any = true;
    o.on_progress(line);
  };
  auto checkpoint = [&] {
    if (!o.checkpoint_path.empty()) save_checkpoint(o.checkpoint_path);
  };
  if (m.epoch >= o.epochs) report.termination = "the run is already at epoch " + std::to_string(m.epoch);
  bool last_checkpointed = true;  // nothing new to save before the first epoch of this call
  while (m.epoch < o.epochs) {
    if (!m.coarse_active() && !m.refine_active()) {
      report.termination = "early stopping (no better validation loss for " + std::to_string(o.early_stop_patience) +
                           " epochs)";
      if (!last_checkpointed && m.epoch > 0) checkpoint();
      break;
    }
    const auto te = std::chrono::steady_clock::now();
    EpochReport er;
    er.coarse_lr = m.lr_for(m.sc);
    er.refine_lr = m.lr_for(m.sr);
    Impl::set_lr(*m.adam_c, er.coarse_lr);
    Impl::set_lr(*m.adam_r, er.refine_lr);
    const std::vector<int> order = shuffled(m.train_idx, stream_seed(o.seed, 3, std::uint64_t(m.epoch)));
    const bool do_coarse = m.coarse_active(), do_refine = m.refine_active();
    m.cm->train(do_coarse);
    m.rm->train(do_refine);
    std::string diverged;
    // One optimiser step of a network on its loss, added to the epoch's means; false (and
    // nothing updated) when the loss is not finite.
    auto update = [&](const LossTensorsOut& out, torch::optim::Adam& adam, LossTerms& mean, const char* network) {
      if (!std::isfinite(out.total.item<double>())) {
        diverged = network;
        return false;
      }
      adam.zero_grad();
      out.total.backward();
      adam.step();
      mean += out.values() * (1.0 / steps_per_epoch);
      return true;
    };
    for (int s = 0; s < steps_per_epoch; ++s) {
      const std::int64_t global = std::int64_t(m.epoch) * steps_per_epoch + s;
      torch::manual_seed(stream_seed(o.seed, 1, std::uint64_t(global)));
      const int* batch_idx = order.data() + std::size_t(s) * std::size_t(o.batch_size);
      const Batch plain = o.augment_coarse_deg > 0 && o.augment_refine_deg > 0 ? Batch{} : gather(*m.ds, batch_idx, o.batch_size);
      if (do_coarse) {
        const Batch b = o.augment_coarse_deg > 0
                            ? gather(*m.ds, batch_idx, o.batch_size,
                                     augment_rotations(stream_seed(o.seed, 4, std::uint64_t(global)), o.batch_size,
                                                       o.augment_coarse_deg))
                            : plain;
        const double kl_scale = o.kl_warmup_epochs > 0 ? std::min(1.0, double(m.epoch) / o.kl_warmup_epochs) : 1.0;
        if (!update(m.coarse_forward(b, kl_scale), *m.adam_c, er.coarse_train, "CoarseNet")) break;
      }
      if (do_refine) {
        const Batch b = o.augment_refine_deg > 0
                            ? gather(*m.ds, batch_idx, o.batch_size,
                                     augment_rotations(stream_seed(o.seed, 5, std::uint64_t(global)), o.batch_size,
                                                       o.augment_refine_deg),
                                     o.refine_from_coarse > 0)  // CoarseNet's starts read the BPS
                            : plain;
        if (!update(m.refine_forward(b), *m.adam_r, er.refine_train, "RefineNet")) break;
      }
      ++m.steps;
      ++er.steps;
      std::ostringstream line;
      line.precision(5);
      const double el = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
      line << "gen train: epoch " << m.epoch + 1 << "/" << o.epochs << ", step " << s + 1 << "/" << steps_per_epoch
           << ", " << el << " s";
      progress(line.str(), false);
    }
    if (!diverged.empty()) {
      // Nothing of this epoch is saved: the last checkpoint (if any) is the state to go back to.
      report.termination = "diverged: " + diverged + "'s loss is not finite in epoch " + std::to_string(m.epoch + 1) +
                           " (lower lr)";
      break;
    }
    if (!m.val_idx.empty()) {
      er.has_val = true;
      if (do_coarse) er.coarse_val = m.evaluate(m.val_idx, true);
      if (do_refine) er.refine_val = m.evaluate(m.val_idx, false);
      if (do_coarse) m.update_schedule(m.sc, er.coarse_val.total);
      if (do_refine) m.update_schedule(m.sr, er.refine_val.total);
    }
    m.cm->eval();
    m.rm->eval();
    ++m.epoch;
    er.epoch = m.epoch;
    er.seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - te).count();
    m.history.push_back(er);
    report.history.push_back(er);
    progress("gen train: " + er.summary(), m.epoch == o.epochs);
    last_checkpointed = m.epoch % o.checkpoint_every == 0 || m.epoch == o.epochs;
    if (last_checkpointed) checkpoint();
    if (on_epoch && !on_epoch(er)) {
      if (!last_checkpointed) checkpoint();
      report.termination = "stopped by the caller after epoch " + std::to_string(m.epoch);
      break;
    }
  }
  m.cm->eval();
  m.rm->eval();
  report.history = m.history;
  report.epochs_done = m.epoch;
  report.steps_done = m.steps;
  report.seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  return report;
}

}  // namespace oakink::gen
