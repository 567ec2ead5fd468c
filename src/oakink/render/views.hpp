#pragma once
// Several views of one scene tiled into one picture, with captions.
#include <string>
#include <vector>

#include "oakink/geom/mesh.hpp"
#include "oakink/render/raster.hpp"

namespace oakink::render {

// Renders `scene` from every camera and tiles the pictures in `columns` columns (0:
// ceil(sqrt(#cameras))) separated by gap_px of background. titles[i], when given and not
// empty, is written in the top-left corner of view i. \pre at least one camera; titles
// empty or one per camera.
Image render_views(const Scene& scene, const std::vector<Camera>& cameras, const RenderOptions& options = {},
                   const std::vector<std::string>& titles = {}, int columns = 0, int gap_px = 2);

// A copy of `image` with a band of `background` above it holding `caption` (one or more
// lines) in `color`, at a font scale chosen from the image width unless scale > 0.
Image add_caption(const Image& image, const std::string& caption, const Color& color = Color(0, 0, 0),
                  const Color& background = Color(1, 1, 1), int scale = 0);

// The colour of hands in pictures of grasps.
extern const Color kSkin;

// One view (size x size px, 40 degree field of view, framed on the bounding sphere) of an
// object, coloured by part when it has labels, with a hand in kSkin when given; the caption
// (one or more lines) under it when not empty.
Image hand_object_view(const geom::Mesh& object, const geom::Mesh* hand, int size, const std::string& caption = "",
                       double azimuth_deg = 30, double elevation_deg = 25);
// Two views of the same scene, one above the other: from the front (azimuth 30 degrees) and
// from behind (210 degrees), so what one view hides (fingers behind the object) the other
// shows. The caption goes under the first.
Image hand_object_two_views(const geom::Mesh& object, const geom::Mesh* hand, int size, const std::string& caption = "");

// The colour of the giver's hand in pictures of handovers (the receiver's is kSkin).
extern const Color kGiverSkin;
// A handover in two views as hand_object_two_views: the object, the giver's hand in
// kGiverSkin and the receiver's in kSkin (either may be null).
Image handover_two_views(const geom::Mesh& object, const geom::Mesh* giver, const geom::Mesh* receiver, int size,
                         const std::string& caption = "");

}  // namespace oakink::render
