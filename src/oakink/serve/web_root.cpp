// The web app's files in memory (web_root.hpp).
#include "oakink/serve/web_root.hpp"

#include <filesystem>

#include "oakink/core/errors.hpp"
#include "oakink/core/files.hpp"

namespace oakink::serve {

namespace fs = std::filesystem;

namespace {

std::string mime_type(const fs::path& p) {
  static const std::map<std::string, std::string> types = {
      {".html", "text/html; charset=utf-8"}, {".js", "text/javascript; charset=utf-8"},
      {".mjs", "text/javascript; charset=utf-8"}, {".css", "text/css; charset=utf-8"},
      {".json", "application/json"}, {".png", "image/png"}, {".svg", "image/svg+xml"},
      {".ico", "image/x-icon"}, {".txt", "text/plain; charset=utf-8"}, {".map", "application/json"}};
  const auto it = types.find(p.extension().string());
  return it == types.end() ? "application/octet-stream" : it->second;
}

}  // namespace

WebRoot::WebRoot(const std::string& dir) : dir_(dir) {
  std::error_code ec;
  if (!fs::is_directory(dir, ec))
    throw IOError("the web app folder '" + dir + "' does not exist: build it (cmake --build build --target oakink) "
                  "or name it with --web DIR");
  std::size_t bytes = 0;
  for (auto it = fs::recursive_directory_iterator(dir, fs::directory_options::none, ec);
       !ec && it != fs::recursive_directory_iterator(); it.increment(ec)) {
    if (!it->is_regular_file(ec)) continue;
    if (files_.size() >= 4096) throw IOError("the web app folder '" + dir + "' holds more than 4096 files");
    Response r;
    r.content_type = mime_type(it->path());
    r.body = read_file(it->path().string());
    bytes += r.body.size();
    if (bytes > (std::size_t(64) << 20)) throw IOError("the web app folder '" + dir + "' holds more than 64 MiB");
    r.etag = etag_of(r.body);
    r.cache_control = "no-cache";
    files_["/" + fs::relative(it->path(), dir).generic_string()] = std::move(r);
  }
  if (ec) throw IOError("cannot read the web app folder '" + dir + "': " + ec.message());
  if (!files_.count("/index.html")) throw IOError("the web app folder '" + dir + "' has no index.html");
}

std::optional<Response> WebRoot::get(const std::string& path, const std::string& if_none_match) const {
  const auto it = files_.find(path == "/" ? "/index.html" : path);
  if (it == files_.end()) return std::nullopt;
  if (!if_none_match.empty() && if_none_match == it->second.etag) {
    Response r;
    r.status = 304;
    r.content_type.clear();
    r.etag = it->second.etag;
    r.cache_control = it->second.cache_control;
    return r;
  }
  return it->second;
}

std::string default_web_dir(const std::string& program_path) {
  std::error_code ec;
  const fs::path exe = fs::canonical(program_path, ec);
  const fs::path beside = (ec ? fs::path(program_path) : exe).parent_path() / "web";
  return beside.string();
}

}  // namespace oakink::serve
