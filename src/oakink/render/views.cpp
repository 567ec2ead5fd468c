#include "oakink/render/views.hpp"

#include <algorithm>

#include "oakink/core/errors.hpp"
#include "oakink/render/camera.hpp"
#include "oakink/render/image.hpp"
#include "oakink/render/text.hpp"

namespace oakink::render {

namespace {
int auto_scale(int width) { return std::clamp(width / 256, 1, 4); }
// Black on light backgrounds, white on dark ones.
Color ink_for(const Color& background) {
  const float luma = 0.299f * background[0] + 0.587f * background[1] + 0.114f * background[2];
  return luma > 0.5f ? Color(0.1f, 0.1f, 0.1f) : Color(0.95f, 0.95f, 0.95f);
}
}  // namespace

Image render_views(const Scene& scene, const std::vector<Camera>& cameras, const RenderOptions& options,
                   const std::vector<std::string>& titles, int columns, int gap_px) {
  require(!cameras.empty(), "render_views: no cameras given");
  require(titles.empty() || titles.size() == cameras.size(),
          "render_views: " + std::to_string(titles.size()) + " titles for " + std::to_string(cameras.size()) +
              " cameras");
  std::vector<Image> views;
  views.reserve(cameras.size());
  for (std::size_t i = 0; i < cameras.size(); ++i) {
    Image view = render(scene, cameras[i], options);
    if (!titles.empty() && !titles[i].empty()) {
      const int scale = auto_scale(view.width);
      draw_text(view, 4 * scale, 4 * scale, titles[i], ink_for(options.background), scale);
    }
    views.push_back(std::move(view));
  }
  return tile(views, columns, options.background, gap_px);
}

Image add_caption(const Image& image, const std::string& caption, const Color& color, const Color& background,
                  int scale) {
  if (scale <= 0) scale = auto_scale(image.width);
  const int pad = 3 * scale;
  const int band = text_height(caption, scale) + 2 * pad;
  Image out = Image::filled(std::max(image.width, text_width(caption, scale) + 2 * pad), image.height + band,
                            background, image.channels == 4 ? 4 : 3);
  draw_text(out, pad, pad, caption, color, scale);
  paste(out, image, 0, band);
  return out;
}

const Color kSkin(0.93f, 0.76f, 0.64f);

const Color kGiverSkin(0.55f, 0.66f, 0.85f);

namespace {
// The object coloured by part, and hands in their colours, from one orbit view.
Image hands_object_view(const geom::Mesh& object, const std::vector<std::pair<const geom::Mesh*, Color>>& hands, int size,
                        const std::string& caption, double azimuth_deg, double elevation_deg) {
  Scene scene;
  scene.add(object, object.labels.empty() ? Coloring::Uniform : Coloring::Label);
  for (const auto& [hand, color] : hands)
    if (hand) scene.add(*hand, Coloring::Uniform).color = color;
  const Intrinsics K = intrinsics_from_fov(size, size, 40.0);
  const Camera cam = orbit_camera(K, bounding_sphere(scene.meshes()), azimuth_deg, elevation_deg);
  RenderOptions ro;
  ro.supersample = 2;
  Image img = render(scene, cam, ro);
  return caption.empty() ? img : add_caption(img, caption, Color(0, 0, 0), Color(1, 1, 1), 1);
}
}  // namespace

Image handover_two_views(const geom::Mesh& object, const geom::Mesh* giver, const geom::Mesh* receiver, int size,
                         const std::string& caption) {
  const std::vector<std::pair<const geom::Mesh*, Color>> hands{{giver, kGiverSkin}, {receiver, kSkin}};
  return tile({hands_object_view(object, hands, size, caption, 30, 25), hands_object_view(object, hands, size, "", 210, 25)},
              1, Color(1, 1, 1), 2);
}

Image hand_object_view(const geom::Mesh& object, const geom::Mesh* hand, int size, const std::string& caption,
                       double azimuth_deg, double elevation_deg) {
  return hands_object_view(object, {{hand, kSkin}}, size, caption, azimuth_deg, elevation_deg);
}

Image hand_object_two_views(const geom::Mesh& object, const geom::Mesh* hand, int size, const std::string& caption) {
  return tile({hand_object_view(object, hand, size, caption, 30), hand_object_view(object, hand, size, "", 210)}, 1,
              Color(1, 1, 1), 2);
}

}  // namespace oakink::render
