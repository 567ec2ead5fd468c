#pragma once
// Contact heat maps (paper appendix): how often each object point is touched over a set of
// interactions, and a picture of it.
#include <string>
#include <vector>

#include "oakink/geom/mesh.hpp"
#include "oakink/ink/contact.hpp"
#include "oakink/render/image.hpp"

namespace oakink::ink {

// Per point, the share of maps in which it is in contact (region >= 0 and contactness at least
// min_contactness), in [0, 1]. \pre at least one map, all of the same size
std::vector<double> contact_frequency(const std::vector<ContactMap>& maps, double min_contactness = 0);
// The contactness from which a point counts as touched in the heat maps of the report and of
// `oakink ink heatmap`: with the paper's 25 mm radius, 0.8 is about 5 mm from the hand (the
// metrics' contact threshold); every point within 25 mm of an anchor would paint most of a
// small object.
inline constexpr double kTouchContactness = 0.8;
// Per point, the mean contactness over the maps, in [0, 1]. \pre as contact_frequency
std::vector<double> mean_contactness(const std::vector<ContactMap>& maps);

// Contact frequency of `interactions` on `object` (its canonical-frame mesh); interactions
// on other objects are an error (InvalidInputError naming the id). \pre non-empty list
std::vector<double> object_contact_frequency(const HandLayers& layers, const std::vector<Interaction>& interactions,
                                             const geom::Mesh& object, const ContactOptions& options = {});

struct HeatmapRenderOptions {
  int size_px = 384;          // each view is size_px x size_px
  int views = 4;              // orbit views around the z-up object
  double elevation_deg = 25;
  bool shading = true;        // false: unlit colours (exact colormap values, for checks)
  std::string caption;        // written above the views when not empty
};

// The object coloured by `values` (#V in [0, 1]) through render::Colormap::Contact with a
// fixed 0..1 range (light grey = never touched, dark red = always touched).
// \pre values.size() == #V, object non-empty
render::Image render_heatmap(const geom::Mesh& object, const std::vector<double>& values,
                             const HeatmapRenderOptions& options = {});
// render_heatmap then write_png; throws IOError naming the file.
void write_heatmap_png(const std::string& path, const geom::Mesh& object, const std::vector<double>& values,
                       const HeatmapRenderOptions& options = {});

}  // namespace oakink::ink
