#pragma once
// The tiny DeepSdf the Tink tests train in-process (seconds, not minutes): 4 x 48, code 8,
// 300 steps of 512 samples per shape, fixed rates, seed 7.
#include "oakink/learn/learn.hpp"

namespace oakink::testing {

inline learn::DecoderOptions tiny_decoder() {
  learn::DecoderOptions d;
  d.depth = 4;
  d.width = 48;
  d.code_size = 8;
  return d;
}

inline learn::TrainOptions tiny_training() {
  learn::TrainOptions t;
  t.steps = 300;
  t.samples_per_shape = 512;
  t.lr_decay_every = 0;
  t.decoder_lr = 3e-3;
  t.code_lr = 1e-2;
  t.progress = false;
  t.seed = 7;
  return t;
}

}  // namespace oakink::testing
