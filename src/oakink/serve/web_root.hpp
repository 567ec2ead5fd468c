#pragma once
// The built web app (index.html, the app's modules, three.js), read into memory once: a
// request names a file of that set or gets 404, so no path from a request reaches the file
// system.
#include <map>
#include <optional>
#include <string>

#include "oakink/serve/http.hpp"

namespace oakink::serve {

class WebRoot {
 public:
  // Reads every regular file under `dir` (at most 4096 files, 64 MiB in all; IOError naming
  // the folder otherwise, or when it is not a folder or has no index.html).
  explicit WebRoot(const std::string& dir);
  // The file at this URL path ("/" is "/index.html"), with its MIME type and ETag.
  std::optional<Response> get(const std::string& path, const std::string& if_none_match = {}) const;
  std::size_t files() const { return files_.size(); }
  const std::string& dir() const { return dir_; }

 private:
  std::string dir_;
  std::map<std::string, Response> files_;  // "/index.html" -> answer
};

// Where the built app is when no --web is given: `web/` beside the program, else the build
// folder's (the program's folder when it is the build folder).
std::string default_web_dir(const std::string& program_path);

}  // namespace oakink::serve
