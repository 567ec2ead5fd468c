#pragma once
// Registry of command groups. Each cmd_<area>.cpp defines a function that adds its
// subcommands to the app and registers it with OAKINK_REGISTER_COMMANDS(order, fn);
// groups are added in increasing order (so --help lists them in the data's order).
#include <CLI/CLI.hpp>
#include <functional>
#include <nlohmann/json_fwd.hpp>
#include <string>
#include <vector>

namespace oakink::cli {

using Registrar = std::function<void(CLI::App&)>;

struct CommandRegistry {
  static std::vector<std::pair<int, Registrar>>& entries();
  static bool add(int order, Registrar r);
};

// Prints a JSON value or text to stdout.
void print_line(const std::string& s);

}  // namespace oakink::cli
namespace oakink::metrics {
struct GraspMetrics;
}
namespace oakink::cli {

// The fields of one grasp's metrics as `metrics grasp --json` and `gen sample --json` print
// them (units in the names; the simulation's fields null when it did not run).
nlohmann::json grasp_metrics_json(const metrics::GraspMetrics& m, bool simulated);

}  // namespace oakink::cli

#define OAKINK_CONCAT_INNER(a, b) a##b
#define OAKINK_CONCAT(a, b) OAKINK_CONCAT_INNER(a, b)
#define OAKINK_REGISTER_COMMANDS(order, fn) \
  static const bool OAKINK_CONCAT(oakink_registered_, __LINE__) = ::oakink::cli::CommandRegistry::add(order, fn)
