#pragma once
// Pictures of fits over the views: the view's image (colour when there is one, else the
// mask in grey), the 2D labels as dots (blue, brightness = confidence), the ground-truth
// skeleton in green and the fitted one in red, the fitted hand's vertices as small dots.
#include <string>
#include <vector>

#include "oakink/annotate/camera.hpp"
#include "oakink/annotate/io.hpp"
#include "oakink/hand/layer.hpp"
#include "oakink/render/image.hpp"

namespace oakink::annotate {

// Straight line / filled disc in `color`, clipped to the image (RGB images).
void draw_line(render::Image& image, Vec2 a, Vec2 b, const render::Color& color, int thickness = 1);
void draw_disc(render::Image& image, Vec2 c, double radius_px, const render::Color& color);

struct OverlayLayers {
  const hand::Mat21x3* truth = nullptr;  // world joints
  const hand::Mat21x3* fit = nullptr;
  const hand::RowMatXd* fit_verts = nullptr;
  const HandKeypoints* labels = nullptr;
};
// One view: `base` (RGB or grey, the camera's size) with the layers drawn in the camera.
render::Image overlay_view(const CaptureCamera& camera, const render::Image& base, const OverlayLayers& layers);

}  // namespace oakink::annotate

namespace oakink::annotate {
// The window of `image` centred on `centre` with half-height half_px (px) and the aspect of
// out_w x out_h, scaled to out_w x out_h (nearest; outside the image: white).
render::Image crop_zoom(const render::Image& image, Vec2 centre, double half_px, int out_w, int out_h);
}  // namespace oakink::annotate
