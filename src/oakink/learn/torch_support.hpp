#pragma once
// libtorch glue shared by the modules that use libtorch (learn, gen). It includes torch, so
// only those modules' .cpp files include it: no public header of theirs does, and modules
// without libtorch never see it.
#include <string>

#include <torch/serialize/archive.h>

namespace oakink::learn::torch_support {

// Sets the threads of libtorch and of the BLAS under it. Debian's libtorch calls the system
// libblas.so.3; when that is OpenBLAS (scripts/setup.sh installs it), its own thread pool
// would otherwise use every core regardless of at::set_num_threads, which slows small
// matrices and breaks a "threads" option.
void set_threads(int threads);

// A string (e.g. a JSON document) stored in a torch::serialize archive as a uint8 tensor.
void write_string(torch::serialize::OutputArchive& ar, const std::string& key, const std::string& s);
std::string read_string(torch::serialize::InputArchive& ar, const std::string& key);

// Saves a checkpoint atomically: to path.tmp, then renamed onto path, so that a kill never
// leaves half a checkpoint. Throws IOError "PATH: cannot write the checkpoint (...)".
void save_checkpoint_atomic(torch::serialize::OutputArchive& ar, const std::string& path);

}  // namespace oakink::learn::torch_support
