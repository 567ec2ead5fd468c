#pragma once
// The JSON / binary API of `oakink serve` over one repository (docs/serve.md lists every
// route). It reads through a pool of read-only connections, so readers go on while a batch
// writes to the repository (WAL); with a reviewer name it also writes votes and survey
// ratings through one writable connection. Requests name objects and interactions by the
// store's ids only (query parameter `id`), so nothing a request says reaches the file system
// except through the store. Safe to call from many threads at once.
//
// Meshes go out as a compact little-endian binary ("application/octet-stream"):
//   char[4] "OAKM", uint32 vertex_count, uint32 face_count, uint32 flags (bit 0: labels),
//   float32 xyz[vertex_count][3] (m, the object's canonical frame), uint32 faces[face_count][3],
//   then, with bit 0, int32 labels[vertex_count] (part index, -1 none).
// Binary answers and pictures carry strong ETags and are cached (If-None-Match: 304).
#include <cstddef>
#include <memory>
#include <string>

#include "oakink/serve/http.hpp"

namespace oakink::serve {

struct ApiOptions {
  std::string repo_dir;
  // Non-empty: review mode as this reviewer (votes and survey ratings are stored); empty:
  // read-only, every write refused with 403.
  std::string reviewer;
  // Hand model spec (hand::model_from_spec); empty: the one the repository was built with
  // (its build options' "model"), else the open hand.
  std::string model;
  std::size_t cache_bytes = std::size_t(256) << 20;  // binary answers and pictures kept in memory
};

// The mesh binary above, for tests and tools.
std::string encode_mesh(const float* xyz, std::size_t vertex_count, const int* faces, std::size_t face_count,
                        const int* labels = nullptr);

class Api {
 public:
  // Opens the repository (read-only; writable as well in review mode, which migrates an older
  // schema). Throws ConsistencyError / IOError as repo::Repository::open.
  explicit Api(ApiOptions options);
  ~Api();
  Api(const Api&) = delete;
  Api& operator=(const Api&) = delete;

  // Answers one request; never throws (errors become 4xx / 5xx answers with {"error": ...}).
  Response handle(const Request& request);
  const ApiOptions& options() const;
  // The hand model spec in use (resolved from the repository when options().model is empty).
  std::string model_spec() const;

  struct Impl;

 private:
  std::unique_ptr<Impl> impl_;
};

}  // namespace oakink::serve
