// Procedural generators of hand-held devices: eyeglasses, headphones, binoculars, game
// controller, camera. Conventions as in library.cpp: sizes in metres, the parts declared first
// (their index is the label the primitives carry), every shape parameter drawn through b.p /
// b.coin.
#include <cmath>

#include "oakink/oak/library_builder.hpp"

namespace oakink::oak::detail {

namespace {

// The first point where the ray from `origin` along the unit vector `dir` enters `shape`
// (within max_len; the end point when it never does), by stepping and bisection. Used to seat
// buttons on curved surfaces.
Vec3 surface_hit(const ImplicitPtr& shape, const Vec3& origin, const Vec3& dir, double max_len) {
  const int n = 400;
  double step = max_len / n, t0 = 0;
  for (int k = 1; k <= n; ++k) {
    double t = k * step;
    if (shape->eval(origin + t * dir).distance < 0) {
      double lo = t0, hi = t;
      for (int i = 0; i < 40; ++i) {
        double m = 0.5 * (lo + hi);
        (shape->eval(origin + m * dir).distance < 0 ? hi : lo) = m;
      }
      return origin + hi * dir;
    }
    t0 = t;
  }
  return origin + max_len * dir;
}

// Signed distance of the 2D rounded rectangle with half extents (a, c) and corner radius r.
double rounded_rect(double x, double y, double a, double c, double r) {
  double qx = std::abs(x) - a + r, qy = std::abs(y) - c + r;
  return std::hypot(std::max(qx, 0.0), std::max(qy, 0.0)) + std::min(std::max(qx, qy), 0.0) - r;
}

// A 2D distance d2 extruded to |t| <= h with its edges rounded by rr (rr < h).
double extrude(double d2, double t, double h, double rr) {
  double wx = d2 + rr, wy = std::abs(t) - h + rr;
  return std::min(std::max(wx, wy), 0.0) + std::hypot(std::max(wx, 0.0), std::max(wy, 0.0)) - rr;
}

}  // namespace

// Eyeglasses, open: the front in the xz plane (z up), the temples running back along +y to
// ear bends dropping down; the wearer's left is +x. The lenses fill the rims, so the front is
// one solid (genus 0).
void eyeglasses(Builder& b) {
  int frame = b.part("frame", {"hold by sth"});
  int lens_l = b.part("left lens", {"observe sth"});
  int lens_r = b.part("right lens", {"observe sth"});
  int temple_l = b.part("left temple", {"attach to sth"});
  int temple_r = b.part("right temple", {"attach to sth"});
  double a = b.p("lens_half_width_m", 0.022, 0.028);
  double c = b.p("lens_half_height_m", 0.014, 0.021);
  double rc = c * b.p("lens_roundness", 0.45, 0.98);
  double taper = b.p("lens_taper", 0.0, 0.12);  // the top of the lens wider than the bottom
  double bridge = b.p("bridge_m", 0.015, 0.021);
  double w = b.p("rim_width_m", 0.003, 0.005);
  double dr = b.p("rim_depth_m", 0.0038, 0.005);
  double tl = b.p("lens_thickness_m", 0.0026, 0.0032);
  double Lt = b.p("temple_length_m", 0.125, 0.145);
  double drop = b.p("ear_drop_m", 0.018, 0.028);
  double bend = b.p("ear_bend_rad", 1.0, 1.3);
  double splay = b.p("temple_splay_rad", 0.02, 0.07);
  double rt = b.p("temple_radius_m", 0.0016, 0.0021);
  const double xc = bridge / 2 + a;  // lens centres at x = +-xc
  // The lens outline at height z: half width a(z) (tapered), local coordinates.
  auto half_width = [=](double z) { return a * (1 + taper * z / c); };
  auto outline = [=](double x, double z) {
    double az = half_width(z);
    return rounded_rect(x * a / az, z, a, c, rc);
  };
  // x of the outline's edge at height z (|z| < c), from the lens centre.
  auto edge_x = [=](double z) {
    double dz = std::abs(z) - (c - rc);
    double e = dz > 0 ? a - rc + std::sqrt(std::max(rc * rc - dz * dz, 0.0)) : a;
    return e * half_width(z) / a;
  };
  const double ax = a * (1 + taper) + w;
  const double rr = 0.45 * std::min(w, dr);
  auto rims = field(
      [=](const Vec3& p) { return extrude(std::abs(outline(std::abs(p.x()) - xc, p.z())) - w / 2, p.y(), dr / 2, rr); },
      geom::AABB{Vec3(-xc - ax, -dr / 2, -c - w), Vec3(xc + ax, dr / 2, c + w)}, frame);
  auto lens = [&](int side, int part) {
    double cx = side * xc;
    return field([=](const Vec3& p) { return extrude(outline(p.x() - cx, p.z()), p.y(), tl / 2, 0.4 * tl); },
                 geom::AABB{Vec3(cx - ax, -tl / 2, -c - w), Vec3(cx + ax, tl / 2, c + w)}, part);
  };
  std::vector<ImplicitPtr> front{rims, lens(1, lens_l), lens(-1, lens_r)};
  // Bridge: an arch between the inner rims a little above the lens centres.
  double zb = 0.45 * c, xin = xc - edge_x(zb);
  double rb = std::max(0.5 * w, 0.0018);
  Vec3 bl(-xin, 0, zb), bm(0, 0, zb + 0.0025), br(xin, 0, zb);
  front.push_back(round_cone(bl, bm, rb, 0.9 * rb, frame));
  front.push_back(round_cone(bm, br, 0.9 * rb, rb, frame));
  std::vector<ImplicitPtr> rest;
  for (int s = -1; s <= 1; s += 2) {
    // Nose pads on the back of the inner lower rims, on the nose side of the rim's middle
    // line only: kept well away from the recessed lens (a pad touching rim and lens would
    // enclose a tunnel in the corner between them).
    double zp = -0.25 * c, xp = xc - edge_x(zp);
    rest.push_back(ellipsoid(at(s * (xp - w / 2), dr / 2 + 0.0012, zp),
                             Vec3(std::min(0.0016, w / 2 - 0.0003), 0.0024, 0.0055), frame));
    // End piece (hinge block) on the outer rim, then the temple.
    double zh = 0.5 * c, xo = xc + edge_x(zh);
    rest.push_back(rounded_box(at(s * (xo + 0.003), 0.0035, zh), Vec3(0.0045, 0.005, 0.0032), 0.0015, frame));
    int part = s > 0 ? temple_l : temple_r;
    Vec3 h0(s * (xo + 0.0055), 0.006, zh);
    Vec3 d0(s * std::sin(splay), std::cos(splay), 0);
    double Rb = drop / (1 - std::cos(bend)), Lb = Rb * bend, Ls = std::max(0.04, Lt - Lb);
    std::vector<Vec3> path;
    for (int k = 0; k <= 4; ++k) path.push_back(h0 + d0 * (Ls * k / 4));
    Vec3 e = path.back();
    for (int k = 1; k <= 5; ++k) {
      double phi = bend * k / 5;
      path.push_back(e + d0 * (Rb * std::sin(phi)) - Vec3(0, 0, Rb * (1 - std::cos(phi))));
    }
    std::vector<ImplicitPtr> segs;
    const int n = int(path.size()) - 1;
    auto radius = [&](int k) {
      double u = double(k) / n;
      return rt * (u < 0.6 ? 1.25 - 0.4 * u : 0.85 + 0.4 * (u - 0.6));
    };
    for (int k = 0; k < n; ++k)
      segs.push_back(round_cone(path[std::size_t(k)], path[std::size_t(k + 1)], radius(k), radius(k + 1), part));
    rest.push_back(unite(segs, 0.001));
  }
  b.d.shape = unite({unite(front, 0.001), unite(rest, 0.0015)}, 0.001);
  b.d.meshing.target_vertices = 7000;
  b.d.meshing.min_feature_m = std::min(tl, 2 * 0.85 * rt);
}

// Over-ear headphones, z up: the headband an elliptic arch over the head in the xz plane (with
// a pad under its top), an ear cup with its cushion facing inwards at each end (genus 0).
void headphones(Builder& b) {
  int band = b.part("headband", {"hold by sth"});
  int cup_l = b.part("left ear cup", {"attach to sth"});
  int cup_r = b.part("right ear cup", {"attach to sth"});
  double A = b.p("half_width_m", 0.08, 0.09);  // x of the cup centres
  double B = b.p("band_height_m", 0.08, 0.1);
  double bt = b.p("band_thickness_m", 0.008, 0.012);
  double bw = b.p("band_width_m", 0.022, 0.032);
  double cy = b.p("cup_radius_m", 0.032, 0.04);
  double cz = cy * b.p("cup_elongation", 1.0, 1.3);
  double cd = b.p("cup_depth_m", 0.022, 0.03);
  double cr = b.p("cushion_thickness_m", 0.008, 0.011);
  auto arch = scaled(torus(Frame::rotate(Vec3::UnitX(), kPi / 2), A, bt / 2, band), Vec3(1, bw / bt, B / A));
  auto hb = intersect(arch, above(-0.002, band));
  auto pad = ellipsoid(at(0, 0, B - 0.5 * bt * B / A - 0.004), Vec3(0.045, 0.42 * bw, 0.0065), band);
  // Sliders: where the band enters the cups, a short block on each side.
  std::vector<ImplicitPtr> parts{unite({hb, pad}, 0.004)};
  const double zc = -0.85 * cz;
  for (int s = -1; s <= 1; s += 2) {
    int part = s < 0 ? cup_l : cup_r;
    parts.push_back(rounded_box(at(s * A, 0, -0.004), Vec3(0.55 * bt + 0.001, 0.3 * bw + 0.002, 0.012), 0.0025, band));
    auto shell = capped_cylinder(Vec3(s * (A - cd / 2), 0, 0), Vec3(s * (A + cd / 2), 0, 0), cy,
                                 0.45 * std::min(cy, cd / 2), part);
    auto dome = ellipsoid(at(s * (A + cd / 2 - 0.006), 0, 0), Vec3(0.009, 0.78 * cy, 0.78 * cy), part);
    auto cushion =
        torus(Frame::rotate(Vec3::UnitY(), kPi / 2, Vec3(s * (A - cd / 2 - 0.5 * cr), 0, 0)), 0.72 * cy, cr, part);
    auto cup = unite({unite({shell, dome}, 0.004), cushion}, 0.003);
    parts.push_back(transformed(at(0, 0, zc), scaled(cup, Vec3(1, 1, cz / cy))));
  }
  b.d.shape = unite(parts, 0.003);
  b.d.meshing.target_vertices = 7000;
  b.d.meshing.min_feature_m = 0.6 * bt;
}

// Roof-prism binoculars looking along +y: two barrels (waisted, an eyecup at the back, the
// objective recessed at the front) joined by a central hinge tube carrying the focus wheel.
void binoculars(Builder& b) {
  int barrel_l = b.part("left barrel", {"observe sth", "hold by sth"});
  int barrel_r = b.part("right barrel", {"observe sth", "hold by sth"});
  int bridge = b.part("bridge", {"no function"});
  int wheel = b.part("focus wheel", {"control sth"});
  double Lb = b.p("barrel_length_m", 0.095, 0.145);
  double R = b.p("barrel_radius_m", 0.019, 0.026);
  double g = b.p("barrel_gap_m", 0.012, 0.022);
  double le = b.p("eyecup_length_m", 0.01, 0.018);
  double rw = b.p("wheel_radius_m", 0.009, 0.012);
  double yw = Lb * b.p("wheel_position", 0.1, 0.25);
  double waist = b.p("waist_ratio", 0.84, 0.92);
  const double s = R + g / 2, rh = g / 2 + 0.005;
  std::vector<ImplicitPtr> parts;
  for (int side = -1; side <= 1; side += 2) {
    int part = side < 0 ? barrel_l : barrel_r;
    Frame f = Frame::rotate(Vec3::UnitX(), -kPi / 2, Vec3(side * s, 0, 0));  // local z along +y
    auto body = lathe(f,
                      {{0, -le},
                       {0.68 * R - 0.002, -le},
                       {0.7 * R, -le + 0.002},
                       {0.7 * R, 0.001},
                       {0.92 * R, 0.005},
                       {waist * R, 0.35 * Lb},
                       {R, 0.65 * Lb},
                       {R, Lb - 0.002},
                       {R - 0.002, Lb},
                       {0, Lb}},
                      part);
    auto eye = capped_cylinder(Vec3(side * s, -le - 0.01, 0), Vec3(side * s, -le + 0.004, 0), 0.45 * R, 0.001, part);
    auto objective =
        capped_cylinder(Vec3(side * s, Lb - 0.005, 0), Vec3(side * s, Lb + 0.01, 0), R - 0.0045, 0.001, part);
    parts.push_back(subtract(subtract(body, eye, 0.001), objective, 0.001));
  }
  auto hinge = capped_cylinder(Vec3(0, 0.05 * Lb, 0), Vec3(0, 0.85 * Lb, 0), rh, 0.003, bridge);
  // The focus wheel: between the barrels (clear of them), resting on the hinge.
  double hw = g / 2 - 0.0008, zw = rh + 0.4 * rw;
  auto disc = capped_cylinder(Vec3(-hw, yw, zw), Vec3(hw, yw, zw), rw, 0.0015, wheel);
  parts.push_back(unite({hinge, disc}, 0.0015));
  b.d.shape = unite(parts, 0.004);
  b.d.meshing.target_vertices = 6500;
  b.d.meshing.min_feature_m = 0.005;
}

// Gamepad, z up, the triggers at the front (+y): a body with two grips running back and out,
// a D-pad and four face buttons on the lobes, two thumbsticks, a trigger on each side of the
// front edge.
void game_controller(Builder& b) {
  int body = b.part("body", {"control sth"});
  int grip_l = b.part("left grip", {"hold by sth"});
  int grip_r = b.part("right grip", {"hold by sth"});
  int buttons = b.part("buttons", {"pressed by sth"});
  int sticks = b.part("thumbsticks", {"control sth", "pressed by sth"});
  int triggers = b.part("triggers", {"trigger sth", "pressed by sth"});
  double W = b.p("width_m", 0.14, 0.16);
  double D = b.p("depth_m", 0.05, 0.062);
  double H = b.p("height_m", 0.026, 0.034);
  double Lg = b.p("grip_length_m", 0.04, 0.055);
  double rg = b.p("grip_radius_m", 0.014, 0.018);
  double ga = b.p("grip_angle_rad", 0.35, 0.6);
  bool offset = b.coin("offset_sticks", 0.5);        // left stick up by the D-pad (else both low)
  double xl = W / 2 - Lg * std::sin(ga) - 0.9 * rg;  // lobe centres
  std::vector<ImplicitPtr> shell{ellipsoid(I, Vec3(xl + 0.01, D / 2, H / 2), body)};
  for (int s = -1; s <= 1; s += 2) {
    shell.push_back(ellipsoid(at(s * xl, -0.05 * D, 0), Vec3(0.17 * W, 0.5 * D, 0.55 * H), body));
    Vec3 g0(s * xl, -0.15 * D, -0.1 * H), g1(s * (xl + Lg * std::sin(ga)), -0.15 * D - Lg * std::cos(ga), -0.3 * H);
    shell.push_back(round_cone(g0, g1, 1.05 * rg, 0.85 * rg, s < 0 ? grip_l : grip_r));
  }
  auto hull = unite(shell, 0.012);
  auto top_at = [&](double x, double y) { return surface_hit(hull, Vec3(x, y, H), Vec3(0, 0, -1), 2 * H).z(); };
  std::vector<ImplicitPtr> btn, stk, trg;
  // Face buttons: a diamond of four on the right lobe.
  double yb = 0.08 * D, d = 0.0105, rb = 0.0042;
  for (int k = 0; k < 4; ++k) {
    double x = xl + (k == 0 ? d : k == 1 ? -d : 0), y = yb + (k == 2 ? d : k == 3 ? -d : 0);
    double z = top_at(x, y);
    btn.push_back(capped_cylinder(Vec3(x, y, z - 0.003), Vec3(x, y, z + 0.0022), rb, 0.0014, buttons));
  }
  // D-pad: a cross, on the left lobe or low in the middle.
  double xd = offset ? -0.45 * xl : -xl, yd = offset ? -0.3 * D : yb;
  double zd = top_at(xd, yd);
  btn.push_back(rounded_box(at(xd, yd, zd), Vec3(0.0105, 0.0036, 0.0024), 0.0012, buttons));
  btn.push_back(rounded_box(at(xd, yd, zd), Vec3(0.0036, 0.0105, 0.0024), 0.0012, buttons));
  // Start / select between the lobes.
  for (int s = -1; s <= 1; s += 2) {
    double x = s * 0.22 * xl, y = 0.12 * D, z = top_at(x, y);
    btn.push_back(rounded_box(at(x, y, z), Vec3(0.004, 0.0022, 0.0018), 0.001, buttons));
  }
  // Thumbsticks: a stem and a cap overhanging it.
  const Vec3 sp[2] = {offset ? Vec3(-xl, yb, 0) : Vec3(-0.45 * xl, -0.3 * D, 0), Vec3(0.45 * xl, -0.3 * D, 0)};
  for (const Vec3& q : sp) {
    double z = top_at(q.x(), q.y());
    stk.push_back(capped_cylinder(Vec3(q.x(), q.y(), z - 0.004), Vec3(q.x(), q.y(), z + 0.008), 0.0048, 0.001, sticks));
    stk.push_back(
        capped_cylinder(Vec3(q.x(), q.y(), z + 0.0065), Vec3(q.x(), q.y(), z + 0.012), 0.0095, 0.0028, sticks));
  }
  // Triggers: on the front edge over each grip.
  for (int s = -1; s <= 1; s += 2) {
    Vec3 f = surface_hit(hull, Vec3(s * 0.8 * xl, D, 0.15 * H), Vec3(0, -1, 0), D);
    trg.push_back(rounded_box(at(f.x(), f.y() + 0.003, f.z() + 0.002), Vec3(0.012, 0.0055, 0.0058), 0.003, triggers));
  }
  b.d.shape = unite({hull, unite(btn), unite(stk, 0.001), unite(trg)}, 0.0012);
  b.d.meshing.target_vertices = 7500;
  b.d.meshing.min_feature_m = 0.0035;
}

// Mirrorless / DSLR-style camera looking along +y, z up: a body with the hand grip on the
// right (+x) and the shutter button on it, the lens barrel out of the front, a mode dial and
// (often) a viewfinder hump on top.
void camera(Builder& b) {
  int body = b.part("body", {"hold by sth"});
  int lens = b.part("lens", {"observe sth"});
  int shutter = b.part("shutter button", {"pressed by sth"});
  double W = b.p("width_m", 0.105, 0.14);
  double H = W * b.p("height_ratio", 0.58, 0.7);
  double D = b.p("depth_m", 0.032, 0.045);
  double rl = std::min(b.p("lens_radius_m", 0.024, 0.034), 0.46 * H);
  double ll = b.p("lens_length_m", 0.025, 0.07);
  double gd = b.p("grip_depth_m", 0.012, 0.02);
  double rs = b.p("shutter_radius_m", 0.0045, 0.006);
  bool hump = b.coin("viewfinder_hump", 0.6);
  double xlns = -0.06 * W, zlns = -0.06 * H;
  std::vector<ImplicitPtr> shell{rounded_box(I, Vec3(W / 2, D / 2, H / 2), 0.008, body)};
  double gw = 0.22 * W;
  // The grip: from the middle of the body to gd in front of it.
  double gy = 0.5 * gd + 0.25 * D;
  shell.push_back(rounded_box(at(W / 2 - 0.5 * gw, D / 2 + gd - gy, -0.03 * H), Vec3(0.5 * gw, gy, 0.45 * H),
                              0.45 * std::min(0.5 * gw, gy), body));
  if (hump) shell.push_back(rounded_box(at(xlns, -0.05 * D, H / 2 + 0.006), Vec3(0.021, 0.4 * D, 0.013), 0.007, body));
  auto hull = unite(shell, 0.006);
  auto dial = capped_cylinder(Vec3(-0.33 * W, -0.05 * D, H / 2 - 0.002), Vec3(-0.33 * W, -0.05 * D, H / 2 + 0.006),
                              0.0105, 0.0015, body);
  // Lens: mount ring, a grooved zoom ring, the front ring; the glass recessed.
  Frame f = Frame::rotate(Vec3::UnitX(), -kPi / 2, Vec3(xlns, D / 2 - 0.002, zlns));
  auto barrel = lathe(f,
                      {{0, 0},
                       {1.02 * rl, 0},
                       {1.02 * rl, 0.006},
                       {0.97 * rl, 0.008},
                       {0.97 * rl, ll - 0.01},
                       {1.03 * rl, ll - 0.004},
                       {1.03 * rl, ll},
                       {0, ll}},
                      lens);
  std::vector<ImplicitPtr> grooves;
  for (double y = 0.013; y < ll - 0.014; y += 0.0045)
    grooves.push_back(torus(Frame::rotate(Vec3::UnitX(), -kPi / 2, Vec3(xlns, D / 2 - 0.002 + y, zlns)),
                            0.97 * rl + 0.0003, 0.001, lens));
  if (!grooves.empty()) barrel = subtract(barrel, unite(grooves), 0.0003);
  auto glass = capped_cylinder(Vec3(xlns, D / 2 - 0.002 + ll - 0.004, zlns), Vec3(xlns, D / 2 + ll + 0.01, zlns),
                               0.8 * rl, 0.001, lens);
  barrel = subtract(barrel, glass, 0.001);
  // Shutter: on top of the grip, near its front.
  double xs = W / 2 - 0.5 * gw, ys = D / 2 - 0.2 * gd;
  double zs = surface_hit(hull, Vec3(xs, ys, H), Vec3(0, 0, -1), H).z();
  auto sh = capped_cylinder(Vec3(xs, ys, zs - 0.002), Vec3(xs, ys, zs + 0.0028), rs, 0.0012, shutter);
  b.d.shape = unite({hull, dial, barrel, sh}, 0.0015);
  b.d.meshing.target_vertices = 6000;
  b.d.meshing.min_feature_m = 0.005;
}

}  // namespace oakink::oak::detail
