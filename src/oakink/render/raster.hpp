#pragma once
// Z-buffer rasteriser for triangle meshes: shaded colour pictures, depth maps, silhouettes
// and per-pixel face ids. Cameras follow camera.hpp (OpenCV axes; pixel (u, v) sampled at
// (u + 0.5, v + 0.5)). Coverage uses a top-left fill rule, so meshes that share edges
// have neither gaps nor double coverage; triangles are clipped at the near plane
// z_c = near_m, so cameras inside or behind geometry are fine. No back-face culling.
#include <limits>
#include <vector>

#include "oakink/geom/mesh.hpp"
#include "oakink/render/camera.hpp"
#include "oakink/render/color.hpp"
#include "oakink/render/image.hpp"

namespace oakink::render {

// How a scene object is coloured.
enum class Coloring {
  Auto,     // Label if labels are present, else Vertex if colors are, else Uniform
  Uniform,  // SceneObject::color everywhere
  Vertex,   // mesh.colors interpolated (perspective-correct)
  Label,    // palette_color(label) of the face's nearest vertex (crisp part boundaries)
  Scalar,   // SceneObject::scalar interpolated, then mapped through the colormap
  Normal,   // world-space unit normal n mapped to (n + 1) / 2
};

// One mesh of a scene. The mesh is not copied: it must outlive the render calls.
struct SceneObject {
  const geom::Mesh* mesh = nullptr;
  Coloring coloring = Coloring::Auto;
  Color color = Color(0.75f, 0.75f, 0.75f);  // Uniform (and the Auto fallback)
  std::vector<double> scalar;                // Scalar: #V values
  Colormap colormap = Colormap::Viridis;
  double scalar_min = std::numeric_limits<double>::quiet_NaN();  // NaN: min of scalar
  double scalar_max = std::numeric_limits<double>::quiet_NaN();  // NaN: max of scalar
};

struct Scene {
  std::vector<SceneObject> objects;
  // Appends an object for `mesh` (kept by pointer) and returns it for further settings
  // (the reference is valid until the next add).
  SceneObject& add(const geom::Mesh& mesh, Coloring coloring = Coloring::Auto);
  // Pointers to the meshes, in order (for bounding_sphere).
  std::vector<const geom::Mesh*> meshes() const;
};

struct RenderOptions {
  Color background = Color(1, 1, 1);
  int supersample = 1;          // anti-aliasing: render at N x N samples per pixel, box-filter (1 = off)
  bool alpha = false;           // RGBA output, alpha = covered fraction of the pixel
  bool shading = true;          // Lambert headlight shading; false: unlit colours (label maps)
  double ambient = 0.3;         // shade = ambient + diffuse * |cos(normal, direction to eye)|
  double diffuse = 0.7;
  bool two_sided = true;        // light back faces too (open scans); false: back faces get ambient only
  bool smooth_normals = true;   // interpolate vertex normals (mesh.N, else computed); false: face normals
  double near_m = 1e-3;         // near clipping plane z_c (m)
};

// Per-pixel result of the visibility pass, sampled at pixel centres.
struct GeometryBuffers {
  int width = 0, height = 0;
  DepthMap depth;              // camera z (m), 0 = empty
  std::vector<int> object;     // index into Scene::objects, -1 = empty (height * width)
  std::vector<int> face;       // face index in that object's mesh, -1 = empty
  std::vector<float> bary1, bary2;  // perspective-correct barycentrics of face corners 1 and 2
};

// Visibility pass: nearest surface per pixel centre. \pre every object's mesh is non-null
// with valid indices (validate()).
GeometryBuffers render_geometry(const Scene& scene, const Camera& camera, double near_m = 1e-3);
// Camera-space depth z (m) per pixel centre; 0 = empty.
DepthMap render_depth(const Scene& scene, const Camera& camera, double near_m = 1e-3);
// Binary silhouette: 1-channel image, 255 where a pixel centre sees a surface, else 0.
Image render_mask(const Scene& scene, const Camera& camera, double near_m = 1e-3);
// Shaded colour picture (RGB, or RGBA with options.alpha) of size camera.intrinsics.
// \pre per-object attributes match the meshes (colors / labels / scalar #V rows) when used.
// Single-threaded and free of global state: render several views from several threads.
Image render(const Scene& scene, const Camera& camera, const RenderOptions& options = {});

}  // namespace oakink::render
