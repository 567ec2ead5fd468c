#include "oakink/gen/networks.hpp"

#include <chrono>
#include <set>
#include <sstream>

#include "oakink/core/errors.hpp"
#include "oakink/gen/torch_internal.hpp"

namespace oakink::gen {
namespace detail {

torch::Tensor to_tensor(const RowMatXd& m) {
  torch::Tensor t = torch::empty({m.rows(), m.cols()}, torch::kFloat32);
  float* p = t.data_ptr<float>();
  for (Eigen::Index i = 0; i < m.size(); ++i) p[i] = float(m.data()[i]);
  return t;
}

RowMatXd to_matrix(const torch::Tensor& t) {
  const torch::Tensor c = t.detach().contiguous().to(torch::kFloat32);
  RowMatXd m(c.size(0), c.numel() / std::max<std::int64_t>(1, c.size(0)));
  const float* p = c.data_ptr<float>();
  for (Eigen::Index i = 0; i < m.size(); ++i) m.data()[i] = p[i];
  return m;
}

ResBlockImpl::ResBlockImpl(std::int64_t fin, std::int64_t fout) {
  // Every GrabNet block has Fin != Fout, so the shortcut is always LReLU(fc3 x).
  if (fin == fout) throw InvalidInputError("ResBlock: Fin == Fout has no fc3 shortcut in GrabNet");
  fc1 = register_module("fc1", torch::nn::Linear(fin, kResHidden));
  bn1 = register_module("bn1", torch::nn::BatchNorm1d(kResHidden));
  fc2 = register_module("fc2", torch::nn::Linear(kResHidden, fout));
  bn2 = register_module("bn2", torch::nn::BatchNorm1d(fout));
  fc3 = register_module("fc3", torch::nn::Linear(fin, fout));
}

torch::Tensor ResBlockImpl::forward(const torch::Tensor& x) {
  const torch::Tensor shortcut = lrelu(fc3(x));
  const torch::Tensor y = bn2(fc2(lrelu(bn1(fc1(x)))));
  return lrelu(shortcut + y);
}

CoarseModule::CoarseModule(Variant v, int num_intents) : variant(v) {
  const std::int64_t enc_in = kBps + kPoseIn + condition_size(v), dec_in = kLatentSize + kBps + condition_size(v);
  enc_bn0 = register_module("enc_bn0", torch::nn::BatchNorm1d(kBps));  // built, never used (GN L77)
  enc_bn1 = register_module("enc_bn1", torch::nn::BatchNorm1d(enc_in));
  enc_rb1 = register_module("enc_rb1", ResBlock(enc_in, kHidden));
  enc_rb2 = register_module("enc_rb2", ResBlock(kHidden + enc_in, kHidden));
  enc_mu = register_module("enc_mu", torch::nn::Linear(kHidden, kLatentSize));
  enc_var = register_module("enc_var", torch::nn::Linear(kHidden, kLatentSize));
  dec_bn1 = register_module("dec_bn1", torch::nn::BatchNorm1d(kBps));
  dec_rb1 = register_module("dec_rb1", ResBlock(dec_in, kHidden));
  dec_rb2 = register_module("dec_rb2", ResBlock(kHidden + dec_in, kHidden));
  dec_pose = register_module("dec_pose", torch::nn::Linear(kHidden, kPose6dSize));
  dec_trans = register_module("dec_trans", torch::nn::Linear(kHidden, 3));
  if (v == Variant::IntGen) {
    intent_embed = register_module("intent_embed", torch::nn::Embedding(num_intents, kLatentSize));
    torch::NoGradGuard no_grad;
    torch::nn::init::uniform_(intent_embed->weight, 0, 1);  // OGG coarse_intent_net.py#L47
  }
}

std::pair<torch::Tensor, torch::Tensor> CoarseModule::encode(const torch::Tensor& bps, const torch::Tensor& rot,
                                                             const torch::Tensor& transl, const torch::Tensor& cond) {
  const torch::Tensor X = variant == Variant::IntGen     ? torch::cat({cond, bps, rot, transl}, 1)
                          : variant == Variant::HoverGen ? torch::cat({bps, rot, transl, cond}, 1)
                                                         : torch::cat({bps, rot, transl}, 1);
  const torch::Tensor X0 = enc_bn1(X);
  torch::Tensor h = enc_rb1(X0);
  h = enc_rb2(torch::cat({X0, h}, 1));
  return {enc_mu(h), torch::softplus(enc_var(h))};
}

std::pair<torch::Tensor, torch::Tensor> CoarseModule::decode(const torch::Tensor& z, const torch::Tensor& bps,
                                                             const torch::Tensor& cond) {
  const torch::Tensor o = dec_bn1(bps);
  const torch::Tensor X0 = variant == Variant::IntGen     ? torch::cat({z, cond, o}, 1)
                           : variant == Variant::HoverGen ? torch::cat({z, o, cond}, 1)
                                                          : torch::cat({z, o}, 1);
  torch::Tensor h = dec_rb1(X0);
  h = dec_rb2(torch::cat({X0, h}, 1));
  return {dec_pose(h), dec_trans(h)};
}

RefineModule::RefineModule(Variant v, int V) : variant(v), hand_vertices(V) {
  const std::int64_t in = std::int64_t(V) * (v == Variant::HoverGen ? 2 : 1) + kPose6dSize + 3;
  bn1 = register_module("bn1", torch::nn::BatchNorm1d(V));
  rb1 = register_module("rb1", ResBlock(in, kHidden));
  rb2 = register_module("rb2", ResBlock(in + kHidden, kHidden));
  rb3 = register_module("rb3", ResBlock(in + kHidden, kHidden));
  out_p = register_module("out_p", torch::nn::Linear(kHidden, kPose6dSize));
  out_t = register_module("out_t", torch::nn::Linear(kHidden, 3));
}

std::pair<torch::Tensor, torch::Tensor> RefineModule::iterate(const torch::Tensor& h2o, const torch::Tensor& h2h,
                                                              const torch::Tensor& pose, const torch::Tensor& transl) {
  const torch::Tensor X0 = variant == Variant::HoverGen ? torch::cat({bn1(h2o), h2h, pose, transl}, 1)
                                                        : torch::cat({bn1(h2o), pose, transl}, 1);
  const bool train = is_training();
  torch::Tensor X = torch::dropout(rb1(X0), kDropout, train);
  X = torch::dropout(rb2(torch::cat({X, X0}, 1)), kDropout, train);
  X = torch::dropout(rb3(torch::cat({X, X0}, 1)), kDropout, train);
  return {pose + out_p(X), transl + out_t(X)};
}

std::vector<std::pair<std::string, torch::Tensor>> named_state(const torch::nn::Module& m) {
  std::vector<std::pair<std::string, torch::Tensor>> out;
  for (const auto& p : m.named_parameters()) out.emplace_back(p.key(), p.value());
  for (const auto& b : m.named_buffers()) out.emplace_back(b.key(), b.value());
  return out;
}

}  // namespace detail

namespace {

using namespace detail;

void require_shape(const RowMatXd& m, Eigen::Index rows, Eigen::Index cols, const std::string& what) {
  if (m.rows() != rows || m.cols() != cols)
    throw InvalidInputError(what + ": expected " + std::to_string(rows) + " x " + std::to_string(cols) + ", got " +
                            std::to_string(m.rows()) + " x " + std::to_string(m.cols()));
}

std::int64_t count_parameters(const torch::nn::Module& m, const std::string& prefix = "") {
  std::int64_t n = 0;
  for (const auto& p : m.named_parameters())
    if (prefix.empty() || p.key().rfind(prefix, 0) == 0) n += p.value().numel();
  return n;
}

std::string shape_str(const torch::Tensor& t) {
  std::ostringstream s;
  s << "[";
  for (std::int64_t d = 0; d < t.dim(); ++d) s << (d ? ", " : "") << t.size(d);
  s << "]";
  return s.str();
}

StateDict state_of(const torch::nn::Module& m) {
  StateDict out;
  for (const auto& [name, t] : named_state(m)) {
    const torch::Tensor c = t.detach().contiguous().to(torch::kFloat64);
    StateTensor st;
    st.dtype = t.scalar_type() == torch::kFloat32 ? "float32" : t.scalar_type() == torch::kLong ? "int64" : "other";
    st.shape.assign(t.sizes().begin(), t.sizes().end());
    st.values.assign(c.data_ptr<double>(), c.data_ptr<double>() + c.numel());
    out.emplace(name, std::move(st));
  }
  return out;
}

std::string join_some(const std::vector<std::string>& items) {
  constexpr std::size_t kShown = 12;
  std::string s;
  for (std::size_t i = 0; i < items.size() && i < kShown; ++i) s += (i ? ", " : "") + items[i];
  if (items.size() > kShown) s += ", ... (" + std::to_string(items.size() - kShown) + " more)";
  return s;
}

// Copies a state dict into a module; all problems are reported in one IOError.
void load_into(torch::nn::Module& m, const StateDict& dict, const std::string& source, const std::string& network,
               const std::string& ignored_prefix) {
  std::vector<std::string> missing, unexpected, wrong;
  const auto state = named_state(m);
  std::set<std::string> known;
  for (const auto& [name, t] : state) {
    known.insert(name);
    const auto it = dict.find(name);
    if (it == dict.end()) {
      missing.push_back(name);
      continue;
    }
    const std::vector<std::int64_t> want(t.sizes().begin(), t.sizes().end());
    if (it->second.shape != want) wrong.push_back(name + " (file " + it->second.shape_str() + ", network " + shape_str(t) + ")");
  }
  for (const auto& [name, t] : dict)
    if (!known.count(name) && (ignored_prefix.empty() || name.rfind(ignored_prefix, 0) != 0)) unexpected.push_back(name);
  if (!missing.empty() || !unexpected.empty() || !wrong.empty()) {
    std::string msg = source + ": the state dict does not fit " + network + ":";
    if (!missing.empty()) msg += " missing keys: " + join_some(missing) + ";";
    if (!unexpected.empty()) msg += " unexpected keys: " + join_some(unexpected) + ";";
    if (!wrong.empty()) msg += " wrong shapes: " + join_some(wrong) + ";";
    msg.back() = '.';
    throw IOError(msg + " (a checkpoint of another variant or network?)");
  }
  torch::NoGradGuard no_grad;
  for (const auto& [name, t] : state) {
    const StateTensor& src = dict.at(name);
    torch::Tensor values = torch::from_blob(const_cast<double*>(src.values.data()), {std::int64_t(src.values.size())},
                                            torch::kFloat64);
    t.copy_(values.to(t.scalar_type()).reshape(t.sizes()));
  }
}

torch::Tensor condition_tensor(const CoarseModule& m, const Condition& c, Eigen::Index batch, int num_intents) {
  if (m.variant == Variant::IntGen) {
    if (Eigen::Index(c.intent.size()) != batch)
      throw InvalidInputError("CoarseNet (IntGen): " + std::to_string(batch) + " samples need as many intents, got " +
                              std::to_string(c.intent.size()));
    std::vector<std::int64_t> idx;
    for (int i : c.intent) {
      if (i < 0 || i >= num_intents)
        throw InvalidInputError("CoarseNet (IntGen): intent " + std::to_string(i) + " outside 0.." + std::to_string(num_intents - 1));
      idx.push_back(i);
    }
    // one-hot @ weight (OGG) picks a row exactly
    return m.intent_embed->weight.index_select(0, torch::tensor(idx, torch::kLong));
  }
  if (m.variant == Variant::HoverGen) {
    require_shape(c.giver_rotation, batch, 9, "CoarseNet (HoverGen): giver_rotation");
    require_shape(c.giver_transl, batch, 3, "CoarseNet (HoverGen): giver_transl");
    return torch::cat({to_tensor(c.giver_rotation), to_tensor(c.giver_transl)}, 1);
  }
  return {};
}

}  // namespace

const char* variant_name(Variant v) {
  switch (v) {
    case Variant::GraspGen: return "GraspGen";
    case Variant::IntGen: return "IntGen";
    case Variant::HoverGen: return "HoverGen";
  }
  return "?";
}

std::vector<HandParams> decode_poses(const RawPose& raw) {
  require(raw.pose6d.cols() == kPose6dSize && raw.transl.cols() == 3 && raw.pose6d.rows() == raw.transl.rows(),
          "decode_poses: expected B x 96 poses and B x 3 translations");
  std::vector<HandParams> out;
  out.reserve(std::size_t(raw.pose6d.rows()));
  for (Eigen::Index b = 0; b < raw.pose6d.rows(); ++b)
    out.push_back(decode_pose(raw.pose6d.row(b).transpose(), raw.transl.row(b).transpose()));
  return out;
}

// ---------------------------------------------------------------------------------------- CoarseNet

struct CoarseNet::Impl {
  CoarseNetConfig config;
  std::shared_ptr<CoarseModule> net;
};

CoarseNet::CoarseNet(const CoarseNetConfig& config, std::uint64_t seed) : impl_(std::make_unique<Impl>()) {
  require(config.threads >= 1, "CoarseNet: threads must be >= 1");
  require(config.variant != Variant::IntGen || config.num_intents >= 1, "CoarseNet (IntGen): num_intents must be >= 1");
  impl_->config = config;
  torch::manual_seed(seed);
  impl_->net = std::make_shared<CoarseModule>(config.variant, config.num_intents);
  impl_->net->eval();
}
CoarseNet::~CoarseNet() = default;
CoarseNet::CoarseNet(CoarseNet&&) noexcept = default;
CoarseNet& CoarseNet::operator=(CoarseNet&&) noexcept = default;

CoarseNet CoarseNet::load(const std::string& path, const CoarseNetConfig& config) {
  CoarseNet net(config);
  net.load_state_dict(read_state_dict(path), path);
  return net;
}

void CoarseNet::load_state_dict(const StateDict& dict, const std::string& source) {
  load_into(*impl_->net, dict, source, std::string("CoarseNet (") + variant_name(impl_->config.variant) + ")", "");
}

Posterior CoarseNet::encode(const RowMatXd& bps, const RowMatXd& rotation, const RowMatXd& transl,
                            const Condition& condition) const {
  const Eigen::Index B = bps.rows();
  require_shape(bps, B, kBps, "CoarseNet::encode: bps");
  require_shape(rotation, B, 9, "CoarseNet::encode: rotation");
  require_shape(transl, B, 3, "CoarseNet::encode: transl");
  set_threads(impl_->config.threads);
  torch::NoGradGuard no_grad;
  const torch::Tensor cond = condition_tensor(*impl_->net, condition, B, impl_->config.num_intents);
  const auto [mu, std] = impl_->net->encode(to_tensor(bps), to_tensor(rotation), to_tensor(transl), cond);
  return {to_matrix(mu), to_matrix(std)};
}

RawPose CoarseNet::decode(const RowMatXd& z, const RowMatXd& bps, const Condition& condition) const {
  const Eigen::Index B = z.rows();
  require_shape(z, B, kLatentSize, "CoarseNet::decode: z");
  require_shape(bps, B, kBps, "CoarseNet::decode: bps");
  set_threads(impl_->config.threads);
  torch::NoGradGuard no_grad;
  const torch::Tensor cond = condition_tensor(*impl_->net, condition, B, impl_->config.num_intents);
  const auto [pose, trans] = impl_->net->decode(to_tensor(z), to_tensor(bps), cond);
  return {to_matrix(pose), to_matrix(trans)};
}

const CoarseNetConfig& CoarseNet::config() const { return impl_->config; }
std::int64_t CoarseNet::num_parameters() const { return count_parameters(*impl_->net); }
std::int64_t CoarseNet::num_decoder_parameters() const {
  return count_parameters(*impl_->net, "dec_") + count_parameters(*impl_->net, "intent_embed");
}
StateDict CoarseNet::state_dict() const { return state_of(*impl_->net); }
std::vector<std::string> CoarseNet::state_dict_keys() const {
  std::vector<std::string> keys;
  for (const auto& [name, t] : named_state(*impl_->net)) keys.push_back(name);
  return keys;
}

// ---------------------------------------------------------------------------------------- RefineNet

std::string RefineReport::summary() const {
  std::ostringstream s;
  s << "RefineNet: " << iterations << " iterations in " << seconds * 1e3 << " ms; mean hand-to-object distance (mm)";
  for (double d : mean_h2o_m) s << " " << d * 1e3;
  return s.str();
}

struct RefineNet::Impl {
  RefineNetConfig config;
  std::shared_ptr<RefineModule> net;
};

RefineNet::RefineNet(const RefineNetConfig& config, std::uint64_t seed) : impl_(std::make_unique<Impl>()) {
  require(config.iterations >= 1 && config.threads >= 1, "RefineNet: iterations and threads must be >= 1");
  require(config.hand_vertices >= 1, "RefineNet: hand_vertices must be >= 1 (778 for MANO)");
  require(config.variant != Variant::IntGen, "RefineNet: IntGen reuses GraspGen's RefineNet; use Variant::GraspGen");
  impl_->config = config;
  torch::manual_seed(seed);
  impl_->net = std::make_shared<RefineModule>(config.variant, config.hand_vertices);
  impl_->net->eval();
}
RefineNet::~RefineNet() = default;
RefineNet::RefineNet(RefineNet&&) noexcept = default;
RefineNet& RefineNet::operator=(RefineNet&&) noexcept = default;

RefineNet RefineNet::load(const std::string& path, const RefineNetConfig& config) {
  RefineNet net(config);
  net.load_state_dict(read_state_dict(path), path);
  return net;
}

void RefineNet::load_state_dict(const StateDict& dict, const std::string& source) {
  const std::string name = impl_->config.variant == Variant::HoverGen ? "RefineHandoverNet (HoverGen)" : "RefineNet (GraspGen)";
  load_into(*impl_->net, dict, source, name, "rhm_train.");
}

RawPose RefineNet::iterate(const RowMatXd& h2o, const RowMatXd& h2h, const RawPose& state) const {
  const Eigen::Index B = h2o.rows(), V = impl_->config.hand_vertices;
  require_shape(h2o, B, V, "RefineNet::iterate: h2o");
  if (impl_->config.variant == Variant::HoverGen) require_shape(h2h, B, V, "RefineNet::iterate: h2h");
  require_shape(state.pose6d, B, kPose6dSize, "RefineNet::iterate: pose6d");
  require_shape(state.transl, B, 3, "RefineNet::iterate: transl");
  set_threads(impl_->config.threads);
  torch::NoGradGuard no_grad;
  const torch::Tensor h2h_t = impl_->config.variant == Variant::HoverGen ? to_tensor(h2h) : torch::Tensor();
  const auto [pose, trans] = impl_->net->iterate(to_tensor(h2o), h2h_t, to_tensor(state.pose6d), to_tensor(state.transl));
  return {to_matrix(pose), to_matrix(trans)};
}

std::vector<HandParams> RefineNet::refine(const std::vector<HandParams>& start, const HandDistanceFn& distances,
                                          RefineReport* report, int iterations) const {
  require(!start.empty(), "RefineNet::refine: no hands to refine");
  require(iterations >= -1, "RefineNet::refine: iterations must be -1 (the config's), 0 or more");
  const int n_iters = iterations < 0 ? impl_->config.iterations : iterations;
  const auto t0 = std::chrono::steady_clock::now();
  const Eigen::Index B = Eigen::Index(start.size());
  const bool handover = impl_->config.variant == Variant::HoverGen;
  RawPose state{RowMatXd(B, kPose6dSize), RowMatXd(B, 3)};
  for (Eigen::Index b = 0; b < B; ++b) {
    state.pose6d.row(b) = encode_pose(start[std::size_t(b)].pose).transpose();
    state.transl.row(b) = start[std::size_t(b)].transl.transpose();
  }
  RefineReport r;
  const Eigen::Index V = impl_->config.hand_vertices;
  RowMatXd h2o(B, V), h2h(handover ? B : 0, V);
  for (int it = 0; it < n_iters; ++it) {
    const std::vector<HandParams> hands = it == 0 ? start : decode_poses(state);
    for (Eigen::Index b = 0; b < B; ++b) {
      const HandDistances d = distances(int(b), hands[std::size_t(b)]);
      if (d.to_object.size() != V || (handover && d.to_giver.size() != V))
        throw InvalidInputError("RefineNet::refine: the network reads " + std::to_string(V) +
                                " hand-to-object" + std::string(handover ? " and hand-to-giver" : "") +
                                " distances (RefineNetConfig::hand_vertices), the distance function gave " +
                                std::to_string(d.to_object.size()) +
                                (handover ? " and " + std::to_string(d.to_giver.size()) : std::string()) +
                                " (a hand model with another vertex count?)");
      h2o.row(b) = d.to_object.transpose();
      if (handover) h2h.row(b) = d.to_giver.transpose();
    }
    r.mean_h2o_m.push_back(h2o.mean());
    state = iterate(h2o, h2h, state);
  }
  r.iterations = n_iters;
  r.seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  if (report) *report = r;
  return decode_poses(state);
}

const RefineNetConfig& RefineNet::config() const { return impl_->config; }
std::int64_t RefineNet::num_parameters() const { return count_parameters(*impl_->net); }
StateDict RefineNet::state_dict() const { return state_of(*impl_->net); }
std::vector<std::string> RefineNet::state_dict_keys() const {
  std::vector<std::string> keys;
  for (const auto& [name, t] : named_state(*impl_->net)) keys.push_back(name);
  return keys;
}

// Defined here, where both Impls are complete.
std::shared_ptr<detail::CoarseModule> detail::NetworkAccess::module(const CoarseNet& net) { return net.impl_->net; }
std::shared_ptr<detail::RefineModule> detail::NetworkAccess::module(const RefineNet& net) { return net.impl_->net; }

}  // namespace oakink::gen
