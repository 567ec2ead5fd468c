#pragma once
// A random model with MANO's structure for the hand tests (test_layer.cpp, test_batch.cpp).
#include <random>
#include <vector>

#include "oakink/hand/model.hpp"

namespace oakink::hand::testing_models {

inline const std::vector<int> kManoParents{-1, 0, 1, 2, 0, 4, 5, 0, 7, 8, 0, 10, 11, 0, 13, 14};

// A random model with MANO's structure: #V vertices, 10 shape components, random posedirs
// (or none), sparse or dense skinning weights, a random sparse joint regressor.
inline HandModel random_model(int V, unsigned seed, bool pose_blends, bool dense_weights) {
  std::mt19937 rng(seed);
  std::uniform_real_distribution<double> U(-1.0, 1.0);
  std::uniform_real_distribution<double> U01(0.05, 1.0);
  HandModel m;
  m.name = "random";
  m.parents = kManoParents;
  m.v_template.resize(V, 3);
  for (int i = 0; i < V * 3; ++i) m.v_template.data()[i] = 0.08 * U(rng);
  m.shapedirs.resize(3 * V, 10);
  for (int i = 0; i < 3 * V * 10; ++i) m.shapedirs.data()[i] = 0.005 * U(rng);
  m.posedirs = RowMatXd::Zero(3 * V, 135);
  if (pose_blends)
    for (int i = 0; i < 3 * V * 135; ++i) m.posedirs.data()[i] = 0.004 * U(rng);
  m.J_regressor = RowMatXd::Zero(16, V);
  std::uniform_int_distribution<int> pickv(0, V - 1), pickj(0, 15);
  for (int j = 0; j < 16; ++j) {
    double s = 0;
    for (int n = 0; n < 8; ++n) {
      const double w = U01(rng);
      m.J_regressor(j, pickv(rng)) += w;
      s += w;
    }
    m.J_regressor.row(j) /= s;
  }
  m.weights = RowMatXd::Zero(V, 16);
  for (int v = 0; v < V; ++v) {
    if (dense_weights) {
      for (int j = 0; j < 16; ++j) m.weights(v, j) = U01(rng);
    } else {
      const int j = pickj(rng);
      m.weights(v, j) = U01(rng);
      if (kManoParents[j] >= 0) m.weights(v, kManoParents[j]) = U01(rng);
      m.weights(v, pickj(rng)) += 0.3 * U01(rng);
    }
    m.weights.row(v) /= m.weights.row(v).sum();
  }
  m.faces.resize(V, 3);
  for (int f = 0; f < V; ++f) m.faces.row(f) << f, (f + 1) % V, (f + 2) % V;
  m.hands_components.resize(45, 45);
  for (int i = 0; i < 45 * 45; ++i) m.hands_components.data()[i] = 0.3 * U(rng);
  m.hands_mean.resize(45);
  for (int i = 0; i < 45; ++i) m.hands_mean[i] = 0.2 * U(rng);
  m.tip_vertex_ids = {V - 1, V - 2, V - 3, V - 4, V - 5};
  return m;
}

}  // namespace oakink::hand::testing_models
