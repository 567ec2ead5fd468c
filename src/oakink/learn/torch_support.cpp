#include "oakink/learn/torch_support.hpp"

#include <ATen/Parallel.h>
#include <dlfcn.h>

#include <algorithm>
#include <atomic>
#include <cstdint>
#include <filesystem>

#include "oakink/core/errors.hpp"

namespace oakink::learn::torch_support {

void set_threads(int threads) {
  // Only when it changes: both calls cost more than a small network's forward pass (the
  // sampling benchmark, bench_gen, measured it), and nothing else in the process sets them.
  static std::atomic<int> current{0};
  if (current.exchange(threads) == threads && at::get_num_threads() == threads) return;
  at::set_num_threads(threads);
  using SetThreads = void (*)(int);
  if (auto* f = reinterpret_cast<SetThreads>(::dlsym(RTLD_DEFAULT, "openblas_set_num_threads"))) f(threads);
}

void write_string(torch::serialize::OutputArchive& ar, const std::string& key, const std::string& s) {
  torch::Tensor t = torch::empty({std::int64_t(s.size())}, torch::kUInt8);
  std::copy(s.begin(), s.end(), t.data_ptr<std::uint8_t>());
  ar.write(key, t);
}

std::string read_string(torch::serialize::InputArchive& ar, const std::string& key) {
  torch::Tensor t;
  ar.read(key, t);
  t = t.contiguous();
  const auto* p = t.data_ptr<std::uint8_t>();
  return std::string(p, p + t.numel());
}

void save_checkpoint_atomic(torch::serialize::OutputArchive& ar, const std::string& path) {
  const std::string tmp = path + ".tmp";
  try {
    ar.save_to(tmp);
  } catch (const std::exception& e) {
    throw IOError(path + ": cannot write the checkpoint (" + std::string(e.what()).substr(0, 200) + ")");
  }
  std::error_code ec;
  std::filesystem::rename(tmp, path, ec);
  if (ec) throw IOError(path + ": cannot write the checkpoint (" + ec.message() + ")");
}

}  // namespace oakink::learn::torch_support
