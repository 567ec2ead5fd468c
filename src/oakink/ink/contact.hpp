#pragma once
// Contact regions and contactness on the object (paper section 3.2, FACTS.md section 3):
// for every object point (mesh vertex or surface sample) the hand region (0..16, -1 none)
// in contact and its contactness in [0, 1]. Two definitions, one API:
//   Paper: a point gets the region of an anchor within 25 mm; for each anchor, contactness
//          is 1 at its closest object point and falls linearly to 0 at 25 mm; a point
//          near several anchors keeps the largest value (ties: the nearer anchor).
//   Tink:  hand vertices within 20 mm whose outward normal is within 30 degrees of the
//          hand-to-point direction (at most the 32 nearest) decide contact; the region is
//          their mode weighted by (20 mm - d); contactness is the anchor elasticity
//          0.5 cos(pi d / 45 mm) + 0.5 (d = distance to the region's nearest anchor,
//          clamped at 45 mm), floored at 0.1. (Tink keeps one elasticity per anchor of the
//          region; the nearest anchor's is the largest of them.)
// docs/ink.md compares the two.
#include <array>
#include <vector>

#include "oakink/geom/mesh.hpp"
#include "oakink/hand/layer.hpp"
#include "oakink/hand/regions.hpp"
#include "oakink/ink/posed_hand.hpp"

namespace oakink::ink {

enum class ContactMethod { Paper, Tink };

struct ContactOptions {
  ContactMethod method = ContactMethod::Paper;
  // Paper.
  double anchor_radius_m = 0.025;
  // true: contactness = (r - d) / (r - d_closest), 1 at the anchor's closest point (the
  // paper's wording); false: 1 - d / r (1 only where the anchor touches).
  bool relative_to_closest = true;
  // Tink.
  double tink_radius_m = 0.020;
  double tink_cone_deg = 30;
  int tink_neighbours = 32;
  double tink_elasticity_range_m = 0.045;
  double tink_elasticity_floor = 0.1;
  // Hand vertices that take part (Tink uses the palmar side only, manotorch's
  // hand_palm_full.txt for MANO); empty = all vertices.
  std::vector<int> tink_hand_vertices;
};

// Contact of one hand on one object: arrays of #P (the object points given).
struct ContactMap {
  std::vector<int> region;           // hand region 0..16 in contact, -1 for none
  std::vector<double> contactness;   // [0, 1]; 0 where region == -1
  std::vector<int> anchor;           // the anchor that decided (nearest of the region for Tink), -1 none
  std::vector<double> anchor_distance_m;  // distance to that anchor (m), +inf for none

  int size() const { return int(region.size()); }
  int num_in_contact() const;
  // Points in contact per region.
  std::array<int, hand::kNumRegions> region_counts() const;
  // Regions with at least one point in contact, ascending.
  std::vector<int> regions_in_contact() const;
};

// Paper definition. points: #P x 3 (m); anchors: 32 x 3 (m), row i of region
// hand::anchor_region(i). \pre 32 anchor rows; finite input.
ContactMap paper_contact(const geom::MatX3d& points, const geom::MatX3d& anchors, const ContactOptions& options = {});

// Tink definition. hand_verts / hand_normals: #H x 3 (unit outward normals), hand_regions:
// #H ids in 0..16, anchors: 32 x 3. \pre consistent sizes.
ContactMap tink_contact(const geom::MatX3d& points, const geom::MatX3d& hand_verts, const geom::MatX3d& hand_normals,
                        const std::vector<int>& hand_regions, const geom::MatX3d& anchors,
                        const ContactOptions& options = {});

// Posed hand (#V x 3 vertices of `model`) on object points, with options.method.
// \pre the model has 32 anchors; Tink also needs model.vertex_regions.
ContactMap compute_contact(const hand::HandModel& model, const hand::RowMatXd& hand_verts, const geom::MatX3d& points,
                           const ContactOptions& options = {});

// An interaction's contact on the object's vertices (object mesh in its canonical frame,
// the frame of the hand parameters).
ContactMap interaction_contact(const HandLayers& layers, const Interaction& interaction, const geom::Mesh& object,
                               const ContactOptions& options = {});

}  // namespace oakink::ink
