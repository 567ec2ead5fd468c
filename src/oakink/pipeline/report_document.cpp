#include <fstream>

#include "oakink/core/errors.hpp"
#include "oakink/pipeline/report_detail.hpp"

namespace fs = std::filesystem;
using nlohmann::json;

namespace oakink::pipeline::report_detail {

std::string fmt(double v, int digits) {
  char b[64];
  std::snprintf(b, sizeof b, "%.*f", digits, v);
  return b;
}

std::string html_escape(const std::string& s) {
  std::string o;
  for (char c : s) {
    switch (c) {
      case '&':
        o += "&amp;";
        break;
      case '<':
        o += "&lt;";
        break;
      case '>':
        o += "&gt;";
        break;
      case '"':
        o += "&quot;";
        break;
      default:
        o += c;
    }
  }
  return o;
}

void write_text(const fs::path& path, const std::string& text) {
  std::ofstream f(path, std::ios::binary | std::ios::trunc);
  f << text;
  f.close();
  if (!f) throw IOError("cannot write '" + path.string() + "'");
}
std::string stage_summary(const json& counts) {
  std::string s;
  if (!counts.is_object()) return s;
  for (const auto& [k, v] : counts.items()) {
    if (!v.is_number() && !v.is_string() && !v.is_boolean()) continue;
    const std::string value = v.is_string()         ? v.get<std::string>()
                              : v.is_number_float() ? fmt(v.get<double>(), 1)
                                                    : v.dump();
    s += (s.empty() ? "" : ", ") + k + " " + value;
  }
  return s;
}
}  // namespace oakink::pipeline::report_detail
