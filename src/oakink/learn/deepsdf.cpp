#include "oakink/learn/torch_support.hpp"
#include "oakink/learn/deepsdf.hpp"

#include <ATen/Parallel.h>
#include <torch/optim/adam.h>
#include <torch/serialize/input-archive.h>
#include <torch/serialize/output-archive.h>
#include <torch/types.h>
#include <torch/utils.h>


#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <nlohmann/json.hpp>
#include <random>
#include <sstream>

#include "oakink/core/errors.hpp"
#include "oakink/core/progress.hpp"

namespace oakink::learn {
namespace {

using torch_support::read_string;
using torch_support::set_threads;
using torch_support::write_string;

constexpr const char* kFormat = "oakink.learn.deepsdf/1";

// FNV-1a, 64 bit: fingerprints of weights and sample sets.
struct Fnv {
  std::uint64_t h = 1469598103934665603ULL;
  void bytes(const void* data, std::size_t n) {
    const auto* p = static_cast<const unsigned char*>(data);
    for (std::size_t i = 0; i < n; ++i) h = (h ^ p[i]) * 1099511628211ULL;
  }
  void tensor(const torch::Tensor& t) {
    const torch::Tensor c = t.detach().contiguous().to(torch::kFloat32);
    bytes(c.data_ptr<float>(), std::size_t(c.numel()) * sizeof(float));
  }
  void string(const std::string& s) { bytes(s.data(), s.size()); }
  std::string hex() const {
    char buf[17];
    std::snprintf(buf, sizeof buf, "%016llx", static_cast<unsigned long long>(h));
    return buf;
  }
};

// Per-step random stream: a function of (seed, step) only, so a resumed run draws the same
// batches as an uninterrupted one.
std::mt19937_64 step_rng(std::uint64_t seed, std::uint64_t step) {
  std::seed_seq seq{std::uint32_t(seed), std::uint32_t(seed >> 32), std::uint32_t(step),
                    std::uint32_t(step >> 32), 0x0a1c1bU};
  return std::mt19937_64(seq);
}

torch::Tensor fill(std::vector<std::int64_t> shape, const std::function<float()>& draw) {
  torch::Tensor t = torch::empty(shape, torch::kFloat32);
  float* p = t.data_ptr<float>();
  for (std::int64_t i = 0; i < t.numel(); ++i) p[i] = draw();
  return t;
}

nlohmann::json options_json(const DecoderOptions& o) {
  return {{"depth", o.depth}, {"width", o.width}, {"code_size", o.code_size},
          {"latent_in", o.latent_in}, {"weight_norm", o.weight_norm}, {"dropout", o.dropout}};
}
DecoderOptions options_from_json(const nlohmann::json& j) {
  DecoderOptions o;
  o.depth = j.at("depth");
  o.width = j.at("width");
  o.code_size = j.at("code_size");
  o.latent_in = j.at("latent_in");
  o.weight_norm = j.at("weight_norm");
  o.dropout = j.at("dropout");
  return o;
}


}  // namespace

std::string TrainReport::summary() const {
  std::ostringstream s;
  s << "DeepSDF training: " << steps_done << " steps";
  if (resumed_from_step > 0) s << " (resumed at step " << resumed_from_step << ")";
  s << ", loss " << first_loss << " -> " << final_loss << " (clamped L1 " << final_l1 << "), "
    << seconds << " s; " << termination;
  return s.str();
}

struct DeepSdf::Impl {
  DecoderOptions opt;
  int latent_in = 0;  // resolved: 0 = none
  // Hidden layer l: v[l] (out x in), g[l] (out x 1, weight norm only), b[l] (out).
  std::vector<torch::Tensor> v, g, b;
  torch::Tensor w_out, b_out;
  torch::Tensor codes;  // #shapes x code_size
  std::vector<std::string> ids;
  Normalization norm;

  int in_dim(int l) const { return l == 0 ? opt.code_size + 3 : opt.width; }
  int out_dim(int l) const { return (latent_in > 0 && l + 1 == latent_in) ? opt.width - (opt.code_size + 3) : opt.width; }

  void init(std::uint64_t seed) {
    // PyTorch's nn.Linear default, U(-1/sqrt(in), 1/sqrt(in)), drawn from our own generator.
    std::mt19937_64 rng(seed ^ 0xdee95dfULL);
    auto layer = [&](int in, int out, torch::Tensor& W, torch::Tensor& B) {
      const float bound = float(1.0 / std::sqrt(double(in)));
      std::uniform_real_distribution<float> u(-bound, bound);
      W = fill({out, in}, [&] { return u(rng); });
      B = fill({out}, [&] { return u(rng); });
    };
    v.assign(opt.depth, {});
    g.assign(opt.depth, {});
    b.assign(opt.depth, {});
    for (int l = 0; l < opt.depth; ++l) {
      layer(in_dim(l), out_dim(l), v[l], b[l]);
      if (opt.weight_norm) g[l] = v[l].norm(2, 1, true).clone();
    }
    layer(opt.width, 1, w_out, b_out);
    for (torch::Tensor& t : params()) t.set_requires_grad(true);
  }

  std::vector<torch::Tensor> params() const {
    std::vector<torch::Tensor> p;
    for (int l = 0; l < opt.depth; ++l) {
      p.push_back(v[l]);
      if (opt.weight_norm) p.push_back(g[l]);
      p.push_back(b[l]);
    }
    p.push_back(w_out);
    p.push_back(b_out);
    return p;
  }
  std::vector<std::string> param_names() const {
    std::vector<std::string> n;
    for (int l = 0; l < opt.depth; ++l) {
      n.push_back("net.v" + std::to_string(l));
      if (opt.weight_norm) n.push_back("net.g" + std::to_string(l));
      n.push_back("net.b" + std::to_string(l));
    }
    n.push_back("net.w_out");
    n.push_back("net.b_out");
    return n;
  }

  // f([code, x]) for #B x (code_size + 3) inputs -> #B predictions (DeepSDF decoder: ReLU
  // layers, the input concatenated again before layer latent_in, tanh output).
  torch::Tensor forward(const torch::Tensor& input, bool training, bool frozen) const {
    auto P = [&](const torch::Tensor& t) { return frozen ? t.detach() : t; };
    torch::Tensor x = input;
    for (int l = 0; l < opt.depth; ++l) {
      if (latent_in > 0 && l == latent_in) x = torch::cat({x, input}, 1);
      torch::Tensor W = P(v[l]);
      if (opt.weight_norm) W = P(g[l]) * W / W.norm(2, 1, true);
      x = torch::relu(torch::addmm(P(b[l]), x, W.t()));
      if (training && opt.dropout > 0) x = torch::dropout(x, opt.dropout, true);
    }
    return torch::tanh(torch::addmm(P(b_out), x, P(w_out).t())).squeeze(1);
  }

  nlohmann::json meta() const {
    return {{"format", kFormat},
            {"decoder", options_json(opt)},
            {"normalization",
             {{"centre_m", {norm.centre_m.x(), norm.centre_m.y(), norm.centre_m.z()}},
              {"scale_per_m", norm.scale_per_m}}},
            {"ids", ids}};
  }

  void write_model(torch::serialize::OutputArchive& ar) const {
    torch::NoGradGuard no_grad;
    const std::vector<torch::Tensor> p = params();
    const std::vector<std::string> n = param_names();
    for (std::size_t i = 0; i < p.size(); ++i) ar.write(n[i], p[i].detach());
    ar.write("codes", codes.defined() ? codes.detach() : torch::zeros({0, opt.code_size}));
  }
  // Reads weights and codes written by write_model (options already set and init() done).
  void read_model(torch::serialize::InputArchive& ar) {
    torch::NoGradGuard no_grad;
    std::vector<torch::Tensor> p = params();
    const std::vector<std::string> n = param_names();
    for (std::size_t i = 0; i < p.size(); ++i) {
      torch::Tensor t;
      ar.read(n[i], t);
      if (t.sizes() != p[i].sizes())
        throw IOError("tensor " + n[i] + " has the wrong shape for the stored network options");
      p[i].copy_(t);
    }
    torch::Tensor c;
    ar.read("codes", c);
    if (c.dim() != 2 || c.size(1) != opt.code_size || c.size(0) != std::int64_t(ids.size()))
      throw IOError("the code table does not match the stored ids and code size");
    // In place when the table exists: the optimiser holds this very tensor.
    if (codes.defined() && codes.sizes() == c.sizes()) codes.copy_(c);
    else codes = c.clone().set_requires_grad(true);
  }
};

namespace {
void check_options(const DecoderOptions& o) {
  require(o.depth >= 2, "DeepSdf: depth must be >= 2 (got " + std::to_string(o.depth) + ")");
  require(o.width >= 1, "DeepSdf: width must be >= 1");
  require(o.code_size >= 1, "DeepSdf: code_size must be >= 1");
  require(o.dropout >= 0 && o.dropout < 1, "DeepSdf: dropout must be in [0, 1)");
  require(o.latent_in >= -1 && o.latent_in < o.depth,
          "DeepSdf: latent_in must be -1 (middle), 0 (none) or a hidden layer in [1, depth - 1]");
  const int li = o.latent_in < 0 ? o.depth / 2 : o.latent_in;
  require(li == 0 || o.width > o.code_size + 3,
          "DeepSdf: width (" + std::to_string(o.width) + ") must exceed code_size + 3 (" +
              std::to_string(o.code_size + 3) + ") for the latent-in skip connection");
}
}  // namespace

DeepSdf::DeepSdf(const DecoderOptions& options, std::uint64_t seed) : impl_(std::make_unique<Impl>()) {
  check_options(options);
  impl_->opt = options;
  impl_->latent_in = options.latent_in < 0 ? options.depth / 2 : options.latent_in;
  impl_->init(seed);
}
DeepSdf::~DeepSdf() = default;
DeepSdf::DeepSdf(DeepSdf&&) noexcept = default;
DeepSdf& DeepSdf::operator=(DeepSdf&&) noexcept = default;

const DecoderOptions& DeepSdf::options() const { return impl_->opt; }
const Normalization& DeepSdf::normalization() const { return impl_->norm; }
int DeepSdf::num_codes() const { return int(impl_->ids.size()); }
const std::string& DeepSdf::code_id(int i) const {
  require(i >= 0 && i < num_codes(), "DeepSdf::code_id: index out of range");
  return impl_->ids[std::size_t(i)];
}
int DeepSdf::find_code(const std::string& id) const {
  auto it = std::find(impl_->ids.begin(), impl_->ids.end(), id);
  return it == impl_->ids.end() ? -1 : int(it - impl_->ids.begin());
}
std::vector<float> DeepSdf::code(int i) const {
  require(i >= 0 && i < num_codes(), "DeepSdf::code: index " + std::to_string(i) + " out of range [0, " +
                                         std::to_string(num_codes()) + ")");
  torch::Tensor c = impl_->codes[i].detach().contiguous();
  return std::vector<float>(c.data_ptr<float>(), c.data_ptr<float>() + c.numel());
}
std::int64_t DeepSdf::num_parameters() const {
  std::int64_t n = 0;
  for (const torch::Tensor& t : impl_->params()) n += t.numel();
  return n;
}
std::string DeepSdf::fingerprint() const {
  Fnv f;
  f.string(impl_->meta().dump());
  for (const torch::Tensor& t : impl_->params()) f.tensor(t);
  if (impl_->codes.defined()) f.tensor(impl_->codes);
  return f.hex();
}

TrainReport DeepSdf::train(const std::vector<SdfSamples>& shapes, const Normalization& normalization,
                           const TrainOptions& o) {
  require(!shapes.empty(), "DeepSdf::train: no shapes given");
  require(o.steps >= 1, "DeepSdf::train: steps must be >= 1");
  require(o.shapes_per_batch >= 1 && o.samples_per_shape >= 1,
          "DeepSdf::train: shapes_per_batch and samples_per_shape must be >= 1");
  require(o.clamp > 0 && o.decoder_lr > 0 && o.code_lr > 0 && o.lr_decay > 0 && o.lr_decay_every >= 0,
          "DeepSdf::train: clamp, learning rates and lr_decay must be > 0, lr_decay_every >= 0");
  require(o.code_regularization >= 0, "DeepSdf::train: code_regularization must be >= 0");
  require(o.threads >= 1, "DeepSdf::train: threads must be >= 1");
  require(o.checkpoint_every >= 1, "DeepSdf::train: checkpoint_every must be >= 1");
  require(normalization.scale_per_m > 0 && std::isfinite(normalization.scale_per_m),
          "DeepSdf::train: the normalization scale must be positive and finite");
  Fnv data;
  for (std::size_t s = 0; s < shapes.size(); ++s) {
    const SdfSamples& sh = shapes[s];
    const std::string name = "shape " + std::to_string(s) + (sh.id.empty() ? "" : " (" + sh.id + ")");
    require(sh.size() >= 1, "DeepSdf::train: " + name + " has no samples");
    require(sh.points.size() == 3 * sh.sdf.size(), "DeepSdf::train: " + name + " has " +
                                                      std::to_string(sh.points.size()) + " coordinates for " +
                                                      std::to_string(sh.sdf.size()) + " distances");
    for (float x : sh.points) require(std::isfinite(x), "DeepSdf::train: " + name + " has a non-finite point");
    for (float x : sh.sdf) require(std::isfinite(x), "DeepSdf::train: " + name + " has a non-finite distance");
    data.string(sh.id);
    data.bytes(sh.points.data(), sh.points.size() * sizeof(float));
    data.bytes(sh.sdf.data(), sh.sdf.size() * sizeof(float));
  }
  set_threads(o.threads);
  const auto t0 = std::chrono::steady_clock::now();
  Impl& m = *impl_;
  const int n = int(shapes.size());
  const int c = m.opt.code_size;

  m.norm = normalization;
  m.ids.clear();
  for (int s = 0; s < n; ++s) m.ids.push_back(shapes[s].id.empty() ? "shape-" + std::to_string(s) : shapes[s].id);
  {
    const double std_dev = o.code_init_std > 0 ? o.code_init_std : 1.0 / std::sqrt(double(c));
    std::mt19937_64 rng(o.seed ^ 0xc0de5ULL);
    std::normal_distribution<float> nd(0.f, float(std_dev));
    m.codes = fill({n, c}, [&] { return nd(rng); }).set_requires_grad(true);
  }
  // What must match for a checkpoint to belong to this run.
  const nlohmann::json signature = {
      {"decoder", options_json(m.opt)},      {"data", data.hex()},
      {"shapes", n},                         {"seed", o.seed},
      {"shapes_per_batch", o.shapes_per_batch}, {"samples_per_shape", o.samples_per_shape},
      {"clamp", o.clamp},                    {"decoder_lr", o.decoder_lr},
      {"code_lr", o.code_lr},                {"lr_decay", o.lr_decay},
      {"lr_decay_every", o.lr_decay_every},  {"code_regularization", o.code_regularization},
      {"scale_per_m", normalization.scale_per_m}};

  std::vector<torch::optim::OptimizerParamGroup> groups;
  groups.emplace_back(m.params(), std::make_unique<torch::optim::AdamOptions>(o.decoder_lr));
  groups.emplace_back(std::vector<torch::Tensor>{m.codes}, std::make_unique<torch::optim::AdamOptions>(o.code_lr));
  torch::optim::Adam adam(std::move(groups), torch::optim::AdamOptions(o.decoder_lr));

  TrainReport report;
  int start = 0;
  namespace fs = std::filesystem;
  if (!o.checkpoint_path.empty() && fs::exists(o.checkpoint_path)) {
    torch::serialize::InputArchive ar;
    nlohmann::json meta;
    try {
      ar.load_from(o.checkpoint_path);
      meta = nlohmann::json::parse(read_string(ar, "checkpoint"));
    } catch (const std::exception& e) {
      throw IOError(o.checkpoint_path + ": not a readable DeepSDF checkpoint (" + std::string(e.what()).substr(0, 200) + ")");
    }
    if (meta.value("format", "") != kFormat || meta.at("signature") != signature)
      throw InvalidInputError(o.checkpoint_path + ": the checkpoint belongs to another run (different shapes, "
                              "network or training options); delete it or choose another checkpoint path");
    try {
      m.read_model(ar);
      torch::serialize::InputArchive opt_ar;
      ar.read("optimizer", opt_ar);
      adam.load(opt_ar);
    } catch (const IOError& e) {
      throw IOError(o.checkpoint_path + ": " + e.what());
    } catch (const std::exception& e) {
      throw IOError(o.checkpoint_path + ": corrupt checkpoint (" + std::string(e.what()).substr(0, 200) + ")");
    }
    start = meta.at("step");
    report.resumed_from_step = start;
  }
  auto checkpoint = [&](int step) {
    if (o.checkpoint_path.empty()) return;
    torch::serialize::OutputArchive ar;
    nlohmann::json meta = m.meta();
    meta["signature"] = signature;
    meta["step"] = step;
    write_string(ar, "checkpoint", meta.dump());
    m.write_model(ar);
    torch::serialize::OutputArchive opt_ar;
    adam.save(opt_ar);
    ar.write("optimizer", opt_ar);
    torch_support::save_checkpoint_atomic(ar, o.checkpoint_path);
  };

  report.steps_done = start;
  report.termination = "reached the requested number of steps";
  if (start >= o.steps) {
    report.termination = "the checkpoint is already at step " + std::to_string(start);
    return report;
  }
  Progress bar("deepsdf", std::size_t(o.steps - start), o.progress);
  const int per_batch = std::min(o.shapes_per_batch, n);
  const int B = per_batch * o.samples_per_shape;
  std::vector<int> order(std::size_t(n), 0);
  std::vector<std::int64_t> row_shape(static_cast<std::size_t>(B));
  torch::Tensor xyz = torch::empty({B, 3}, torch::kFloat32);
  torch::Tensor gt = torch::empty({B}, torch::kFloat32);
  for (int step = start; step < o.steps; ++step) {
    const double factor = o.lr_decay_every > 0 ? std::pow(o.lr_decay, step / o.lr_decay_every) : 1.0;
    static_cast<torch::optim::AdamOptions&>(adam.param_groups()[0].options()).lr(o.decoder_lr * factor);
    static_cast<torch::optim::AdamOptions&>(adam.param_groups()[1].options()).lr(o.code_lr * factor);

    std::mt19937_64 rng = step_rng(o.seed, std::uint64_t(step));
    for (int s = 0; s < n; ++s) order[std::size_t(s)] = s;
    if (per_batch < n) std::shuffle(order.begin(), order.end(), rng);
    float* px = xyz.data_ptr<float>();
    float* pg = gt.data_ptr<float>();
    for (int k = 0; k < per_batch; ++k) {
      const SdfSamples& sh = shapes[std::size_t(order[std::size_t(k)])];
      std::uniform_int_distribution<int> pick(0, sh.size() - 1);
      for (int j = 0; j < o.samples_per_shape; ++j) {
        const std::size_t row = std::size_t(k) * std::size_t(o.samples_per_shape) + std::size_t(j);
        const int i = pick(rng);
        row_shape[row] = order[std::size_t(k)];
        std::copy_n(&sh.points[std::size_t(i) * 3], 3, px + row * 3);
        pg[row] = sh.sdf[std::size_t(i)];
      }
    }
    if (m.opt.dropout > 0) torch::manual_seed(o.seed * 1000003ULL + std::uint64_t(step));
    const torch::Tensor rows = torch::from_blob(row_shape.data(), {B}, torch::kInt64);
    const torch::Tensor z = m.codes.index_select(0, rows);
    const torch::Tensor pred = m.forward(torch::cat({z, xyz}, 1), true, false);
    const torch::Tensor l1 = (pred.clamp(-o.clamp, o.clamp) - gt.clamp(-o.clamp, o.clamp)).abs().mean();
    torch::Tensor loss = l1;
    if (o.code_regularization > 0)
      loss = loss + o.code_regularization * std::min(1.0, step / 100.0) * z.norm(2, 1).mean();
    adam.zero_grad();
    loss.backward();
    adam.step();

    const double loss_v = loss.item<double>();
    if (step == start) report.first_loss = loss_v;
    report.final_loss = loss_v;
    report.final_l1 = l1.item<double>();
    report.steps_done = step + 1;
    char status[64];
    std::snprintf(status, sizeof status, "loss %.5f", loss_v);
    bar.advance(1, status);
    if ((step + 1) % o.checkpoint_every == 0 || step + 1 == o.steps) checkpoint(step + 1);
    if (o.on_step && !o.on_step(step + 1, loss_v)) {
      report.termination = "stopped by the caller at step " + std::to_string(step + 1);
      break;
    }
  }
  bar.finish();
  report.seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  return report;
}

std::vector<float> DeepSdf::fit_code(const SdfSamples& shape, const FitOptions& o, FitReport* report) const {
  require(shape.size() >= 1, "DeepSdf::fit_code: the shape has no samples");
  require(shape.points.size() == 3 * shape.sdf.size(), "DeepSdf::fit_code: points and distances differ in count");
  require(o.iterations >= 1 && o.samples_per_iteration >= 1 && o.lr > 0 && o.clamp > 0 && o.threads >= 1 &&
              o.code_init_std >= 0 && o.code_regularization >= 0,
          "DeepSdf::fit_code: iterations, samples_per_iteration, lr, clamp and threads must be positive");
  for (float x : shape.points) require(std::isfinite(x), "DeepSdf::fit_code: non-finite point");
  for (float x : shape.sdf) require(std::isfinite(x), "DeepSdf::fit_code: non-finite distance");
  set_threads(o.threads);
  const auto t0 = std::chrono::steady_clock::now();
  const int c = impl_->opt.code_size;
  std::mt19937_64 rng(o.seed ^ 0xf17c0deULL);
  std::normal_distribution<float> nd(0.f, float(o.code_init_std));
  torch::Tensor code = fill({1, c}, [&] { return nd(rng); }).set_requires_grad(true);
  torch::optim::Adam adam(std::vector<torch::Tensor>{code}, torch::optim::AdamOptions(o.lr));
  const int B = std::min(o.samples_per_iteration, shape.size());
  torch::Tensor xyz = torch::empty({B, 3}, torch::kFloat32);
  torch::Tensor gt = torch::empty({B}, torch::kFloat32);
  std::uniform_int_distribution<int> pick(0, shape.size() - 1);
  FitReport r;
  for (int it = 0; it < o.iterations; ++it) {
    if (it == o.iterations / 2 && it > 0)
      static_cast<torch::optim::AdamOptions&>(adam.param_groups()[0].options()).lr(o.lr / 10);
    float* px = xyz.data_ptr<float>();
    float* pg = gt.data_ptr<float>();
    for (int j = 0; j < B; ++j) {
      const int i = B == shape.size() ? j : pick(rng);
      std::copy_n(&shape.points[std::size_t(i) * 3], 3, px + std::size_t(j) * 3);
      pg[j] = shape.sdf[std::size_t(i)];
    }
    const torch::Tensor pred = impl_->forward(torch::cat({code.expand({B, c}), xyz}, 1), false, true);
    const torch::Tensor l1 = (pred.clamp(-o.clamp, o.clamp) - gt.clamp(-o.clamp, o.clamp)).abs().mean();
    const torch::Tensor loss = l1 + o.code_regularization * code.pow(2).mean();
    adam.zero_grad();
    loss.backward();
    adam.step();
    const double v = l1.item<double>();
    if (it == 0) r.first_loss = v;
    r.final_loss = v;
    r.iterations = it + 1;
  }
  r.seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  if (report) *report = r;
  torch::Tensor out = code.detach().contiguous();
  return std::vector<float>(out.data_ptr<float>(), out.data_ptr<float>() + c);
}

std::vector<float> DeepSdf::decode(const std::vector<float>& code, const std::vector<float>& points,
                                   int threads) const {
  const int c = impl_->opt.code_size;
  require(int(code.size()) == c, "DeepSdf::decode: the code has " + std::to_string(code.size()) +
                                     " values, the model expects " + std::to_string(c));
  require(points.size() % 3 == 0, "DeepSdf::decode: points must hold x y z triples");
  if (threads > 0) set_threads(threads);
  torch::NoGradGuard no_grad;
  const std::int64_t P = std::int64_t(points.size() / 3);
  std::vector<float> out(static_cast<std::size_t>(P));
  const torch::Tensor z = torch::from_blob(const_cast<float*>(code.data()), {1, c}, torch::kFloat32);
  // Points per forward pass: 4,096 x 128 activations (2 MB) stay in cache; 32,768 ran 2.8x
  // slower on one thread (bench_learn --benchmark_filter=Decode).
  constexpr std::int64_t kBatch = 4096;
  for (std::int64_t s = 0; s < P; s += kBatch) {
    const std::int64_t nb = std::min(kBatch, P - s);
    const torch::Tensor x = torch::from_blob(const_cast<float*>(points.data() + s * 3), {nb, 3}, torch::kFloat32);
    const torch::Tensor y = impl_->forward(torch::cat({z.expand({nb, c}), x}, 1), false, true).contiguous();
    std::copy_n(y.data_ptr<float>(), nb, out.data() + s);
  }
  return out;
}

void DeepSdf::save(const std::string& path) const {
  torch::serialize::OutputArchive ar;
  write_string(ar, "model", impl_->meta().dump());
  impl_->write_model(ar);
  try {
    ar.save_to(path);
  } catch (const std::exception& e) {
    throw IOError(path + ": cannot write the model (" + std::string(e.what()).substr(0, 200) + ")");
  }
}

DeepSdf DeepSdf::load(const std::string& path) {
  if (!std::filesystem::exists(path)) throw IOError(path + ": no such model file");
  torch::serialize::InputArchive ar;
  nlohmann::json meta;
  try {
    ar.load_from(path);
    meta = nlohmann::json::parse(read_string(ar, "model"));
  } catch (const std::exception& e) {
    throw IOError(path + ": not a DeepSDF model file (" + std::string(e.what()).substr(0, 200) + ")");
  }
  if (meta.value("format", "") != kFormat)
    throw IOError(path + ": unknown model format '" + meta.value("format", "") + "' (expected " + kFormat + ")");
  try {
    DeepSdf model(options_from_json(meta.at("decoder")));
    const auto& nj = meta.at("normalization");
    model.impl_->norm.centre_m = geom::Vec3(nj.at("centre_m")[0], nj.at("centre_m")[1], nj.at("centre_m")[2]);
    model.impl_->norm.scale_per_m = nj.at("scale_per_m");
    model.impl_->ids = meta.at("ids").get<std::vector<std::string>>();
    model.impl_->read_model(ar);
    return model;
  } catch (const IOError& e) {
    throw IOError(path + ": " + e.what());
  } catch (const std::exception& e) {
    throw IOError(path + ": corrupt model file (" + std::string(e.what()).substr(0, 200) + ")");
  }
}

}  // namespace oakink::learn
