#pragma once
// The requests and answers of the viewer's API, independent of the HTTP library: the server
// (server.hpp) turns cpp-httplib's requests into these and back, and the tests call the API
// with them directly.
#include <map>
#include <nlohmann/json.hpp>
#include <stdexcept>
#include <string>

namespace oakink::serve {

struct Request {
  std::string method = "GET";  // "GET", "POST", ...
  std::string path;            // URL-decoded, without the query: "/api/interactions"
  std::multimap<std::string, std::string> params;  // URL-decoded query parameters
  std::string body;
  std::string content_type;   // of the body, e.g. "application/json"
  std::string if_none_match;  // the If-None-Match header ("" when absent)

  // The parameter's first value, or `fallback` when absent.
  std::string param(const std::string& key, const std::string& fallback = {}) const;
  bool has(const std::string& key) const { return params.count(key) > 0; }
};

struct Response {
  int status = 200;
  std::string content_type = "application/json";
  std::string body;
  std::string etag;           // quoted, e.g. "\"3f2a...\""; empty: none
  std::string cache_control;  // empty: none
};

// A refusal with its HTTP status (400 malformed, 403 read-only, 404 unknown id, ...): the API
// answers it as {"error": message} with that status.
class HttpError : public std::runtime_error {
 public:
  HttpError(int status, const std::string& message) : std::runtime_error(message), status_(status) {}
  int status() const { return status_; }

 private:
  int status_;
};

Response json_response(const nlohmann::json& value, int status = 200);
Response error_response(int status, const std::string& message);
// A strong ETag of the body (MD5, quoted).
std::string etag_of(const std::string& body);

// Query-parameter helpers: HttpError 400 naming the parameter on a malformed value.
long long int_param(const Request& r, const std::string& key, long long fallback, long long min, long long max);
double number_param(const Request& r, const std::string& key);

}  // namespace oakink::serve
