// `oakink serve`: the repository in a local web viewer, with the perceptual review
// (docs/serve.md).
#include <atomic>
#include <chrono>
#include <csignal>
#include <thread>

#include "commands.hpp"
#include "oakink/core/errors.hpp"
#include "oakink/repo/store.hpp"
#include "oakink/serve/server.hpp"

namespace oakink::cli {
namespace {

struct ServeArgs {
  std::string repo = repo::default_repository_dir();
  std::string host = "127.0.0.1";
  int port = 8080;
  std::string review;
  std::string model;
  std::string web;
  int cache_mb = 256;
};

std::atomic<bool> g_stop{false};
extern "C" void on_signal(int) { g_stop = true; }

bool is_loopback(const std::string& host) {
  return host == "127.0.0.1" || host == "localhost" || host == "::1" || host.rfind("127.", 0) == 0;
}

void run_serve(const ServeArgs& a) {
  serve::ApiOptions ao;
  ao.repo_dir = a.repo;
  ao.reviewer = a.review;
  ao.model = a.model;
  ao.cache_bytes = std::size_t(a.cache_mb) << 20;
  serve::Api api(ao);
  const std::string web_dir = a.web.empty() ? serve::default_web_dir("/proc/self/exe") : a.web;
  const serve::WebRoot web(web_dir);
  serve::ServerOptions so;
  so.host = a.host;
  so.port = a.port;
  serve::Server server(api, &web, so);
  const int port = server.bind();
  std::signal(SIGINT, on_signal);
  std::signal(SIGTERM, on_signal);
  std::thread watcher([&] {
    while (!g_stop) std::this_thread::sleep_for(std::chrono::milliseconds(100));
    server.stop();
  });
  const std::string host = a.host.find(':') != std::string::npos ? "[" + a.host + "]" : a.host;
  print_line("oakink serve: http://" + host + ":" + std::to_string(port) + "/");
  print_line("  repository " + a.repo + ", hand model " + api.model_spec() + ", web app " + web_dir + " (" +
             std::to_string(web.files()) + " files)");
  print_line(a.review.empty() ? "  read-only (--review NAME to vote and rate)"
                              : "  review mode as '" + a.review + "': votes and ratings are stored in the repository");
  print_line(is_loopback(a.host) ? "  bound to " + a.host + " only: other machines cannot reach it (--host 0.0.0.0 to share)"
                                 : "  bound to " + a.host + ": anyone who can reach this machine can read the repository" +
                                       (a.review.empty() ? std::string() : " and vote as '" + a.review + "'"));
  print_line("  Ctrl-C stops it");
  server.run();
  g_stop = true;
  watcher.join();
  print_line("oakink serve: stopped after " + std::to_string(server.requests()) + " requests");
}

void add_serve_command(CLI::App& app) {
  static ServeArgs args;
  auto* cmd = app.add_subcommand("serve", "Browse the repository in a web browser (3D views, filters, heat maps) and "
                                          "review it (--review NAME)");
  cmd->add_option("--repo", args.repo, "Repository directory");
  cmd->add_option("--port", args.port, "TCP port (0: any free port, printed)")->check(CLI::Range(0, 65535));
  cmd->add_option("--host", args.host, "Address to bind (default 127.0.0.1: this machine only)");
  cmd->add_option("--review", args.review,
                  "Review as NAME: the survey's 1-5 ratings and accept / reject votes are stored (else read-only)");
  cmd->add_option("--model", args.model,
                  "Hand model for the hand meshes (default: the one the repository was built with, else open)");
  cmd->add_option("--web", args.web, "Folder of the built web app (default: web/ beside the program)");
  cmd->add_option("--cache-mb", args.cache_mb, "Memory for cached meshes and pictures (MiB)")->check(CLI::Range(16, 65536));
  cmd->callback([] { run_serve(args); });
}

}  // namespace

OAKINK_REGISTER_COMMANDS(95, add_serve_command);

}  // namespace oakink::cli
