#pragma once
// The opening of a loop-shaped part: the hole of a mug's or a teapot's handle, that fingers go
// through when the object is used (paper Sec. 3.2: "use" of a mug takes it by the handle;
// the OakInk captures put the index and middle fingers through it, issue 18).
//
// Found from the geometry alone, for any part:
//   1. the part's plane: the centre of its vertices and the direction of their least spread
//      (a torus arc's axis);
//   2. a candidate centre in that plane, outside the object, from which rays in the plane hit
//      the object (the part, or the body that closes the loop) in every direction within
//      `reach_m`; the centre is moved to the middle of those hits and tested again;
//   3. the inner face: the part's vertices that face the centre (their normal within 60 degrees
//      of the in-plane direction towards it) and lie at most `inner_beyond_m` beyond the farthest hit.
// A solid part (a knife's handle), an open arc, or a hole narrower than `min_radius_m` has none.
#include <vector>

#include "oakink/geom/mesh.hpp"
#include "oakink/oak/object.hpp"

namespace oakink::oak {

struct ApertureOptions {
  int rays = 16;               // in-plane directions tested
  double reach_m = 0.06;       // a ray must hit the object within this distance
  double min_radius_m = 0.006; // the nearest hit at least this far from the centre
  double inner_beyond_m = 0.012;  // inner-face vertices at most this far beyond the farthest hit
};

struct Aperture {
  bool found = false;
  geom::Vec3 centre = geom::Vec3::Zero();  // middle of the opening (m, object frame)
  geom::Vec3 axis = geom::Vec3::UnitZ();   // unit normal of the loop's plane: the way through
  double radius_m = 0;                     // nearest object surface in the plane from the centre
  double extent_m = 0;                     // farthest in-plane hit from the centre
  double span_m = 0;                       // widest across: max over opposite rays of their sum
  geom::Vec3 u = geom::Vec3::UnitX();      // in-plane unit direction of ray 0 (v = axis x u)
  std::vector<double> rim_m;               // distance of the object along ray k (angle 2 pi k / rays)
  std::vector<int> inner_vertices;         // part vertices facing the opening, sorted
};

// The opening of object.parts[part], if it has one. \pre 0 <= part < parts.size()
Aperture part_aperture(const Object& object, int part, const ApertureOptions& options = {});

// Whether the segment a-b passes through the opening: it crosses the loop's plane at a point
// inside the rim (the hit distance at its angle, interpolated between rays, less `margin_m`).
// False when the aperture was not found.
bool passes_through(const Aperture& aperture, const geom::Vec3& a, const geom::Vec3& b, double margin_m = 0.0);

}  // namespace oakink::oak
