#pragma once
// The gen module: grasp generation, GrabNet-style (OakInk CVPR'22 Sec. 5.3: GraspGen, IntGen,
// HoverGen). So far: .npy/.npz reading and writing, the BPS object encoding, the CoarseNet /
// RefineNet networks and their variants, PyTorch state dict loading and writing, the
// differentiable batch hand layer, the training losses, the training dataset, the trainer of
// CoarseNet / RefineNet, model folders and sampling grasps of a mesh (docs/gen.md).
#include "oakink/gen/bps.hpp"
#include "oakink/gen/dataset.hpp"
#include "oakink/gen/distances.hpp"
#include "oakink/gen/losses.hpp"
#include "oakink/gen/model_dir.hpp"
#include "oakink/gen/networks.hpp"
#include "oakink/core/npy.hpp"
#include "oakink/gen/rotation6d.hpp"
#include "oakink/gen/sample.hpp"
#include "oakink/gen/state_dict.hpp"
#include "oakink/gen/torch_hand.hpp"
#include "oakink/gen/trainer.hpp"
