#pragma once
// The procedural object library: per category a parametric implicit design (smooth unions of
// primitives, cavities by subtraction) whose shape parameters are drawn deterministically from a
// seed; meshed watertight with per-vertex part labels and phrases; real sizes in metres, centred
// on the bounding box (OakInk canonical frame).
#include <cstdint>
#include <map>
#include <string>
#include <vector>

#include "oakink/oak/implicit.hpp"
#include "oakink/oak/object.hpp"

namespace oakink::oak {

struct PartSpec {
  std::string name;
  std::vector<std::string> phrases;  // canonical phrases
};

// A drawn instance before meshing.
struct Design {
  std::string category;
  ImplicitPtr shape;              // FieldSample::part indexes `parts`
  std::vector<PartSpec> parts;
  MeshingOptions meshing;         // category defaults (target vertices, thinnest feature)
  std::map<std::string, double> params;  // the drawn shape parameters (m, rad)
};

// Canonical names of the categories that have a generator, in taxonomy order.
std::vector<std::string> procedural_categories();
// Whether `category` (name or alias) has a generator.
bool has_generator(const std::string& category);
// Version tag of a category's generator, e.g. "oakink.procedural.mug/1" (stored as provenance).
std::string generator_name(const std::string& category);

// Draws the shape parameters from `seed` and builds the design. Same seed -> same design.
// Throws InvalidInputError for a category without a generator.
Design design_object(const std::string& category, std::uint64_t seed);

struct GenerateOptions {
  std::string id;           // default "proc-<slug>-<seed as 16 hex digits>"
  int target_vertices = 0;  // 0: the category default
};

// design_object() + mesh_implicit() + centring: source Procedural, parts from labels,
// provenance {generator, seed, params}.
Object generate_object(const std::string& category, std::uint64_t seed, const GenerateOptions& options = {},
                       MeshingReport* report = nullptr);

// The seed of the index-th instance of a category in a library built from base_seed
// (a hash, so categories and indices never share seeds).
std::uint64_t instance_seed(std::uint64_t base_seed, const std::string& category, int index);

}  // namespace oakink::oak
