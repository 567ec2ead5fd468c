#include "oakink/render/raster.hpp"

#include <algorithm>
#include <array>
#include <cmath>

#include "oakink/core/errors.hpp"

namespace oakink::render {

using Eigen::Vector3d;

SceneObject& Scene::add(const geom::Mesh& mesh, Coloring coloring) {
  SceneObject obj;
  obj.mesh = &mesh;
  obj.coloring = coloring;
  objects.push_back(std::move(obj));
  return objects.back();
}

std::vector<const geom::Mesh*> Scene::meshes() const {
  std::vector<const geom::Mesh*> out;
  for (const SceneObject& o : objects) out.push_back(o.mesh);
  return out;
}

namespace {

// A corner of a (possibly clipped) triangle in image space, with its barycentric
// coordinates in the original face, so that clipped pieces still report the original face.
struct Corner {
  double x, y;  // continuous image coordinates (px)
  double q;     // 1 / camera depth
  float bary[3];
};

// Edge function in a canonical orientation: the value for (a, b) is computed from the
// lexicographically smaller endpoint, so that the triangle on the other side of a shared
// edge evaluates exactly the negated number. With the top-left tie rule this makes
// coverage watertight without double hits.
struct Edge {
  double ax, ay, dx, dy, sign;
  bool include_zero;
  double operator()(double px, double py) const { return sign * (dx * (py - ay) - dy * (px - ax)); }
  bool covers(double value) const { return value > 0 || (value == 0 && include_zero); }
};

Edge make_edge(double x0, double y0, double x1, double y1) {
  Edge e;
  const bool forward = x0 < x1 || (x0 == x1 && y0 < y1);
  if (forward) {
    e.ax = x0, e.ay = y0, e.dx = x1 - x0, e.dy = y1 - y0, e.sign = 1;
  } else {
    e.ax = x1, e.ay = y1, e.dx = x0 - x1, e.dy = y0 - y1, e.sign = -1;
  }
  // Gradient of the (inside-positive) edge function: points into the triangle. Include
  // pixel centres exactly on "left" edges (interior towards +x) and "top" edges
  // (horizontal, interior towards +y, i.e. below in the picture).
  const double gx = -e.sign * e.dy, gy = e.sign * e.dx;
  e.include_zero = gx > 0 || (gx == 0 && gy > 0);
  return e;
}

// A triangle ready to scan: positively oriented corners, edges and its pixel range.
struct ScreenTriangle {
  Corner c[3];
  Edge e[3];  // e[k] is opposite corner k
  double inv_area;
  int object, face;
  int u0, u1, v0, v1;  // inclusive pixel range whose centres the bounding box holds
};

// Visibility samples for rows [v_begin, v_end) of the sampled image.
struct Samples {
  int width = 0, v_begin = 0, v_end = 0;
  std::vector<float> z, b1, b2;
  std::vector<int> object, face;
  void reset(int w, int vb, int ve) {
    width = w, v_begin = vb, v_end = ve;
    const std::size_t n = std::size_t(w) * (ve - vb);
    z.assign(n, std::numeric_limits<float>::infinity());
    object.assign(n, -1);
    face.assign(n, -1);
    b1.assign(n, 0.0f);
    b2.assign(n, 0.0f);
  }
};

// Clips and projects every face once; rows of the image can then be scanned in strips
// that stay in cache (supersampled pictures never need a full-size sample buffer).
class TriangleSetup {
 public:
  TriangleSetup(const Intrinsics& in, double near_m) : in_(in), near_(near_m) {}

  void add_object(int object_index, const geom::Mesh& mesh, const Camera& cam) {
    const int nv = mesh.num_vertices();
    tris_.reserve(tris_.size() + mesh.num_faces());
    cam_.resize(nv);
    for (int i = 0; i < nv; ++i) cam_[i] = cam.R * mesh.V.row(i).transpose() + cam.t;
    for (int f = 0; f < mesh.num_faces(); ++f) {
      const int ids[3] = {mesh.F(f, 0), mesh.F(f, 1), mesh.F(f, 2)};
      int inside = 0;
      for (int k = 0; k < 3; ++k) inside += cam_[ids[k]].z() >= near_;
      if (inside == 0) continue;
      if (inside == 3) {
        Corner c[3];
        for (int k = 0; k < 3; ++k) c[k] = corner(cam_[ids[k]], k);
        add(object_index, f, c[0], c[1], c[2]);
      } else {
        clip(object_index, f, ids);
      }
    }
  }

  std::vector<ScreenTriangle> take_triangles() { return std::move(tris_); }

 private:
  Corner corner(const Vector3d& p, int k) const {
    Corner c;
    c.x = in_.fx * p.x() / p.z() + in_.cx;
    c.y = in_.fy * p.y() / p.z() + in_.cy;
    c.q = 1.0 / p.z();
    c.bary[0] = c.bary[1] = c.bary[2] = 0.0f;
    if (k >= 0) c.bary[k] = 1.0f;
    return c;
  }

  // Sutherland-Hodgman against z >= near. Intersections are computed from the smaller
  // vertex id so that both faces sharing a clipped edge get the same point.
  void clip(int object_index, int f, const int ids[3]) {
    std::array<Corner, 4> poly;
    int n = 0;
    for (int k = 0; k < 3; ++k) {
      const int kn = (k + 1) % 3;
      const int a = ids[k], b = ids[kn];
      const bool a_in = cam_[a].z() >= near_, b_in = cam_[b].z() >= near_;
      if (a_in) poly[n++] = corner(cam_[a], k);
      if (a_in != b_in) {
        const bool swap = b < a;
        const int lo = swap ? b : a, hi = swap ? a : b, k_lo = swap ? kn : k, k_hi = swap ? k : kn;
        const double s = (near_ - cam_[lo].z()) / (cam_[hi].z() - cam_[lo].z());
        Vector3d p = cam_[lo] + s * (cam_[hi] - cam_[lo]);
        p.z() = near_;
        Corner c = corner(p, -1);
        c.bary[k_lo] = float(1 - s);
        c.bary[k_hi] = float(s);
        poly[n++] = c;
      }
    }
    for (int k = 1; k + 1 < n; ++k) add(object_index, f, poly[0], poly[k], poly[k + 1]);
  }

  void add(int object_index, int f, const Corner& a, const Corner& b, const Corner& c) {
    double area = (b.x - a.x) * (c.y - a.y) - (b.y - a.y) * (c.x - a.x);
    if (area == 0 || !std::isfinite(area)) return;
    ScreenTriangle t;
    t.c[0] = a;
    t.c[1] = area > 0 ? b : c;
    t.c[2] = area > 0 ? c : b;
    area = std::abs(area);
    const double min_x = std::min({a.x, b.x, c.x}), max_x = std::max({a.x, b.x, c.x});
    const double min_y = std::min({a.y, b.y, c.y}), max_y = std::max({a.y, b.y, c.y});
    // Pixel centres u + 0.5 inside [min_x, max_x], clamped to the image.
    t.u0 = int(std::max(0.0, std::ceil(min_x - 0.5)));
    t.u1 = int(std::min(double(in_.width - 1), std::floor(max_x - 0.5)));
    t.v0 = int(std::max(0.0, std::ceil(min_y - 0.5)));
    t.v1 = int(std::min(double(in_.height - 1), std::floor(max_y - 0.5)));
    if (t.u0 > t.u1 || t.v0 > t.v1) return;
    t.e[0] = make_edge(t.c[1].x, t.c[1].y, t.c[2].x, t.c[2].y);
    t.e[1] = make_edge(t.c[2].x, t.c[2].y, t.c[0].x, t.c[0].y);
    t.e[2] = make_edge(t.c[0].x, t.c[0].y, t.c[1].x, t.c[1].y);
    t.inv_area = 1.0 / area;
    t.object = object_index;
    t.face = f;
    tris_.push_back(t);
  }

  Intrinsics in_;
  double near_;
  std::vector<Vector3d> cam_;
  std::vector<ScreenTriangle> tris_;
};

// Depth-tested scan of the triangles over the rows of `out`.
void scan(const std::vector<ScreenTriangle>& tris, Samples& out) {
  for (const ScreenTriangle& t : tris) {
    const int v0 = std::max(t.v0, out.v_begin), v1 = std::min(t.v1, out.v_end - 1);
    if (v0 > v1) continue;
    const Corner &c0 = t.c[0], &c1 = t.c[1], &c2 = t.c[2];
    for (int v = v0; v <= v1; ++v) {
      const double py = v + 0.5;
      const std::size_t row = std::size_t(v - out.v_begin) * out.width;
      for (int u = t.u0; u <= t.u1; ++u) {
        const double px = u + 0.5;
        const double w0 = t.e[0](px, py);
        if (!t.e[0].covers(w0)) continue;
        const double w1 = t.e[1](px, py);
        if (!t.e[1].covers(w1)) continue;
        const double w2 = t.e[2](px, py);
        if (!t.e[2].covers(w2)) continue;
        // Screen-space weights -> perspective-correct ones via 1/z interpolation.
        const double p0 = w0 * c0.q, p1 = w1 * c1.q, p2 = w2 * c2.q;
        const double sum = p0 + p1 + p2;
        if (!(sum > 0)) continue;
        const float z = float(1.0 / (sum * t.inv_area));
        const std::size_t idx = row + u;
        if (!(z < out.z[idx])) continue;
        out.z[idx] = z;
        out.object[idx] = t.object;
        out.face[idx] = t.face;
        const double inv = 1.0 / sum;
        out.b1[idx] = float((p0 * c0.bary[1] + p1 * c1.bary[1] + p2 * c2.bary[1]) * inv);
        out.b2[idx] = float((p0 * c0.bary[2] + p1 * c1.bary[2] + p2 * c2.bary[2]) * inv);
      }
    }
  }
}

void check_scene(const Scene& scene, const Camera& camera, double near_m) {
  require(camera.intrinsics.width > 0 && camera.intrinsics.height > 0, "render: image size must be positive");
  require(camera.intrinsics.fx > 0 && camera.intrinsics.fy > 0, "render: focal lengths must be positive");
  require(near_m > 0, "render: near_m must be positive");
  require(camera.R.allFinite() && camera.t.allFinite(), "render: camera pose must be finite");
  for (std::size_t i = 0; i < scene.objects.size(); ++i) {
    const geom::Mesh* m = scene.objects[i].mesh;
    require(m != nullptr, "render: scene object " + std::to_string(i) + " has no mesh");
    geom::validate(*m, "render: scene object " + std::to_string(i));
  }
}

std::vector<ScreenTriangle> setup(const Scene& scene, const Camera& camera, const Intrinsics& in, double near_m) {
  TriangleSetup ts(in, near_m);
  for (std::size_t i = 0; i < scene.objects.size(); ++i) ts.add_object(int(i), *scene.objects[i].mesh, camera);
  return ts.take_triangles();
}

// Per-object data the shading pass reads: resolved colouring and camera-space normals.
struct ShadeData {
  Coloring coloring = Coloring::Uniform;
  std::vector<Eigen::Vector3f> vertex_color;  // Vertex / Label / Normal
  std::vector<float> t;                       // Scalar, normalised to [0, 1]
  std::vector<Vector3d> normal;               // camera space, unit (smooth normals)
  std::vector<Vector3d> cam;                  // camera-space vertices (face normals)
};

ShadeData prepare(const SceneObject& obj, const Camera& cam, const RenderOptions& opt, int index) {
  const geom::Mesh& m = *obj.mesh;
  const int nv = m.num_vertices();
  const std::string what = "render: scene object " + std::to_string(index);
  ShadeData d;
  d.coloring = obj.coloring;
  if (d.coloring == Coloring::Auto)
    d.coloring = int(m.labels.size()) == nv   ? Coloring::Label
                 : m.colors.rows() == nv && nv ? Coloring::Vertex
                                               : Coloring::Uniform;
  geom::MatX3d normals;
  const bool need_normals = (opt.shading && opt.smooth_normals) || d.coloring == Coloring::Normal;
  if (need_normals) normals = m.N.rows() == nv ? m.N : geom::vertex_normals(m);
  switch (d.coloring) {
    case Coloring::Vertex:
      require(m.colors.rows() == nv, what + " is coloured per vertex but has " + std::to_string(m.colors.rows()) +
                                         " colours for " + std::to_string(nv) + " vertices");
      d.vertex_color.resize(nv);
      for (int i = 0; i < nv; ++i) d.vertex_color[i] = m.colors.row(i).transpose().cast<float>();
      break;
    case Coloring::Label:
      require(int(m.labels.size()) == nv, what + " is coloured by label but has " + std::to_string(m.labels.size()) +
                                              " labels for " + std::to_string(nv) + " vertices");
      d.vertex_color.resize(nv);
      for (int i = 0; i < nv; ++i) d.vertex_color[i] = palette_color(m.labels[i]);
      break;
    case Coloring::Normal:
      d.vertex_color.resize(nv);
      for (int i = 0; i < nv; ++i) {
        Vector3d n = normals.row(i).transpose();
        if (n.norm() > 0) n.normalize();
        d.vertex_color[i] = ((n.array() + 1.0) * 0.5).matrix().cast<float>();
      }
      break;
    case Coloring::Scalar: {
      require(int(obj.scalar.size()) == nv, what + " is coloured by scalar but has " +
                                                std::to_string(obj.scalar.size()) + " values for " +
                                                std::to_string(nv) + " vertices");
      double lo = obj.scalar_min, hi = obj.scalar_max;
      if (std::isnan(lo) && nv) lo = *std::min_element(obj.scalar.begin(), obj.scalar.end());
      if (std::isnan(hi) && nv) hi = *std::max_element(obj.scalar.begin(), obj.scalar.end());
      d.t.resize(nv);
      for (int i = 0; i < nv; ++i) d.t[i] = hi > lo ? float((obj.scalar[i] - lo) / (hi - lo)) : 0.0f;
      break;
    }
    default: break;
  }
  if (opt.shading) {
    d.cam.resize(nv);
    for (int i = 0; i < nv; ++i) d.cam[i] = cam.R * m.V.row(i).transpose() + cam.t;
    if (opt.smooth_normals) {
      d.normal.resize(nv);
      for (int i = 0; i < nv; ++i) d.normal[i] = cam.R * normals.row(i).transpose();
    }
  }
  return d;
}

// Colour of one visible sample (sampled pixel (su, sv), in the sampled intrinsics `in`).
Color shade(const Scene& scene, const std::vector<ShadeData>& data, const RenderOptions& opt, const Intrinsics& in,
            const Samples& smp, std::size_t idx, int su, int sv) {
  const int o = smp.object[idx];
  const ShadeData& d = data[o];
  const geom::Mesh& m = *scene.objects[o].mesh;
  const int f = smp.face[idx];
  const int i0 = m.F(f, 0), i1 = m.F(f, 1), i2 = m.F(f, 2);
  const float b1 = smp.b1[idx], b2 = smp.b2[idx], b0 = 1.0f - b1 - b2;
  Color c;
  switch (d.coloring) {
    case Coloring::Vertex:
    case Coloring::Normal:
      c = b0 * d.vertex_color[i0] + b1 * d.vertex_color[i1] + b2 * d.vertex_color[i2];
      break;
    case Coloring::Label: c = d.vertex_color[b0 >= b1 && b0 >= b2 ? i0 : (b1 >= b2 ? i1 : i2)]; break;
    case Coloring::Scalar:
      c = colormap(scene.objects[o].colormap, b0 * d.t[i0] + b1 * d.t[i1] + b2 * d.t[i2]);
      break;
    default: c = scene.objects[o].color; break;
  }
  if (!opt.shading) return c;
  // Headlight: a point light at the eye, so the light direction is the view direction.
  const Vector3d to_eye = -Vector3d((su + 0.5 - in.cx) / in.fx, (sv + 0.5 - in.cy) / in.fy, 1.0).normalized();
  const Vector3d face_n = (d.cam[i1] - d.cam[i0]).cross(d.cam[i2] - d.cam[i0]);
  Vector3d n = face_n;
  if (opt.smooth_normals) {
    const Vector3d sn = double(b0) * d.normal[i0] + double(b1) * d.normal[i1] + double(b2) * d.normal[i2];
    if (sn.squaredNorm() > 1e-24) n = sn;
  }
  const double len = n.norm();
  double cosine = len > 0 ? n.dot(to_eye) / len : 1.0;
  if (opt.two_sided)
    cosine = std::abs(cosine);
  else
    cosine = face_n.dot(to_eye) > 0 ? std::max(cosine, 0.0) : 0.0;
  return c * float(opt.ambient + opt.diffuse * cosine);
}

}  // namespace

GeometryBuffers render_geometry(const Scene& scene, const Camera& camera, double near_m) {
  check_scene(scene, camera, near_m);
  const Intrinsics& in = camera.intrinsics;
  Samples smp;
  smp.reset(in.width, 0, in.height);
  scan(setup(scene, camera, in, near_m), smp);
  GeometryBuffers g;
  g.width = in.width;
  g.height = in.height;
  g.depth = DepthMap(in.width, in.height);
  for (std::size_t i = 0; i < smp.z.size(); ++i)
    if (smp.object[i] >= 0) g.depth.z[i] = smp.z[i];
  g.object = std::move(smp.object);
  g.face = std::move(smp.face);
  g.bary1 = std::move(smp.b1);
  g.bary2 = std::move(smp.b2);
  return g;
}

namespace {
// Scans the whole image in strips of about 2^18 samples, calling visit(samples) per strip.
template <class Visit>
void scan_strips(const std::vector<ScreenTriangle>& tris, int width, int height, int rows_per_unit, Visit&& visit) {
  const int strip = std::max(1, (1 << 18) / std::max(1, width * rows_per_unit));
  Samples smp;
  for (int v = 0; v < height; v += strip * rows_per_unit) {
    smp.reset(width, v, std::min(height, v + strip * rows_per_unit));
    scan(tris, smp);
    visit(smp);
  }
}
}  // namespace

DepthMap render_depth(const Scene& scene, const Camera& camera, double near_m) {
  check_scene(scene, camera, near_m);
  const Intrinsics& in = camera.intrinsics;
  DepthMap depth(in.width, in.height);
  scan_strips(setup(scene, camera, in, near_m), in.width, in.height, 1, [&](const Samples& smp) {
    float* out = depth.z.data() + std::size_t(smp.v_begin) * smp.width;
    for (std::size_t i = 0; i < smp.z.size(); ++i)
      if (smp.object[i] >= 0) out[i] = smp.z[i];
  });
  return depth;
}

Image render_mask(const Scene& scene, const Camera& camera, double near_m) {
  check_scene(scene, camera, near_m);
  const Intrinsics& in = camera.intrinsics;
  Image mask(in.width, in.height, 1, 0);
  scan_strips(setup(scene, camera, in, near_m), in.width, in.height, 1, [&](const Samples& smp) {
    std::uint8_t* out = mask.data.data() + std::size_t(smp.v_begin) * smp.width;
    for (std::size_t i = 0; i < smp.object.size(); ++i)
      if (smp.object[i] >= 0) out[i] = 255;
  });
  return mask;
}

Image render(const Scene& scene, const Camera& camera, const RenderOptions& opt) {
  check_scene(scene, camera, opt.near_m);
  require(opt.supersample >= 1 && opt.supersample <= 8,
          "render: supersample must be in 1..8, got " + std::to_string(opt.supersample));
  const int s = opt.supersample;
  const Intrinsics in = camera.intrinsics.scaled(s);
  const std::vector<ScreenTriangle> tris = setup(scene, camera, in, opt.near_m);
  std::vector<ShadeData> data;
  for (std::size_t i = 0; i < scene.objects.size(); ++i) data.push_back(prepare(scene.objects[i], camera, opt, int(i)));

  const int W = camera.intrinsics.width;
  Image out(W, camera.intrinsics.height, opt.alpha ? 4 : 3);
  const float inv_n = 1.0f / float(s * s);
  scan_strips(tris, in.width, in.height, s, [&](const Samples& smp) {
    for (int v = smp.v_begin / s; v < smp.v_end / s; ++v)
      for (int u = 0; u < W; ++u) {
        Color sum = Color::Zero();
        int covered = 0;
        for (int dv = 0; dv < s; ++dv)
          for (int du = 0; du < s; ++du) {
            const int su = u * s + du, sv = v * s + dv;
            const std::size_t idx = std::size_t(sv - smp.v_begin) * smp.width + su;
            if (smp.object[idx] < 0) continue;
            ++covered;
            sum += shade(scene, data, opt, in, smp, idx, su, sv);
          }
        Color rgb;
        if (opt.alpha)
          rgb = covered ? Color(sum / float(covered)) : opt.background;
        else
          rgb = (sum + float(s * s - covered) * opt.background) * inv_n;
        std::uint8_t* px = out.pixel(u, v);
        for (int k = 0; k < 3; ++k) px[k] = to_byte(rgb[k]);
        if (opt.alpha) px[3] = to_byte(float(covered) * inv_n);
      }
  });
  return out;
}

}  // namespace oakink::render
