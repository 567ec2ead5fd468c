#include "oakink/ink/heatmap.hpp"

#include "oakink/core/errors.hpp"
#include "oakink/render/render.hpp"

namespace oakink::ink {

namespace {

void check_maps(const std::vector<ContactMap>& maps, const char* what) {
  require(!maps.empty(), std::string(what) + ": no contact maps");
  for (const ContactMap& m : maps)
    require(m.size() == maps[0].size(), std::string(what) + ": contact maps of different sizes (" +
                                            std::to_string(m.size()) + " and " + std::to_string(maps[0].size()) +
                                            " points)");
}

}  // namespace

std::vector<double> contact_frequency(const std::vector<ContactMap>& maps, double min_contactness) {
  check_maps(maps, "contact_frequency");
  std::vector<double> f(size_t(maps[0].size()), 0.0);
  for (const ContactMap& m : maps)
    for (size_t p = 0; p < f.size(); ++p)
      if (m.region[p] >= 0 && m.contactness[p] >= min_contactness) f[p] += 1.0;
  for (double& v : f) v /= double(maps.size());
  return f;
}

std::vector<double> mean_contactness(const std::vector<ContactMap>& maps) {
  check_maps(maps, "mean_contactness");
  std::vector<double> f(size_t(maps[0].size()), 0.0);
  for (const ContactMap& m : maps)
    for (size_t p = 0; p < f.size(); ++p) f[p] += m.contactness[p];
  for (double& v : f) v /= double(maps.size());
  return f;
}

std::vector<double> object_contact_frequency(const HandLayers& layers, const std::vector<Interaction>& interactions,
                                             const geom::Mesh& object, const ContactOptions& options) {
  require(!interactions.empty(), "object_contact_frequency: no interactions");
  std::vector<ContactMap> maps;
  maps.reserve(interactions.size());
  for (const Interaction& i : interactions) {
    require(i.object_id == interactions[0].object_id,
            "object_contact_frequency: interaction '" + i.id + "' is on object '" + i.object_id + "', not '" +
                interactions[0].object_id + "'");
    maps.push_back(interaction_contact(layers, i, object, options));
  }
  return contact_frequency(maps);
}

render::Image render_heatmap(const geom::Mesh& object, const std::vector<double>& values,
                             const HeatmapRenderOptions& options) {
  require(!object.empty(), "render_heatmap: empty object mesh");
  require(values.size() == size_t(object.num_vertices()),
          "render_heatmap: " + std::to_string(values.size()) + " values for " +
              std::to_string(object.num_vertices()) + " vertices");
  require(options.size_px > 0 && options.views > 0, "render_heatmap: size_px and views must be positive");
  render::Scene scene;
  render::SceneObject& o = scene.add(object, render::Coloring::Scalar);
  o.scalar = values;
  o.colormap = render::Colormap::Contact;
  o.scalar_min = 0.0;
  o.scalar_max = 1.0;
  const render::Intrinsics K = render::intrinsics_from_fov(options.size_px, options.size_px, 40.0);
  const auto cameras =
      render::orbit_cameras(K, render::bounding_sphere(scene.meshes()), options.views, options.elevation_deg);
  render::RenderOptions ro;
  ro.shading = options.shading;
  render::Image image = render::render_views(scene, cameras, ro);
  if (!options.caption.empty()) image = render::add_caption(image, options.caption);
  return image;
}

void write_heatmap_png(const std::string& path, const geom::Mesh& object, const std::vector<double>& values,
                       const HeatmapRenderOptions& options) {
  render::write_png(path, render_heatmap(object, values, options));
}

}  // namespace oakink::ink
