#pragma once
// Small pieces shared by the benchmark programs with a main() of their own (bench_tink,
// bench_label_transfer, bench_synth_quality): a clock and a comma-list splitter.
#include <chrono>
#include <sstream>
#include <string>
#include <vector>

namespace oakink::bench {

using Clock = std::chrono::steady_clock;
// Seconds since t0.
inline double since(Clock::time_point t0) { return std::chrono::duration<double>(Clock::now() - t0).count(); }

// "mug,can,cup" -> {"mug", "can", "cup"} (empty items dropped).
inline std::vector<std::string> split_commas(const std::string& s) {
  std::vector<std::string> v;
  std::stringstream ss(s);
  for (std::string item; std::getline(ss, item, ',');)
    if (!item.empty()) v.push_back(item);
  return v;
}

}  // namespace oakink::bench
