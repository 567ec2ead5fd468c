// oakink: the command-line program. Errors become one sentence on stderr and exit code 1
// (2 for usage errors).
#include <algorithm>
#include <cstdio>
#include <iostream>

#include "commands.hpp"
#include "oakink/core/errors.hpp"
#include "oakink/core/version.hpp"
#include "oakink/hand/model_io.hpp"

namespace oakink::cli {

std::vector<std::pair<int, Registrar>>& CommandRegistry::entries() {
  static std::vector<std::pair<int, Registrar>> e;
  return e;
}

bool CommandRegistry::add(int order, Registrar r) {
  entries().emplace_back(order, std::move(r));
  return true;
}

// Flushed: progress lines must reach a log file or pipe when they are written, not at exit.
void print_line(const std::string& s) { std::cout << s << std::endl; }

}  // namespace oakink::cli

int main(int argc, char** argv) {
  CLI::App app{"oakink: hand-object interaction knowledge (Oak, Ink, Tink) in C++. Units: metres inside; "
               "outputs name their unit."};
  app.set_version_flag("--version", std::string("oakink ") + oakink::kVersion);
  app.require_subcommand(1);
  // Wherever a MANO_LEFT file is loaded (every --model): its shapedirs as manotorch reads
  // them (the OakInk data's convention) or as smplx does (docs/hand.md). Before or after the
  // command name.
  app.add_option_function<std::string>(
         "--left-shapedirs",
         [](const std::string& v) { oakink::hand::set_default_left_shapedirs(oakink::hand::parse_left_shapedirs(v)); },
         "Sign of a left MANO file's shapedirs[:, 0, :]: manotorch (default, the file's values, as OakInk's "
         "annotations) or smplx (negated)")
      ->check(CLI::IsMember({"manotorch", "smplx"}));
  app.fallthrough();
  auto entries = oakink::cli::CommandRegistry::entries();
  std::stable_sort(entries.begin(), entries.end(), [](auto& a, auto& b) { return a.first < b.first; });
  for (auto& [order, registrar] : entries) registrar(app);
  try {
    app.parse(argc, argv);
  } catch (const CLI::ParseError& e) {
    // --help / --version exit 0; every usage error (unknown flag, bad value) exits 2.
    return app.exit(e) == 0 ? 0 : 2;
  } catch (const oakink::Error& e) {
    std::cerr << "oakink: " << e.what() << "\n";
    return 1;
  } catch (const std::exception& e) {
    std::cerr << "oakink: unexpected error: " << e.what() << "\n";
    return 1;
  }
  return 0;
}
