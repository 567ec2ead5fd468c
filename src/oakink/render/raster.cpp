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

// A corner of a (possibly clipped) triangle: camera position and its barycentric
// coordinates in the original face, so that clipped pieces still report the original face.
struct Corner {
  Vector3d p;     // camera coordinates (m)
  Vector3d bary;  // barycentrics in the original face
  double sx, sy;  // continuous image coordinates (px)
};

// Edge function in a canonical orientation: the value for (a, b) is computed from the
// lexicographically smaller endpoint, so that the triangle on the other side of a shared
// edge evaluates exactly the negated number. With the top-left tie rule this makes
// coverage watertight without double hits.
struct Edge {
  double ax, ay, dx, dy, sign;
  bool include_zero;
  double operator()(double px, double py) const { return sign * (dx * (py - ay) - dy * (px - ax)); }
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

class Rasterizer {
 public:
  Rasterizer(const Intrinsics& in, double near_m)
      : in_(in), near_(near_m), width_(in.width), height_(in.height) {
    const std::size_t n = std::size_t(width_) * height_;
    z_.assign(n, std::numeric_limits<float>::infinity());
    object_.assign(n, -1);
    face_.assign(n, -1);
    b1_.assign(n, 0.0f);
    b2_.assign(n, 0.0f);
  }

  void draw_object(int object_index, const geom::Mesh& mesh, const Camera& cam) {
    const int nv = mesh.num_vertices();
    cam_.resize(nv);
    sx_.resize(nv);
    sy_.resize(nv);
    for (int i = 0; i < nv; ++i) {
      cam_[i] = cam.R * mesh.V.row(i).transpose() + cam.t;
      if (cam_[i].z() >= near_) project(cam_[i], sx_[i], sy_[i]);
    }
    for (int f = 0; f < mesh.num_faces(); ++f) {
      const int i0 = mesh.F(f, 0), i1 = mesh.F(f, 1), i2 = mesh.F(f, 2);
      const int ids[3] = {i0, i1, i2};
      int inside = 0;
      for (int k = 0; k < 3; ++k) inside += cam_[ids[k]].z() >= near_;
      if (inside == 0) continue;
      if (inside == 3) {
        Corner c[3];
        for (int k = 0; k < 3; ++k) c[k] = {cam_[ids[k]], Vector3d::Unit(k), sx_[ids[k]], sy_[ids[k]]};
        triangle(object_index, f, c[0], c[1], c[2]);
        continue;
      }
      clip_and_draw(object_index, f, ids);
    }
  }

  GeometryBuffers finish() {
    GeometryBuffers g;
    g.width = width_;
    g.height = height_;
    g.depth = DepthMap(width_, height_);
    for (std::size_t i = 0; i < z_.size(); ++i)
      if (object_[i] >= 0) g.depth.z[i] = z_[i];
    g.object = std::move(object_);
    g.face = std::move(face_);
    g.bary1 = std::move(b1_);
    g.bary2 = std::move(b2_);
    return g;
  }

 private:
  void project(const Vector3d& p, double& x, double& y) const {
    x = in_.fx * p.x() / p.z() + in_.cx;
    y = in_.fy * p.y() / p.z() + in_.cy;
  }

  // Sutherland-Hodgman against z >= near. Intersections are computed from the smaller
  // vertex id so that both faces sharing a clipped edge get the same point.
  void clip_and_draw(int object_index, int f, const int ids[3]) {
    std::array<Corner, 4> poly;
    int n = 0;
    for (int k = 0; k < 3; ++k) {
      const int a = ids[k], b = ids[(k + 1) % 3];
      const bool a_in = cam_[a].z() >= near_, b_in = cam_[b].z() >= near_;
      if (a_in) poly[n++] = {cam_[a], Vector3d::Unit(k), sx_[a], sy_[a]};
      if (a_in != b_in) {
        const bool swap = b < a;
        const int lo = swap ? b : a, hi = swap ? a : b;
        const Vector3d bl = Vector3d::Unit(swap ? (k + 1) % 3 : k), bh = Vector3d::Unit(swap ? k : (k + 1) % 3);
        const double s = (near_ - cam_[lo].z()) / (cam_[hi].z() - cam_[lo].z());
        Corner c;
        c.p = cam_[lo] + s * (cam_[hi] - cam_[lo]);
        c.p.z() = near_;
        c.bary = bl + s * (bh - bl);
        project(c.p, c.sx, c.sy);
        poly[n++] = c;
      }
    }
    for (int k = 1; k + 1 < n; ++k) triangle(object_index, f, poly[0], poly[k], poly[k + 1]);
  }

  void triangle(int object_index, int f, Corner c0, Corner c1, Corner c2) {
    double area = (c1.sx - c0.sx) * (c2.sy - c0.sy) - (c1.sy - c0.sy) * (c2.sx - c0.sx);
    if (area == 0 || !std::isfinite(area)) return;
    if (area < 0) {
      std::swap(c1, c2);
      area = -area;
    }
    const double min_x = std::min({c0.sx, c1.sx, c2.sx}), max_x = std::max({c0.sx, c1.sx, c2.sx});
    const double min_y = std::min({c0.sy, c1.sy, c2.sy}), max_y = std::max({c0.sy, c1.sy, c2.sy});
    // Pixel centres u + 0.5 inside [min_x, max_x], clamped to the image.
    const int u0 = int(std::max(0.0, std::ceil(min_x - 0.5)));
    const int u1 = int(std::min(double(width_ - 1), std::floor(max_x - 0.5)));
    const int v0 = int(std::max(0.0, std::ceil(min_y - 0.5)));
    const int v1 = int(std::min(double(height_ - 1), std::floor(max_y - 0.5)));
    if (u0 > u1 || v0 > v1) return;
    const Edge e0 = make_edge(c1.sx, c1.sy, c2.sx, c2.sy);  // opposite corner 0
    const Edge e1 = make_edge(c2.sx, c2.sy, c0.sx, c0.sy);
    const Edge e2 = make_edge(c0.sx, c0.sy, c1.sx, c1.sy);
    const double inv_area = 1.0 / area;
    const double q0 = 1.0 / c0.p.z(), q1 = 1.0 / c1.p.z(), q2 = 1.0 / c2.p.z();
    for (int v = v0; v <= v1; ++v) {
      const double py = v + 0.5;
      std::size_t row = std::size_t(v) * width_;
      for (int u = u0; u <= u1; ++u) {
        const double px = u + 0.5;
        const double w0 = e0(px, py);
        if (w0 < 0 || (w0 == 0 && !e0.include_zero)) continue;
        const double w1 = e1(px, py);
        if (w1 < 0 || (w1 == 0 && !e1.include_zero)) continue;
        const double w2 = e2(px, py);
        if (w2 < 0 || (w2 == 0 && !e2.include_zero)) continue;
        // Screen-space weights -> perspective-correct ones via 1/z interpolation.
        const double p0 = w0 * inv_area * q0, p1 = w1 * inv_area * q1, p2 = w2 * inv_area * q2;
        const double sum = p0 + p1 + p2;
        if (!(sum > 0)) continue;
        const double z = 1.0 / sum;
        const std::size_t idx = row + u;
        if (!(float(z) < z_[idx])) continue;
        z_[idx] = float(z);
        object_[idx] = object_index;
        face_[idx] = f;
        const Vector3d b = (p0 * c0.bary + p1 * c1.bary + p2 * c2.bary) * z;
        b1_[idx] = float(b[1]);
        b2_[idx] = float(b[2]);
      }
    }
  }

  Intrinsics in_;
  double near_;
  int width_, height_;
  std::vector<float> z_;
  std::vector<int> object_, face_;
  std::vector<float> b1_, b2_;
  std::vector<Vector3d> cam_;
  std::vector<double> sx_, sy_;
};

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

GeometryBuffers rasterize(const Scene& scene, const Camera& camera, const Intrinsics& in, double near_m) {
  Rasterizer r(in, near_m);
  Camera cam = camera;
  cam.intrinsics = in;
  for (std::size_t i = 0; i < scene.objects.size(); ++i) r.draw_object(int(i), *scene.objects[i].mesh, cam);
  return r.finish();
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

}  // namespace

GeometryBuffers render_geometry(const Scene& scene, const Camera& camera, double near_m) {
  check_scene(scene, camera, near_m);
  return rasterize(scene, camera, camera.intrinsics, near_m);
}

DepthMap render_depth(const Scene& scene, const Camera& camera, double near_m) {
  return render_geometry(scene, camera, near_m).depth;
}

Image render_mask(const Scene& scene, const Camera& camera, double near_m) {
  GeometryBuffers g = render_geometry(scene, camera, near_m);
  Image mask(g.width, g.height, 1, 0);
  for (std::size_t i = 0; i < g.object.size(); ++i)
    if (g.object[i] >= 0) mask.data[i] = 255;
  return mask;
}

Image render(const Scene& scene, const Camera& camera, const RenderOptions& opt) {
  check_scene(scene, camera, opt.near_m);
  require(opt.supersample >= 1 && opt.supersample <= 8,
          "render: supersample must be in 1..8, got " + std::to_string(opt.supersample));
  const int s = opt.supersample;
  const Intrinsics in = camera.intrinsics.scaled(s);
  GeometryBuffers g = rasterize(scene, camera, in, opt.near_m);
  std::vector<ShadeData> data;
  for (std::size_t i = 0; i < scene.objects.size(); ++i) data.push_back(prepare(scene.objects[i], camera, opt, int(i)));

  const int W = camera.intrinsics.width, H = camera.intrinsics.height;
  Image out(W, H, opt.alpha ? 4 : 3);
  const float inv_n = 1.0f / float(s * s);
  for (int v = 0; v < H; ++v)
    for (int u = 0; u < W; ++u) {
      Color sum = Color::Zero();
      int covered = 0;
      for (int dv = 0; dv < s; ++dv)
        for (int du = 0; du < s; ++du) {
          const int su = u * s + du, sv = v * s + dv;
          const std::size_t idx = std::size_t(sv) * g.width + su;
          const int o = g.object[idx];
          if (o < 0) continue;
          ++covered;
          const ShadeData& d = data[o];
          const geom::Mesh& m = *scene.objects[o].mesh;
          const int f = g.face[idx];
          const int i0 = m.F(f, 0), i1 = m.F(f, 1), i2 = m.F(f, 2);
          const float b1 = g.bary1[idx], b2 = g.bary2[idx], b0 = 1.0f - b1 - b2;
          Color c;
          switch (d.coloring) {
            case Coloring::Vertex:
            case Coloring::Normal:
              c = b0 * d.vertex_color[i0] + b1 * d.vertex_color[i1] + b2 * d.vertex_color[i2];
              break;
            case Coloring::Label:
              c = d.vertex_color[b0 >= b1 && b0 >= b2 ? i0 : (b1 >= b2 ? i1 : i2)];
              break;
            case Coloring::Scalar:
              c = colormap(scene.objects[o].colormap, b0 * d.t[i0] + b1 * d.t[i1] + b2 * d.t[i2]);
              break;
            default: c = scene.objects[o].color; break;
          }
          if (opt.shading) {
            const double z = g.depth.z[idx];
            const Vector3d p(z * (su + 0.5 - in.cx) / in.fx, z * (sv + 0.5 - in.cy) / in.fy, z);
            const Vector3d to_eye = -p.normalized();
            const Vector3d face_n = (d.cam[i1] - d.cam[i0]).cross(d.cam[i2] - d.cam[i0]);
            Vector3d n = face_n;
            if (opt.smooth_normals) {
              Vector3d sn = double(b0) * d.normal[i0] + double(b1) * d.normal[i1] + double(b2) * d.normal[i2];
              if (sn.squaredNorm() > 1e-24) n = sn;
            }
            double cosine = n.norm() > 0 ? n.normalized().dot(to_eye) : 1.0;
            if (opt.two_sided)
              cosine = std::abs(cosine);
            else
              cosine = face_n.dot(to_eye) > 0 ? std::max(cosine, 0.0) : 0.0;
            c *= float(opt.ambient + opt.diffuse * cosine);
          }
          sum += c;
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
  return out;
}

}  // namespace oakink::render
