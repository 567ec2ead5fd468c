#pragma once
// `oakink serve`: the API (api.hpp) and the web app (web_root.hpp) over HTTP, with
// cpp-httplib from Debian (libcpp-httplib-dev: a small, maintained, threaded HTTP/1.1 server
// with URL decoding, keep-alive and request limits; private to this module).
#include <cstddef>
#include <memory>
#include <string>

#include "oakink/serve/api.hpp"
#include "oakink/serve/web_root.hpp"

namespace oakink::serve {

struct ServerOptions {
  std::string host = "127.0.0.1";  // loopback only unless told otherwise
  int port = 8080;                 // 0: any free port (bind() tells which)
  std::size_t max_body_bytes = 64 * 1024;  // larger request bodies: 413
};

class Server {
 public:
  // `web` may be null (API only: "/" answers 404 with a sentence).
  Server(Api& api, const WebRoot* web, ServerOptions options = {});
  ~Server();
  Server(const Server&) = delete;
  Server& operator=(const Server&) = delete;

  // Binds the socket; returns the port. Throws IOError naming host and port when it cannot.
  int bind();
  // Serves until stop() (from another thread or a signal watcher). \pre bind()
  void run();
  void stop();
  // Requests answered so far.
  std::size_t requests() const;

 private:
  struct Impl;
  std::unique_ptr<Impl> impl_;
};

}  // namespace oakink::serve
