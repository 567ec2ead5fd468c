# Grasp generation, GrabNet-style (OakInk CVPR'22 Sec. 5.3; docs/gen.md). libtorch stays
# private to this module: only its .cpp files include it (through the internal header
# torch_internal.hpp) and no public header names a torch type (the networks and the torch
# hand layer sit behind pimpls). The .npz and ZIP readers are core's; learn's torch_support
# (threads, strings in checkpoints) is shared with the DeepSDF code.
find_package(Torch REQUIRED)

oakink_add_module(gen
  SOURCES state_dict.cpp bps.cpp rotation6d.cpp networks.cpp distances.cpp torch_hand.cpp
          losses.cpp dataset.cpp trainer.cpp model_dir.cpp sample.cpp
  DEPS oakink::geom oakink::hand
  PRIVATE_DEPS oakink::learn ${TORCH_LIBRARIES}
  PACKAGES "Torch")
# The basis must come out bit-identical everywhere: no fused multiply-add contraction.
set_source_files_properties(bps.cpp PROPERTIES COMPILE_OPTIONS -ffp-contract=off)
