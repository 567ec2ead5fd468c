// oakink._oakink.hand: hand models and the batched hand layer with its analytic Jacobians.
// Arrays cross as numpy float64, C order (other dtypes and layouts are converted); batch work
// runs on all cores with the GIL released. The Python side (python/oakink/hand.py) adds
// the rotation modes, PCA, float32 and centring on top.
#include <pybind11/numpy.h>
#include <pybind11/pybind11.h>
#include <pybind11/stl.h>

#include <memory>
#include <mutex>
#include <string>

#include "bindings.hpp"
#include "oakink/core/errors.hpp"
#include "oakink/core/parallel.hpp"
#include "oakink/hand/layer.hpp"
#include "oakink/hand/model_io.hpp"
#include "oakink/hand/params_json.hpp"
#include "oakink/hand/regions.hpp"

namespace py = pybind11;

namespace oakink::python {
namespace {

// A numpy copy of a row-major Eigen matrix.
template <class M>
py::array_t<double> to_numpy(const M& m) {
  py::array_t<double> a({py::ssize_t(m.rows()), py::ssize_t(m.cols())});
  auto r = a.mutable_unchecked<2>();
  for (py::ssize_t i = 0; i < m.rows(); ++i)
    for (py::ssize_t j = 0; j < m.cols(); ++j) r(i, j) = m(i, j);
  return a;
}

// Checks a (B, n) array (a 1-D (n,) one is a batch of 1) and returns B.
py::ssize_t batch_of(const Array& a, py::ssize_t n, const char* name) {
  if (a.ndim() == 1 && a.shape(0) == n) return 1;
  if (a.ndim() == 2 && a.shape(1) == n) return a.shape(0);
  std::string got = "(";
  for (py::ssize_t d = 0; d < a.ndim(); ++d) got += (d ? ", " : "") + std::to_string(a.shape(d));
  throw InvalidInputError(std::string(name) + " must have shape (B, " + std::to_string(n) + ") or (" +
                          std::to_string(n) + ",), not " + got + ")");
}

// The batch size of pose (B, 48), with shape (B, S) and tsl (B, 3) checked against it.
py::ssize_t checked_batch(const hand::HandLayer& L, const Array& pose, const std::optional<Array>& shape,
                          const std::optional<Array>& tsl) {
  const py::ssize_t B = batch_of(pose, 48, "pose");
  if (shape && batch_of(*shape, L.num_shape(), "shape") != B)
    throw InvalidInputError("shape has " + std::to_string(shape->ndim() == 1 ? 1 : shape->shape(0)) +
                            " rows for a batch of " + std::to_string(B) + " poses");
  if (tsl && batch_of(*tsl, 3, "tsl") != B)
    throw InvalidInputError("tsl has " + std::to_string(tsl->ndim() == 1 ? 1 : tsl->shape(0)) + " rows for a batch of " +
                            std::to_string(B) + " poses");
  return B;
}

// Output buffers of finished calls, kept for the next ones: a fresh HandOutput per call cost
// more than the forward pass itself at batch 1 (the allocator gave its pages back and took
// them again).
class OutputPool {
 public:
  std::vector<hand::HandOutput> take(std::size_t n) {
    std::vector<hand::HandOutput> out;
    out.reserve(n);
    {
      std::lock_guard<std::mutex> lock(mutex_);
      while (out.size() < n && !free_.empty()) {
        out.push_back(std::move(free_.back()));
        free_.pop_back();
      }
    }
    out.resize(n);
    return out;
  }
  void give(std::vector<hand::HandOutput>& outs) {
    std::lock_guard<std::mutex> lock(mutex_);
    for (auto& o : outs)
      if (free_.size() < kKeep) free_.push_back(std::move(o));
    outs.clear();
  }

 private:
  static constexpr std::size_t kKeep = 64;
  std::mutex mutex_;
  std::vector<hand::HandOutput> free_;
};

struct PyHandModel {
  std::shared_ptr<const hand::HandLayer> layer;
  std::shared_ptr<OutputPool> pool = std::make_shared<OutputPool>();
};

// A spec as model_from_spec, a left MANO file read in the given shapedirs convention.
PyHandModel load(const std::string& spec, const std::string& left_shapedirs) {
  hand::LoadOptions options;
  options.left_shapedirs = hand::parse_left_shapedirs(left_shapedirs);
  return {std::make_shared<const hand::HandLayer>(hand::model_from_spec(spec, options))};
}

// forward(pose48 (B, 48), shape (B, S) | None, tsl (B, 3) | None, jacobians, threads) ->
// (verts (B, V, 3), joints (B, 21, 3), anchors (B, 32, 3) | None, d_verts (B, 3V, P) | None,
// d_joints (B, 63, P) | None), P = 48 + S + 3 columns [pose | shape | tsl].
py::tuple forward(const PyHandModel& m, const Array& pose, const std::optional<Array>& shape,
                  const std::optional<Array>& tsl, bool jacobians, int threads) {
  const hand::HandLayer& L = *m.layer;
  const py::ssize_t B = checked_batch(L, pose, shape, tsl);
  const int S = L.num_shape(), V = L.num_vertices(), P = L.num_params();
  const bool anchors = L.model().anchor_vertices.size() == std::size_t(hand::kNumAnchors);
  py::array_t<double> verts({B, py::ssize_t(V), py::ssize_t(3)}), joints({B, py::ssize_t(21), py::ssize_t(3)});
  py::array_t<double> anc, dv, dj;
  if (anchors) anc = py::array_t<double>({B, py::ssize_t(hand::kNumAnchors), py::ssize_t(3)});
  if (jacobians) {
    dv = py::array_t<double>({B, py::ssize_t(3 * V), py::ssize_t(P)});
    dj = py::array_t<double>({B, py::ssize_t(63), py::ssize_t(P)});
  }
  const double* pp = pose.data();
  const double* sp = shape ? shape->data() : nullptr;
  const double* tp = tsl ? tsl->data() : nullptr;
  double* vo = verts.mutable_data();
  double* jo = joints.mutable_data();
  double* ao = anchors ? anc.mutable_data() : nullptr;
  double* dvo = jacobians ? dv.mutable_data() : nullptr;
  double* djo = jacobians ? dj.mutable_data() : nullptr;
  if (!jacobians) {  // the many-hands path, straight into the arrays
    py::gil_scoped_release release;
    L.forward_many(int(B), pp, sp, tp, vo, jo, threads);
    if (ao)
      for (py::ssize_t b = 0; b < B; ++b) hand::anchor_positions(L.model(), vo + b * 3 * V, ao + b * 3 * hand::kNumAnchors);
  } else {
    // One output buffer per worker, copied out hand by hand: a batch of any size touches only
    // as much workspace as there are threads.
    py::gil_scoped_release release;
    const int workers = worker_count(threads, int(B));
    std::vector<hand::HandOutput> outs = m.pool->take(workers);
    const hand::ForwardOptions fo{jacobians};
    parallel_for(int(B), workers, [&](int bi, int w) {
      const py::ssize_t b = bi;
      hand::HandOutput& o = outs[w];
      L.forward(pp + 48 * b, sp ? sp + S * b : nullptr, tp ? tp + 3 * b : nullptr, o, fo);
      std::copy_n(o.verts.data(), 3 * V, vo + b * 3 * V);
      std::copy_n(o.keypoints.data(), 63, jo + b * 63);
      if (ao) hand::anchor_positions(L.model(), o.verts.data(), ao + b * 3 * hand::kNumAnchors);
      if (jacobians) {
        std::copy_n(o.d_verts.data(), std::size_t(3) * V * P, dvo + b * 3 * V * P);
        std::copy_n(o.d_keypoints.data(), std::size_t(63) * P, djo + b * 63 * P);
      }
    });
    m.pool->give(outs);
  }
  return py::make_tuple(verts, joints, anchors ? py::object(anc) : py::none(), jacobians ? py::object(dv) : py::none(),
                        jacobians ? py::object(dj) : py::none());
}

// forward32(pose48 (B, 48), shape (B, S) | None, tsl (B, 3) | None, threads) -> (verts (B, V, 3),
// joints (B, 21, 3), anchors (B, 32, 3) | None) as float32, computed in float32
// (HandLayer::forward_many; the inputs are read as float64, the chain runs in float64).
py::tuple forward32(const PyHandModel& m, const Array& pose, const std::optional<Array>& shape,
                    const std::optional<Array>& tsl, int threads) {
  const hand::HandLayer& L = *m.layer;
  const py::ssize_t B = checked_batch(L, pose, shape, tsl);
  const int V = L.num_vertices();
  const bool anchors = L.model().anchor_vertices.size() == std::size_t(hand::kNumAnchors);
  py::array_t<float> verts({B, py::ssize_t(V), py::ssize_t(3)}), joints({B, py::ssize_t(21), py::ssize_t(3)}), anc;
  if (anchors) anc = py::array_t<float>({B, py::ssize_t(hand::kNumAnchors), py::ssize_t(3)});
  const double* sp = shape ? shape->data() : nullptr;
  const double* tp = tsl ? tsl->data() : nullptr;
  float* vo = verts.mutable_data();
  float* ao = anchors ? anc.mutable_data() : nullptr;
  {
    py::gil_scoped_release release;
    L.forward_many(int(B), pose.data(), sp, tp, vo, joints.mutable_data(), threads);
    if (ao)
      for (py::ssize_t b = 0; b < B; ++b) hand::anchor_positions(L.model(), vo + b * 3 * V, ao + b * 3 * hand::kNumAnchors);
  }
  return py::make_tuple(verts, joints, anchors ? py::object(anc) : py::none());
}

// What a forward pass leaves for its backward pass (oakink.torch): the layer's outputs with
// their workspace, one per hand, and the poses; the reverse pass then needs no second forward.
struct Tape {
  ~Tape() { pool->give(outs); }
  std::shared_ptr<const hand::HandLayer> layer;
  std::shared_ptr<OutputPool> pool;
  std::vector<double> poses;  // B x 48
  std::vector<hand::HandOutput> outs;
  std::vector<std::vector<double>> grad_verts;  // per worker, when anchors have a gradient
};

// forward_tape(pose48 (B, 48), shape (B, S) | None, tsl (B, 3) | None, threads) ->
// (verts (B, V, 3), joints (B, 21, 3), anchors (B, 32, 3) or (B, 0, 3) without anchors, tape).
py::tuple forward_tape(const PyHandModel& m, const Array& pose, const std::optional<Array>& shape,
                       const std::optional<Array>& tsl, int threads) {
  const hand::HandLayer& L = *m.layer;
  const py::ssize_t B = batch_of(pose, 48, "pose");
  const int S = L.num_shape(), V = L.num_vertices();
  if (shape && batch_of(*shape, S, "shape") != B) throw InvalidInputError("shape needs one row per pose");
  if (tsl && batch_of(*tsl, 3, "tsl") != B) throw InvalidInputError("tsl needs one row per pose");
  auto tape = std::make_shared<Tape>();
  tape->layer = m.layer;
  tape->pool = m.pool;
  tape->outs = m.pool->take(std::size_t(B));
  tape->poses.assign(pose.data(), pose.data() + 48 * B);
  const int NA = L.model().anchor_vertices.size() == std::size_t(hand::kNumAnchors) ? hand::kNumAnchors : 0;
  py::array_t<double> verts({B, py::ssize_t(V), py::ssize_t(3)}), joints({B, py::ssize_t(21), py::ssize_t(3)});
  py::array_t<double> anchors({B, py::ssize_t(NA), py::ssize_t(3)});
  const double* sp = shape ? shape->data() : nullptr;
  const double* tp = tsl ? tsl->data() : nullptr;
  double *vo = verts.mutable_data(), *jo = joints.mutable_data(), *ao = anchors.mutable_data();
  {
    py::gil_scoped_release release;
    hand::BatchOptions bo;
    bo.threads = threads;
    L.forward_batch(int(B), tape->poses.data(), sp, tp, tape->outs, bo);
    for (py::ssize_t b = 0; b < B; ++b) {
      std::copy_n(tape->outs[b].verts.data(), 3 * V, vo + b * 3 * V);
      std::copy_n(tape->outs[b].keypoints.data(), 63, jo + b * 63);
      if (NA) hand::anchor_positions(L.model(), tape->outs[b].verts.data(), ao + b * 3 * NA);
    }
  }
  return py::make_tuple(verts, joints, anchors, py::cast(tape));
}

py::array_t<double> tape_vjp(Tape& t, const std::optional<Array>& grad_verts, const std::optional<Array>& grad_joints,
                             const std::optional<Array>& grad_anchors, int threads) {
  const hand::HandLayer& L = *t.layer;
  const py::ssize_t B = py::ssize_t(t.outs.size());
  const int V = L.num_vertices(), P = L.num_params();
  if (grad_verts && grad_verts->size() != B * 3 * V)
    throw InvalidInputError("grad_verts must be (B, V, 3) = (" + std::to_string(B) + ", " + std::to_string(V) + ", 3)");
  if (grad_joints && grad_joints->size() != B * 63)
    throw InvalidInputError("grad_joints must be (B, 21, 3) = (" + std::to_string(B) + ", 21, 3)");
  const bool anchors = grad_anchors && grad_anchors->size() > 0;
  if (anchors && grad_anchors->size() != B * 3 * hand::kNumAnchors)
    throw InvalidInputError("grad_anchors must be (B, 32, 3) = (" + std::to_string(B) + ", 32, 3)");
  py::array_t<double> out({B, py::ssize_t(P)});
  const double* gv = grad_verts ? grad_verts->data() : nullptr;
  const double* gj = grad_joints ? grad_joints->data() : nullptr;
  const double* ga = anchors ? grad_anchors->data() : nullptr;
  double* o = out.mutable_data();
  {
    py::gil_scoped_release release;
    const int workers = worker_count(threads, int(B));
    if (anchors) t.grad_verts.assign(workers, std::vector<double>(std::size_t(3) * V));
    parallel_for(int(B), workers, [&](int b, int w) {
      const double* g = gv ? gv + std::size_t(b) * 3 * V : nullptr;
      if (anchors) {  // the anchors are vertex combinations: fold their gradient into the vertices'
        std::vector<double>& buf = t.grad_verts[w];
        if (g) std::copy_n(g, buf.size(), buf.data());
        else std::fill(buf.begin(), buf.end(), 0.0);
        hand::add_anchor_gradient(L.model(), ga + std::size_t(b) * 3 * hand::kNumAnchors, buf.data());
        g = buf.data();
      }
      L.vjp(t.poses.data() + 48 * std::size_t(b), t.outs[b], g, gj ? gj + std::size_t(b) * 63 : nullptr,
            o + std::size_t(b) * P);
    });
  }
  return out;
}

}  // namespace

void bind_hand(py::module_ m) {
  py::class_<PyHandModel>(m, "HandModel", "A MANO-layout hand model (metres), prepared for the layer")
      .def_property_readonly("name", [](const PyHandModel& h) { return h.layer->model().name; })
      .def_property_readonly("side", [](const PyHandModel& h) {
        return std::string(h.layer->model().side == hand::Side::Right ? "right" : "left");
      })
      .def_property_readonly("num_vertices", [](const PyHandModel& h) { return h.layer->num_vertices(); })
      .def_property_readonly("num_shape", [](const PyHandModel& h) { return h.layer->num_shape(); },
                             "Number of shape coefficients (betas)")
      .def_property_readonly("faces",
                             [](const PyHandModel& h) {
                               const auto& F = h.layer->model().faces;
                               py::array_t<int> a({py::ssize_t(F.rows()), py::ssize_t(3)});
                               std::copy_n(F.data(), F.size(), a.mutable_data());
                               return a;
                             },
                             "Triangles (F, 3) int32, outward")
      .def_property_readonly("v_template", [](const PyHandModel& h) { return to_numpy(h.layer->model().v_template); },
                             "Rest vertices (V, 3), m")
      .def_property_readonly("hands_components",
                             [](const PyHandModel& h) { return to_numpy(h.layer->model().hands_components); },
                             "Pose PCA basis (C, 45), rows = components")
      .def_property_readonly("hands_mean",
                             [](const PyHandModel& h) {
                               const Eigen::VectorXd& v = h.layer->model().hands_mean;
                               py::array_t<double> a(py::ssize_t(v.size()));
                               std::copy_n(v.data(), v.size(), a.mutable_data());
                               return a;
                             },
                             "Mean pose of joints 1..15 (45,), axis-angle, rad")
      .def_property_readonly("shapedirs", [](const PyHandModel& h) { return to_numpy(h.layer->model().shapedirs); },
                             "Shape blend shapes (3V, S), row 3 v + c")
      .def_property_readonly("posedirs", [](const PyHandModel& h) { return to_numpy(h.layer->model().posedirs); },
                             "Pose blend shapes (3V, 135), row 3 v + c, column 9 (j - 1) + 3 r + c' of (R_j - I)")
      .def_property_readonly("J_regressor", [](const PyHandModel& h) { return to_numpy(h.layer->model().J_regressor); },
                             "Joint regressor (16, V)")
      .def_property_readonly("weights", [](const PyHandModel& h) { return to_numpy(h.layer->model().weights); },
                             "Skinning weights (V, 16)")
      .def_property_readonly("parents", [](const PyHandModel& h) { return h.layer->model().parents; },
                             "Parent of each of the 16 joints (-1 for the root)")
      .def_property_readonly("tip_vertex_ids", [](const PyHandModel& h) {
        const auto& t = h.layer->model().tip_vertex_ids;
        return std::vector<int>(t.begin(), t.end());
      }, "Fingertip vertices: thumb, index, middle, ring, little")
      .def_property_readonly("has_anchors", [](const PyHandModel& h) {
        return h.layer->model().anchor_vertices.size() == std::size_t(hand::kNumAnchors);
      })
      .def_property_readonly("anchor_vertices",
                             [](const PyHandModel& h) {
                               const auto& a = h.layer->model().anchor_vertices;
                               py::array_t<int> out({py::ssize_t(a.size()), py::ssize_t(3)});
                               for (std::size_t i = 0; i < a.size(); ++i)
                                 for (int k = 0; k < 3; ++k) out.mutable_at(i, k) = a[i][k];
                               return out;
                             },
                             "Anchors (32, 3): three vertex ids each (a = v0 + w1 (v1 - v0) + w2 (v2 - v0))")
      .def_property_readonly("anchor_weights",
                             [](const PyHandModel& h) {
                               const auto& a = h.layer->model().anchor_weights;
                               py::array_t<double> out({py::ssize_t(a.size()), py::ssize_t(2)});
                               for (std::size_t i = 0; i < a.size(); ++i)
                                 for (int k = 0; k < 2; ++k) out.mutable_at(i, k) = a[i][k];
                               return out;
                             },
                             "Anchor weights (32, 2): w1, w2")
      .def("__repr__", [](const PyHandModel& h) {
        return "<oakink.hand.HandModel " + h.layer->model().name + ", " + std::to_string(h.layer->num_vertices()) +
               " vertices>";
      });
  m.def("load_model", &load, py::arg("spec"), py::arg("left_shapedirs") = "manotorch",
        "Load a hand model: 'open' / 'open-left' (the embedded open hand), a MANO_RIGHT.pkl / "
        "MANO_LEFT.pkl (read by the safe pickle reader, no chumpy), or an .oakhand file. left_shapedirs: "
        "a left MANO file's shapedirs[:, 0, :] as manotorch reads them ('manotorch', the OakInk data's "
        "convention) or negated as smplx does ('smplx').");
  m.def("forward", &forward, py::arg("model"), py::arg("pose"), py::arg("shape") = py::none(),
        py::arg("tsl") = py::none(), py::arg("jacobians") = false, py::arg("threads") = 0,
        "The layer on a batch: pose (B, 48) axis-angle as the layer runs it (rad), shape (B, S), "
        "tsl (B, 3) (m). Returns (verts (B, V, 3), joints (B, 21, 3) OpenPose order, anchors "
        "(B, 32, 3) or None, d_verts (B, 3V, P) or None, d_joints (B, 63, P) or None), metres; "
        "Jacobian columns [pose 48 | shape S | tsl 3]. Releases the GIL; threads 0 = all cores.");
  m.def("forward32", &forward32, py::arg("model"), py::arg("pose"), py::arg("shape") = py::none(),
        py::arg("tsl") = py::none(), py::arg("threads") = 0,
        "forward() in float32: (verts (B, V, 3), joints (B, 21, 3), anchors (B, 32, 3) or None) as float32 "
        "arrays, the blend shapes and skinning computed in single precision (about 1e-7 m from float64). "
        "Releases the GIL.");
  py::class_<Tape, std::shared_ptr<Tape>>(m, "Tape", "A forward pass kept for its backward pass (forward_tape)")
      .def("vjp", &tape_vjp, py::arg("grad_verts") = py::none(), py::arg("grad_joints") = py::none(),
           py::arg("grad_anchors") = py::none(), py::arg("threads") = 0,
           "(B, P) gradient of sum(grad_verts * verts) + sum(grad_joints * joints) + sum(grad_anchors * "
           "anchors) with respect to [pose 48 | shape S | tsl 3] by the layer's reverse pass; None = zeros. "
           "Releases the GIL.")
      .def("__len__", [](const Tape& t) { return t.outs.size(); });
  m.def("forward_tape", &forward_tape, py::arg("model"), py::arg("pose"), py::arg("shape") = py::none(),
        py::arg("tsl") = py::none(), py::arg("threads") = 0,
        "forward() without Jacobians that also returns a Tape for the backward pass: (verts (B, V, 3), "
        "joints (B, 21, 3), anchors (B, 32, 3) or (B, 0, 3) when the model has none, tape), metres. The "
        "tape holds about 9 V doubles per hand.");
}

}  // namespace oakink::python
