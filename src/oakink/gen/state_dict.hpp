#pragma once
// Reading PyTorch state dicts saved by `torch.save(model.state_dict(), path)` without Python
// and without executing anything.
//
// Format (PyTorch >= 1.6, the default since): a ZIP archive (members stored) holding
// `<name>/data.pkl`, a pickle of the OrderedDict name -> tensor, and one member
// `<name>/data/<key>` per storage with its raw little-endian elements. The pickle is read by a
// small restricted interpreter: the only globals it accepts are collections.OrderedDict,
// torch._utils._rebuild_tensor_v2, torch._utils._rebuild_parameter and the torch.*Storage
// classes; any other name throws oakink::SecurityError naming it. (libtorch 1.13's own
// torch::pickle_load turns an OrderedDict into None, so it cannot read state dicts.)
// The legacy format of PyTorch < 1.6 (a bare pickle stream) is refused with an IOError that
// says how to convert it (in Python: torch.save(torch.load(path), path)).
#include <cstdint>
#include <map>
#include <string>
#include <vector>

namespace oakink::gen {

struct StateTensor {
  std::string dtype;                 // "float32", "float64", "float16", "bfloat16", "int64", "int32", ...
  std::vector<std::int64_t> shape;   // empty for a 0-d tensor
  std::vector<double> values;        // elements in C order (floats and integers, exact)
  std::int64_t numel() const;
  std::string shape_str() const;     // e.g. "[512, 4108]"
};

// Tensors by state-dict key (e.g. "enc_rb1.fc1.weight").
using StateDict = std::map<std::string, StateTensor>;

// Writes a state dict as torch.save(state_dict, path) does (PyTorch >= 1.6's ZIP format:
// `archive/data.pkl` a protocol-2 pickle of an OrderedDict key -> _rebuild_tensor_v2 over one
// storage per tensor, `archive/data/<k>` the little-endian elements, `archive/version` 3,
// `archive/byteorder` little), so that Python's torch.load and model.load_state_dict read it
// and read_state_dict gives the same dict back. Keys are written in `order` first (e.g.
// CoarseNet::state_dict_keys(), the modules' registration order), then the rest in key order.
// dtypes written: float32, float64, int64 (values converted from the doubles exactly when they
// fit). Written to path.tmp and renamed. Throws IOError (unwritable, another dtype, a value
// that does not fit, values.size() != numel()).
void write_state_dict(const StateDict& dict, const std::string& path, const std::vector<std::string>& order = {});

// Reads a state dict file. Throws IOError (unreadable, corrupt, legacy format, a value that is
// not a tensor) and SecurityError (a forbidden global), naming the file.
StateDict read_state_dict(const std::string& path);

}  // namespace oakink::gen
