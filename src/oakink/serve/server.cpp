// cpp-httplib glue (server.hpp): every request becomes a serve::Request for the API or a
// file of the web app.
#include "oakink/serve/server.hpp"

#include <httplib.h>
#include <netinet/in.h>
#include <netinet/tcp.h>
#include <sys/socket.h>

#include <atomic>
#include <iostream>

#include "oakink/core/errors.hpp"

namespace oakink::serve {

struct Server::Impl {
  Api& api;
  const WebRoot* web;
  ServerOptions options;
  httplib::Server http;
  int port = -1;
  std::atomic<std::size_t> requests{0};

  Impl(Api& a, const WebRoot* w, ServerOptions o) : api(a), web(w), options(std::move(o)) {}

  static void send(const Response& r, httplib::Response& out) {
    out.status = r.status;
    if (!r.etag.empty()) out.set_header("ETag", r.etag);
    if (!r.cache_control.empty()) out.set_header("Cache-Control", r.cache_control);
    out.set_header("X-Content-Type-Options", "nosniff");
    if (r.status == 304) return;
    out.set_content(r.body, r.content_type.empty() ? "application/octet-stream" : r.content_type);
  }

  void answer(const httplib::Request& in, httplib::Response& out) {
    ++requests;
    Request r;
    r.method = in.method;
    r.path = in.path;
    for (const auto& [k, v] : in.params) r.params.emplace(k, v);
    r.body = in.body;
    r.content_type = in.get_header_value("Content-Type");
    r.if_none_match = in.get_header_value("If-None-Match");
    if (r.path.rfind("/api/", 0) == 0 || r.path == "/api") {
      const Response res = api.handle(r);
      if (res.status >= 500) std::cerr << "oakink serve: " << r.method << " " << r.path << ": " << res.body << "\n";
      send(res, out);
      return;
    }
    if (r.method != "GET" && r.method != "HEAD") {
      send(error_response(405, r.method + " is not answered at " + r.path.substr(0, 200)), out);
      return;
    }
    if (web)
      if (auto file = web->get(r.path, r.if_none_match)) {
        send(*file, out);
        return;
      }
    send(error_response(404, web ? "no such file in the web app: " + r.path.substr(0, 200)
                                 : "this server answers the API only (/api/...); the web app was not found"),
         out);
  }
};

Server::Server(Api& api, const WebRoot* web, ServerOptions options)
    : impl_(std::make_unique<Impl>(api, web, std::move(options))) {
  auto& http = impl_->http;
  // SO_REUSEADDR only: a restarted server can take its port at once, but a second server on
  // a port in use fails to bind (the library's default, SO_REUSEPORT, lets both listen and
  // share the requests). TCP_NODELAY (inherited by the accepted connections): the headers and
  // the body go out as separate writes, and Nagle's algorithm held the body back for the
  // client's delayed ACK, 40 ms on every answer over a kept-alive connection.
  http.set_socket_options([](socket_t sock) {
    int yes = 1;
    setsockopt(sock, SOL_SOCKET, SO_REUSEADDR, &yes, sizeof yes);
    setsockopt(sock, IPPROTO_TCP, TCP_NODELAY, &yes, sizeof yes);
  });
  http.set_payload_max_length(impl_->options.max_body_bytes);
  auto handler = [this](const httplib::Request& in, httplib::Response& out) { impl_->answer(in, out); };
  http.Get(".*", handler);
  http.Post(".*", handler);
  http.Put(".*", handler);
  http.Delete(".*", handler);
  http.Patch(".*", handler);
  http.set_exception_handler([](const httplib::Request&, httplib::Response& out, std::exception_ptr ep) {
    std::string what = "unknown error";
    try {
      std::rethrow_exception(ep);
    } catch (const std::exception& e) {
      what = e.what();
    } catch (...) {
    }
    Impl::send(error_response(500, "internal error: " + what), out);
  });
  // Refusals made by the library itself (413 payload too large, 414 URI too long, 400
  // malformed) get a JSON body as every other refusal.
  http.set_error_handler([](const httplib::Request&, httplib::Response& out) {
    if (out.body.empty()) {
      const std::string text = out.status == 413   ? "the request body is too large"
                               : out.status == 414 ? "the request line is too long"
                               : out.status == 400 ? "malformed request"
                                                   : "refused";
      out.set_content(nlohmann::json({{"error", text}}).dump(), "application/json");
    }
  });
}

Server::~Server() { stop(); }

int Server::bind() {
  auto& o = impl_->options;
  const int port = o.port == 0 ? impl_->http.bind_to_any_port(o.host) : (impl_->http.bind_to_port(o.host, o.port) ? o.port : -1);
  if (port < 0)
    throw IOError("cannot listen on " + o.host + ":" + std::to_string(o.port) +
                  " (in use, or not an address of this machine); choose another with --port / --host");
  impl_->port = port;
  return port;
}

void Server::run() {
  require(impl_->port >= 0, "Server::run: bind() first");
  impl_->http.listen_after_bind();
}

void Server::stop() {
  if (impl_->http.is_running()) impl_->http.stop();
}

std::size_t Server::requests() const { return impl_->requests; }

}  // namespace oakink::serve
