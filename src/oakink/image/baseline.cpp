// The HMR / HOPE baselines in libtorch (baseline.hpp).
#include "oakink/image/baseline.hpp"

#include <torch/nn/module.h>
#include <torch/nn/modules/activation.h>
#include <torch/nn/modules/batchnorm.h>
#include <torch/nn/modules/container/sequential.h>
#include <torch/nn/modules/conv.h>
#include <torch/nn/modules/linear.h>
#include <torch/optim/adam.h>
#include <torch/serialize/input-archive.h>
#include <torch/serialize/output-archive.h>
#include <torch/types.h>

#include <Eigen/Geometry>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <filesystem>
#include <nlohmann/json.hpp>
#include <numeric>
#include <random>

#include "oakink/core/errors.hpp"
#include "oakink/core/files.hpp"
#include "oakink/core/npy.hpp"
#include "oakink/core/parallel.hpp"
#include "oakink/learn/torch_support.hpp"
#include "oakink/render/image.hpp"

namespace oakink::image {
namespace fs = std::filesystem;
using nlohmann::json;

namespace {

constexpr int kRoot = 9;  // OakInk-HMR's CENTER_IDX
constexpr int kJ = 0, kUV = 63, kPose = 65, kShape = 113, kCorners = 123;
constexpr const char* kFormat = "oakink-image-baseline-1";

int output_size(bool hope) { return hope ? kCorners + 24 : kCorners; }

struct CropBox {
  Eigen::Vector2d centre = Eigen::Vector2d::Zero();
  double size = 1;  // px, square
};

// 1.5 x the box of the projected joints (at least 32 px), square.
CropBox hand_box(const Joints21& J, const Eigen::Matrix3d& K) {
  Eigen::Vector2d lo = Eigen::Vector2d::Constant(1e30), hi = -lo;
  for (int j = 0; j < 21; ++j) {
    const Eigen::Vector3d p = K * J.row(j).transpose();
    const Eigen::Vector2d uv = p.head<2>() / std::max(p.z(), 1e-6);
    lo = lo.cwiseMin(uv);
    hi = hi.cwiseMax(uv);
  }
  CropBox b;
  b.centre = 0.5 * (lo + hi);
  b.size = std::max(32.0, 1.5 * (hi - lo).maxCoeff());
  return b;
}

// Bilinear resampling of the box to px x px, channels first (3 x px x px); black outside.
std::vector<std::uint8_t> crop(const render::Image& img, const CropBox& b, int px) {
  std::vector<std::uint8_t> out(std::size_t(3) * px * px, 0);
  const double step = b.size / px;
  for (int y = 0; y < px; ++y)
    for (int x = 0; x < px; ++x) {
      const double u = b.centre.x() - 0.5 * b.size + (x + 0.5) * step - 0.5;
      const double v = b.centre.y() - 0.5 * b.size + (y + 0.5) * step - 0.5;
      const int u0 = int(std::floor(u)), v0 = int(std::floor(v));
      const double fu = u - u0, fv = v - v0;
      for (int c = 0; c < 3; ++c) {
        double acc = 0;
        for (int dv = 0; dv < 2; ++dv)
          for (int du = 0; du < 2; ++du) {
            const int uu = u0 + du, vv = v0 + dv;
            if (uu < 0 || vv < 0 || uu >= img.width || vv >= img.height) continue;
            acc += (du ? fu : 1 - fu) * (dv ? fv : 1 - fv) * img.pixel(uu, vv)[c];
          }
        out[(std::size_t(c) * px + y) * px + x] = std::uint8_t(std::lround(std::clamp(acc, 0.0, 255.0)));
      }
    }
  return out;
}

struct Sample {
  std::vector<std::uint8_t> pixels;
  std::vector<float> target;  // output_size values
  CropBox box;
  double root_z = 0;
  Eigen::Matrix3d K = Eigen::Matrix3d::Identity();
};

Sample load_sample(const Dataset& data, const SampleKey& k, bool hope, int px, bool targets) {
  Sample s;
  const Joints21 J = data.hand_joints(k);
  s.K = data.intrinsics(k);
  s.box = hand_box(J, s.K);
  s.root_z = J(kRoot, 2);
  s.pixels = crop(render::read_png(data.image_path(k), 3), s.box, px);
  if (!targets) return s;
  s.target.assign(std::size_t(output_size(hope)), 0.0f);
  for (int j = 0; j < 21; ++j)
    for (int c = 0; c < 3; ++c) s.target[std::size_t(kJ + 3 * j + c)] = float(10 * (J(j, c) - J(kRoot, c)));
  const Eigen::Vector3d p = s.K * J.row(kRoot).transpose();
  const Eigen::Vector2d uv = p.head<2>() / p.z();
  for (int c = 0; c < 2; ++c) s.target[std::size_t(kUV + c)] = float((uv(c) - s.box.centre(c)) / (0.5 * s.box.size));
  const GeneralInfo g = data.general_info(k);  // the hand's parameters the baselines learn
  const Eigen::Matrix<double, 48, 1> pose = g.pose_camera();
  for (int i = 0; i < 48; ++i) s.target[std::size_t(kPose + i)] = float(pose(i));
  for (int i = 0; i < 10; ++i) s.target[std::size_t(kShape + i)] = float(g.hand_shape(i));
  if (hope) {
    const SequenceId seq = SequenceId::parse(k.seq_id());
    const Corners8 C = box_corners(data.object_mesh(seq.object), data.object_transform(k));
    for (int i = 0; i < 8; ++i)
      for (int c = 0; c < 3; ++c) s.target[std::size_t(kCorners + 3 * i + c)] = float(10 * (C(i, c) - J(kRoot, c)));
  }
  return s;
}

std::vector<Sample> load_samples(const Dataset& data, const std::vector<SampleKey>& keys, bool hope, int px, bool targets,
                                 int threads) {
  std::vector<Sample> out(keys.size());
  parallel_for(int(keys.size()), threads, [&](int i, int) { out[std::size_t(i)] = load_sample(data, keys[std::size_t(i)], hope, px, targets); });
  return out;
}

struct NetImpl : torch::nn::Module {
  explicit NetImpl(int outputs) {
    torch::nn::Sequential f;
    int in = 3;
    for (int out : {24, 48, 96, 128, 192}) {  // 3x3, stride 2, batch norm, ReLU
      f->push_back(torch::nn::Conv2d(torch::nn::Conv2dOptions(in, out, 3).stride(2).padding(1).bias(false)));
      f->push_back(torch::nn::BatchNorm2d(out));
      f->push_back(torch::nn::ReLU());
      in = out;
    }
    features = register_module("features", f);
    fc = register_module("fc", torch::nn::Linear(192, 256));
    head = register_module("head", torch::nn::Linear(256, outputs));
  }
  torch::Tensor forward(torch::Tensor x) {
    x = features->forward(x).mean({2, 3});
    return head->forward(torch::relu(fc->forward(x)));
  }
  torch::nn::Sequential features{nullptr};
  torch::nn::Linear fc{nullptr}, head{nullptr};
};
TORCH_MODULE(Net);

torch::Tensor batch_pixels(const std::vector<Sample>& s, const std::vector<std::size_t>& idx, int px) {
  torch::Tensor t = torch::empty({std::int64_t(idx.size()), 3, px, px}, torch::kUInt8);
  auto* p = t.data_ptr<std::uint8_t>();
  for (std::size_t i = 0; i < idx.size(); ++i) std::copy(s[idx[i]].pixels.begin(), s[idx[i]].pixels.end(), p + i * 3 * px * px);
  return t.to(torch::kFloat32).div_(255.0).sub_(0.5);
}

torch::Tensor batch_targets(const std::vector<Sample>& s, const std::vector<std::size_t>& idx, int n) {
  torch::Tensor t = torch::empty({std::int64_t(idx.size()), n}, torch::kFloat32);
  auto* p = t.data_ptr<float>();
  for (std::size_t i = 0; i < idx.size(); ++i) std::copy(s[idx[i]].target.begin(), s[idx[i]].target.end(), p + i * n);
  return t;
}

torch::Tensor loss_of(const torch::Tensor& out, const torch::Tensor& y, bool hope) {
  using torch::indexing::Slice;
  auto part = [](const torch::Tensor& t, int a, int b) { return t.index({Slice(), Slice(a, b)}); };
  torch::Tensor l = (part(out, kJ, kUV) - part(y, kJ, kUV)).abs().mean() + (part(out, kUV, kPose) - part(y, kUV, kPose)).abs().mean() +
                    0.1 * (part(out, kPose, kShape) - part(y, kPose, kShape)).pow(2).mean() +
                    0.01 * (part(out, kShape, kCorners) - part(y, kShape, kCorners)).pow(2).mean();
  if (hope) l = l + (part(out, kCorners, kCorners + 24) - part(y, kCorners, kCorners + 24)).abs().mean();
  return l;
}

json signature(const std::string& protocol, const BaselineOptions& o, std::size_t train) {
  return {{"task", o.task}, {"protocol", protocol}, {"crop_px", o.crop_px}, {"seed", o.seed},
          {"batch", o.batch}, {"lr", o.lr}, {"train_samples", train}};
}

void save(const std::string& path, Net& net, torch::optim::Adam& adam, const json& meta) {
  torch::serialize::OutputArchive ar, n, a;
  learn::torch_support::write_string(ar, "meta", meta.dump());
  net->save(n);
  adam.save(a);
  ar.write("net", n);
  ar.write("adam", a);
  learn::torch_support::save_checkpoint_atomic(ar, path);
}

json load(const std::string& path, Net& net, torch::optim::Adam* adam) {
  if (!fs::exists(path)) throw IOError(path + ": no such checkpoint (train the baseline first)");
  torch::serialize::InputArchive ar;
  json meta;
  try {
    ar.load_from(path);
    meta = json::parse(learn::torch_support::read_string(ar, "meta"));
    if (meta.value("format", "") != kFormat) throw IOError("format '" + meta.value("format", "") + "'");
    torch::serialize::InputArchive n, a;
    ar.read("net", n);
    net->load(n);
    if (adam) {
      ar.read("adam", a);
      adam->load(a);
    }
  } catch (const std::exception& e) {
    throw IOError(path + ": not a readable baseline checkpoint (" + std::string(e.what()).substr(0, 200) + ")");
  }
  return meta;
}

bool task_is_hope(const std::string& task) {
  if (task != "hmr" && task != "hope") throw InvalidInputError("baseline task must be hmr or hope, not '" + task + "'");
  return task == "hope";
}

}  // namespace

BaselineReport train_baseline(const Dataset& data, const std::string& protocol, const hand::HandLayer& layer,
                              const std::string& out, const BaselineOptions& o,
                              const std::function<void(int, int)>& progress) {
  const bool hope = task_is_hope(o.task);
  if (o.epochs < 1 || o.batch < 2 || !(o.lr > 0) || o.crop_px < 32 || o.crop_px > 512)
    throw InvalidInputError("train-baseline: epochs >= 1, batch >= 2, lr > 0 and crop 32-512 px");
  const std::vector<SampleKey> keys = data.split(protocol, "train");
  if (keys.size() < std::size_t(o.batch))
    throw InvalidInputError("split " + protocol + " has " + std::to_string(keys.size()) + " training samples, fewer than a batch (" +
                            std::to_string(o.batch) + ")");
  const std::string ckpt = out + "/checkpoint.pt";
  if (fs::exists(ckpt) && !o.resume)
    throw InvalidInputError(ckpt + " exists: give --resume to go on with it, or another --out");
  learn::torch_support::set_threads(o.threads > 0 ? o.threads : hardware_threads());
  torch::manual_seed(o.seed);
  Net net(output_size(hope));
  torch::optim::Adam adam(net->parameters(), torch::optim::AdamOptions(o.lr));
  const json sig = signature(protocol, o, keys.size());
  BaselineReport rep;
  rep.train_samples = int(keys.size());
  if (o.resume && fs::exists(ckpt)) {
    const json meta = load(ckpt, net, &adam);
    if (meta.at("signature") != sig)
      throw InvalidInputError(ckpt + ": the checkpoint belongs to another run (" + meta.at("signature").dump() +
                              "); delete it or choose another --out");
    rep.first_epoch = meta.at("epoch").get<int>();
    rep.epoch_loss = meta.at("epoch_loss").get<std::vector<double>>();
  }
  fs::create_directories(out);
  const std::vector<Sample> samples = load_samples(data, keys, hope, o.crop_px, true, o.threads);
  const int n_out = output_size(hope);
  const int batches = int(keys.size() / std::size_t(o.batch));  // the last partial batch is left out (batch norm)
  const auto start = std::chrono::steady_clock::now();
  int done = 0;
  for (int e = rep.first_epoch; e < o.epochs; ++e) {
    // The order of an epoch depends on the seed and the epoch only: a resumed run trains as an uninterrupted one.
    std::vector<std::size_t> order(keys.size());
    std::iota(order.begin(), order.end(), 0);
    std::mt19937_64 rng(o.seed * 1000003ull + std::uint64_t(e));
    std::shuffle(order.begin(), order.end(), rng);
    net->train();
    double sum = 0;
    for (int b = 0; b < batches; ++b) {
      const std::vector<std::size_t> idx(order.begin() + std::ptrdiff_t(b) * o.batch, order.begin() + std::ptrdiff_t(b + 1) * o.batch);
      const torch::Tensor x = batch_pixels(samples, idx, o.crop_px), y = batch_targets(samples, idx, n_out);
      adam.zero_grad();
      const torch::Tensor loss = loss_of(net->forward(x), y, hope);
      loss.backward();
      adam.step();
      sum += loss.item<double>();
      if (progress) progress(++done, (o.epochs - rep.first_epoch) * batches);
    }
    rep.epoch_loss.push_back(sum / batches);
    rep.epochs = e + 1;
    save(ckpt, net, adam, {{"format", kFormat}, {"signature", sig}, {"epoch", e + 1}, {"epoch_loss", rep.epoch_loss},
                           {"hand_vertices", layer.num_vertices()}});
  }
  rep.epochs = std::max(rep.epochs, rep.first_epoch);
  rep.seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
  write_file_atomic(out + "/baseline.json",
                    json{{"signature", sig}, {"epochs", rep.epochs}, {"epoch_loss", rep.epoch_loss},
                         {"seconds_this_run", rep.seconds}, {"loss", "L1 joints (dm) + L1 root (crop) + 0.1 MSE pose + 0.01 MSE betas" +
                                                                      std::string(hope ? " + L1 corners (dm)" : "")}}
                            .dump(1) + "\n");
  return rep;
}

int predict_baseline(const Dataset& data, const std::string& protocol, const hand::HandLayer& layer, const std::string& out,
                     const std::string& pred_path, int threads, const std::function<void(int, int)>& progress) {
  const std::string ckpt = out + "/checkpoint.pt";
  learn::torch_support::set_threads(threads > 0 ? threads : hardware_threads());
  // The task and crop size come from the checkpoint.
  json meta;
  {
    torch::serialize::InputArchive ar;
    try {
      ar.load_from(ckpt);
      meta = json::parse(learn::torch_support::read_string(ar, "meta"));
    } catch (const std::exception& e) {
      throw IOError(ckpt + ": not a readable baseline checkpoint (train the baseline first; " +
                    std::string(e.what()).substr(0, 160) + ")");
    }
  }
  const bool hope = task_is_hope(meta.at("signature").at("task").get<std::string>());
  const int px = meta.at("signature").at("crop_px").get<int>();
  Net net(output_size(hope));
  load(ckpt, net, nullptr);
  net->eval();
  const std::vector<SampleKey> keys = data.split(protocol, "test");
  if (keys.empty()) throw InvalidInputError("split " + protocol + " has no test samples");
  const int V = layer.num_vertices();
  std::vector<double> joints, verts, corners;
  joints.reserve(keys.size() * 63);
  verts.reserve(keys.size() * std::size_t(V) * 3);
  torch::NoGradGuard no_grad;
  hand::HandOutput ho = layer.make_output(false);
  const std::size_t chunk = 64;
  for (std::size_t at = 0; at < keys.size(); at += chunk) {
    const std::vector<SampleKey> part(keys.begin() + std::ptrdiff_t(at), keys.begin() + std::ptrdiff_t(std::min(keys.size(), at + chunk)));
    const std::vector<Sample> s = load_samples(data, part, hope, px, false, threads);
    std::vector<std::size_t> idx(s.size());
    std::iota(idx.begin(), idx.end(), 0);
    const torch::Tensor y = net->forward(batch_pixels(s, idx, px)).contiguous();
    const float* p = y.data_ptr<float>();
    const int n = output_size(hope);
    for (std::size_t i = 0; i < s.size(); ++i) {
      const float* r = p + i * std::size_t(n);
      const Eigen::Vector2d uv = s[i].box.centre + 0.5 * s[i].box.size * Eigen::Vector2d(r[kUV], r[kUV + 1]);
      const Eigen::Vector3d root = s[i].root_z * (s[i].K.inverse() * Eigen::Vector3d(uv.x(), uv.y(), 1.0));
      for (int j = 0; j < 21; ++j)
        for (int c = 0; c < 3; ++c) joints.push_back(r[kJ + 3 * j + c] / 10.0 + root(c));
      hand::Pose48 pose;
      for (int k = 0; k < 48; ++k) pose(k) = r[kPose + k];
      Eigen::VectorXd shape = Eigen::VectorXd::Zero(layer.num_shape());
      for (int k = 0; k < std::min(10, layer.num_shape()); ++k) shape(k) = r[kShape + k];
      layer.forward(pose.data(), shape.data(), nullptr, ho);
      // The mesh placed rigidly on the predicted joints (Umeyama, no scale), as hybrid
      // inverse-kinematics methods place theirs.
      Eigen::Matrix<double, 3, 21> from, to;
      for (int j = 0; j < 21; ++j) {
        from.col(j) = ho.keypoints.row(j).transpose();
        for (int c = 0; c < 3; ++c) to(c, j) = joints[joints.size() - 63 + std::size_t(3 * j + c)];
      }
      const Eigen::Matrix4d T = Eigen::umeyama(from, to, false);
      for (int v = 0; v < V; ++v) {
        const Eigen::Vector3d x = T.topLeftCorner<3, 3>() * ho.verts.row(v).transpose() + T.topRightCorner<3, 1>();
        for (int c = 0; c < 3; ++c) verts.push_back(x(c));
      }
      if (hope)
        for (int k = 0; k < 8; ++k)
          for (int c = 0; c < 3; ++c) corners.push_back(r[kCorners + 3 * k + c] / 10.0 + root(c));
    }
    if (progress) progress(int(at + part.size()), int(keys.size()));
  }
  const std::int64_t N = std::int64_t(keys.size());
  std::map<std::string, NpzMember> arrays{{"joints", {{N, 21, 3}, std::move(joints)}}, {"verts", {{N, V, 3}, std::move(verts)}}};
  if (hope) arrays["corners"] = {{N, 8, 3}, std::move(corners)};
  write_npz(pred_path, arrays);
  return int(N);
}

}  // namespace oakink::image
