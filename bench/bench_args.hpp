#pragma once
// Small pieces shared by the benchmark programs with a main() of their own (bench_tink,
// bench_label_transfer, bench_synth_quality).
#include <sstream>
#include <string>
#include <vector>

namespace oakink::bench {

// "mug,can,cup" -> {"mug", "can", "cup"} (empty items dropped).
inline std::vector<std::string> split_commas(const std::string& s) {
  std::vector<std::string> v;
  std::stringstream ss(s);
  for (std::string item; std::getline(ss, item, ',');)
    if (!item.empty()) v.push_back(item);
  return v;
}

}  // namespace oakink::bench
