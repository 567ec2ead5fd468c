#include "oakink/oak/library.hpp"

#include <cmath>
#include <cstdio>
#include <functional>

#include "oakink/core/errors.hpp"
#include "oakink/oak/library_builder.hpp"
#include "oakink/oak/taxonomy.hpp"

namespace oakink::oak {

// The generators below are the containers, tools and functools of the first release; the other
// tools and devices are in library_tools.cpp and library_devices.cpp. All draw from the Builder
// of library_builder.hpp; the registry at the end lists them all.
using namespace detail;

namespace {

// ---------------------------------------------------------------- containers

void mug(Builder& b) {
  int body = b.part("body", {"contain sth", "hold by sth"});
  int handle = b.part("handle", {"handled by sth"});
  double H = b.p("height_m", 0.082, 0.115);
  double Rt = b.p("top_radius_m", 0.036, 0.045);
  double Rb = Rt * b.p("bottom_ratio", 0.84, 1.0);
  double t = b.p("wall_m", 0.0045, 0.006);
  double tb = b.p("bottom_m", 0.006, 0.009);
  double rh = b.p("handle_thickness_m", 0.0055, 0.0075);
  double hz = H * b.p("handle_height_ratio", 0.46, 0.56);
  double Rh = std::min(b.p("handle_radius_m", 0.022, 0.03), std::min(hz, H - hz) - rh - 0.005);
  const double c = 0.004;
  auto outer = lathe(I, {{0, 0}, {Rb - c, 0}, {Rb, c}, {Rt, H}, {0, H}}, body);
  double Rz = Rb + (Rt - Rb) * hz / H;
  auto h = torus(Frame::rotate(Vec3::UnitX(), kPi / 2, Vec3(Rz + 0.3 * Rh, 0, hz)), Rh, rh, handle);
  auto cavity = lathe(I,
                      {{0, tb}, {Rb - t - 0.003, tb}, {Rb - t, tb + 0.003}, {Rt - t, H}, {Rt - t, H + 0.02}, {0, H + 0.02}},
                      body);
  b.d.shape = subtract(unite({outer, h}, 0.004), cavity, 0.0015);
  b.d.meshing.target_vertices = 5500;
  b.d.meshing.min_feature_m = t;
}

void cup(Builder& b) {
  int body = b.part("body", {"contain sth", "hold by sth"});
  double H = b.p("height_m", 0.085, 0.125);
  double Rt = b.p("top_radius_m", 0.034, 0.044);
  double Rb = Rt * b.p("bottom_ratio", 0.62, 0.82);
  double t = b.p("wall_m", 0.0035, 0.0045);
  const double c = 0.003, tb = 0.006;
  auto outer = lathe(I, {{0, 0}, {Rb - c, 0}, {Rb, c}, {Rt, H}, {0, H}}, body);
  auto lip = torus(at(0, 0, H - 0.4 * t), Rt - 0.5 * t, 0.75 * t, body);
  auto cavity = lathe(I, {{0, tb}, {Rb - t - c, tb}, {Rb - t, tb + c}, {Rt - t, H}, {Rt - t, H + 0.02}, {0, H + 0.02}}, body);
  b.d.shape = subtract(unite({outer, lip}, 0.001), cavity, 0.001);
  b.d.meshing.target_vertices = 5000;
  b.d.meshing.min_feature_m = t;
}

void bowl(Builder& b) {
  int body = b.part("body", {"contain sth", "hold by sth"});
  double R = b.p("radius_m", 0.06, 0.085);
  double h = b.p("height_m", 0.045, 0.07);
  double t = b.p("wall_m", 0.004, 0.0055);
  double Rf = R * b.p("foot_ratio", 0.35, 0.5);
  double hf = b.p("foot_height_m", 0.005, 0.009);
  std::vector<P2> curve;
  const int n = 28;
  for (int k = 0; k <= n; ++k) {
    double phi = 0.5 * kPi * k / n;
    curve.push_back(P2(R * std::sin(phi), h - h * std::cos(phi)));
  }
  std::vector<P2> outer_poly = curve;
  outer_poly.push_back(P2(0, h));
  auto outer = lathe(I, outer_poly, body);
  auto foot = capped_cylinder(Vec3(0, 0, 0), Vec3(0, 0, hf + 0.004), Rf, 0.0015, body);
  std::vector<P2> inner;
  for (int k = 0; k <= n; ++k) {
    double phi = 0.5 * kPi * k / n;
    inner.push_back(P2((R - t) * std::sin(phi), h - (h - t) * std::cos(phi)));
  }
  auto cavity = lathe(I, cavity_from(inner, h + 0.02), body);
  b.d.shape = subtract(unite({outer, foot}, 0.004), cavity, 0.001);
  b.d.meshing.target_vertices = 5000;
  b.d.meshing.min_feature_m = t;
}

void can(Builder& b) {
  int body = b.part("body", {"contain sth", "hold by sth"});
  int lid = b.part("lid", {"cover sth"});
  double H = b.p("height_m", 0.095, 0.125);
  double R = b.p("radius_m", 0.03, 0.034);
  auto outer = lathe(I,
                     {{0, 0},
                      {R - 0.007, 0},
                      {R, 0.008},
                      {R, H - 0.012},
                      {R - 0.004, H - 0.003},
                      {R - 0.004, H},
                      {0, H}},
                     body);
  auto recess = capped_cylinder(Vec3(0, 0, H - 0.003), Vec3(0, 0, H + 0.01), R - 0.009, 0.0005, lid);
  auto dome = ellipsoid(I, Vec3(R - 0.009, R - 0.009, 0.005), body);
  b.d.shape = subtract(subtract(outer, recess, 0.001), dome, 0.001);
  b.d.meshing.target_vertices = 4500;
  b.d.meshing.min_feature_m = 0.004;
}

void cylinder_bottle(Builder& b) {
  int body = b.part("body", {"contain sth", "hold by sth"});
  int cap = b.part("cap", {"cover sth", "screwed by sth", "unscrewed by sth"});
  double H = b.p("height_m", 0.18, 0.25);
  double R = b.p("radius_m", 0.028, 0.038);
  double Rn = b.p("neck_radius_m", 0.0105, 0.0145);
  double neck = b.p("neck_length_m", 0.012, 0.025);
  double shoulder = b.p("shoulder_m", 0.025, 0.05);
  double hc = b.p("cap_height_m", 0.013, 0.022);
  double waist = b.p("waist_ratio", 0.0, 0.08);
  double zs1 = H - hc - neck, zs0 = zs1 - shoulder;
  std::vector<P2> poly{{0, 0}, {R - 0.004, 0}};
  for (int k = 0; k <= 10; ++k) {
    double z = 0.004 + (zs0 - 0.004) * k / 10.0;
    poly.push_back(P2(R * (1 - waist * std::sin(kPi * k / 10.0)), z));
  }
  for (int k = 1; k <= 10; ++k) {
    double u = k / 10.0;
    poly.push_back(P2(Rn + (R - Rn) * 0.5 * (1 + std::cos(kPi * u)), zs0 + u * shoulder));
  }
  poly.push_back(P2(Rn, H - 0.4 * hc));
  poly.push_back(P2(0, H - 0.4 * hc));
  auto bottle = lathe(I, poly, body);
  auto c = capped_cylinder(Vec3(0, 0, H - hc), Vec3(0, 0, H), Rn + 0.0025, 0.0015, cap);
  b.d.shape = unite({bottle, c}, 0.0008);
  b.d.meshing.target_vertices = 5500;
  b.d.meshing.min_feature_m = 0.005;
}

void lotion_bottle(Builder& b) {
  int body = b.part("body", {"contain sth", "hold by sth"});
  int collar = b.part("collar", {"cover sth", "screwed by sth", "unscrewed by sth"});
  int pump = b.part("pump", {"pump out sth", "pressed by sth"});
  int nozzle = b.part("nozzle", {"flow out sth"});
  double Hb = b.p("body_height_m", 0.11, 0.16);
  double W = b.p("width_m", 0.05, 0.07);
  double D = W * b.p("depth_ratio", 0.55, 1.0);
  double rc = b.p("collar_radius_m", 0.012, 0.016);
  double hc = b.p("collar_height_m", 0.012, 0.02);
  double ls = b.p("stem_length_m", 0.01, 0.022);
  double ln = b.p("nozzle_length_m", 0.02, 0.034);
  auto bottle = rounded_box(at(0, 0, Hb / 2), Vec3(W / 2, D / 2, Hb / 2), 0.45 * std::min(W, D), body);
  auto shoulder = cone(Vec3(0, 0, Hb - 0.012), Vec3(0, 0, Hb + 0.004), 0.45 * std::min(W, D), rc + 0.002, body);
  auto col = capped_cylinder(Vec3(0, 0, Hb - 0.002), Vec3(0, 0, Hb + hc), rc, 0.0015, collar);
  double z0 = Hb + hc;
  auto stem = capped_cylinder(Vec3(0, 0, z0 - 0.003), Vec3(0, 0, z0 + ls + 0.004), 0.0045, 0.001, pump);
  double zh = z0 + ls + 0.008;
  auto head = rounded_box(at(0.004, 0, zh), Vec3(0.015, 0.011, 0.0075), 0.005, pump);
  auto noz = capsule(Vec3(0.014, 0, zh + 0.002), Vec3(0.014 + ln, 0, zh - 0.002), 0.0037, nozzle);
  b.d.shape = unite({bottle, shoulder, col, stem, head, noz}, 0.0015);
  b.d.meshing.target_vertices = 5500;
  b.d.meshing.min_feature_m = 0.0065;
}

void trigger_sprayer(Builder& b) {
  int body = b.part("body", {"contain sth", "hold by sth"});
  int head = b.part("head", {"hold by sth"});
  int trigger = b.part("trigger", {"trigger sth", "pressed by sth"});
  int nozzle = b.part("nozzle", {"spray sth"});
  double Hb = b.p("body_height_m", 0.14, 0.2);
  double W = b.p("width_m", 0.07, 0.09);
  double D = b.p("depth_m", 0.04, 0.055);
  double lt = b.p("trigger_length_m", 0.028, 0.038);
  double hn = lt - 0.006 + b.p("neck_extra_m", 0.0, 0.01);
  double Lh = b.p("head_length_m", 0.065, 0.085);
  double hh = b.p("head_height_m", 0.034, 0.044);
  auto bottle = rounded_box(at(0, 0, Hb / 2), Vec3(W / 2, D / 2, Hb / 2), 0.016, body);
  auto shoulder = cone(Vec3(0, 0, Hb - 0.012), Vec3(0, 0, Hb + 0.006), 0.45 * D, 0.0145, body);
  auto neck = capped_cylinder(Vec3(0, 0, Hb), Vec3(0, 0, Hb + hn), 0.0135, 0.001, body);
  double zc = Hb + hn - 0.002;
  auto cap = capped_cylinder(Vec3(0, 0, zc), Vec3(0, 0, zc + 0.016), 0.0175, 0.002, head);
  double zh0 = zc + 0.014;
  double xf = Lh - 0.022;  // front face of the shroud
  auto shroud = rounded_box(at(Lh / 2 - 0.022, 0, zh0 + hh / 2), Vec3(Lh / 2, 0.016, hh / 2), 0.009, head);
  auto noz = capped_cylinder(Vec3(xf - 0.004, 0, zh0 + 0.7 * hh), Vec3(xf + 0.012, 0, zh0 + 0.7 * hh), 0.0065, 0.002, nozzle);
  double xt = xf - 0.009, zt = zh0 + 0.008 - lt / 2;
  auto trig = rounded_box(Frame::rotate(Vec3::UnitY(), 0.22, Vec3(xt, 0, zt)), Vec3(0.0045, 0.0085, lt / 2), 0.003, trigger);
  b.d.shape = unite({bottle, shoulder, neck, cap, shroud, noz, trig}, 0.002);
  b.d.meshing.target_vertices = 6500;
  b.d.meshing.min_feature_m = 0.007;
}

void box(Builder& b) {
  int body = b.part("body", {"contain sth", "hold by sth"});
  int lid = b.part("lid", {"cover sth"});
  double W = b.p("width_m", 0.08, 0.2);
  double D = b.p("depth_m", 0.05, 0.14);
  double H = b.p("height_m", 0.03, 0.11);
  double r = b.p("rounding_m", 0.002, 0.005);
  double lh = H * b.p("lid_ratio", 0.18, 0.3);
  auto base = rounded_box(at(0, 0, H / 2), Vec3(W / 2, D / 2, H / 2), r, body);
  auto top = rounded_box(at(0, 0, H - lh / 2), Vec3(W / 2 + 0.0015, D / 2 + 0.0015, lh / 2 + 0.0005), r, lid);
  b.d.shape = unite({base, top});
  b.d.meshing.target_vertices = 4000;
}

void teapot(Builder& b) {
  int body = b.part("body", {"contain sth", "hold by sth"});
  int spout = b.part("spout", {"flow out sth"});
  int handle = b.part("handle", {"handled by sth"});
  int lid = b.part("lid", {"cover sth"});
  double R = b.p("radius_m", 0.065, 0.085);
  double Hb = b.p("body_height_m", 0.085, 0.12);
  double rh = b.p("handle_thickness_m", 0.006, 0.0075);
  double Rh = std::min(b.p("handle_radius_m", 0.03, 0.04), 0.5 * Hb - rh - 0.008);
  double ls = b.p("spout_length_m", 0.045, 0.065);
  double zc = 0.45 * Hb, az = zc / 0.8;
  std::vector<P2> poly{{0, 0}};
  const int n = 24;
  for (int k = 0; k <= n; ++k) {
    double z = Hb * k / n;
    double u = (z - zc) / az;
    poly.push_back(P2(R * std::sqrt(std::max(0.0, 1 - u * u)), z));
  }
  double rtop = poly.back().x();
  poly.push_back(P2(0, Hb));
  auto pot = lathe(I, poly, body);
  auto cover = lathe(I,
                     {{0, Hb - 0.004},
                      {rtop + 0.006, Hb - 0.004},
                      {rtop + 0.006, Hb + 0.002},
                      {0.6 * rtop, Hb + 0.012},
                      {0, Hb + 0.014}},
                     lid);
  auto knob = ellipsoid(at(0, 0, Hb + 0.018), Vec3(0.008, 0.008, 0.007), lid);
  Vec3 s0(0.75 * R, 0, 0.35 * Hb), s1(R + 0.6 * ls, 0, 0.6 * Hb), s2(R + ls, 0, 0.98 * Hb);
  auto sp = unite({round_cone(s0, s1, 0.016, 0.011, spout), round_cone(s1, s2, 0.011, 0.0088, spout)}, 0.006);
  Vec3 dir = (s2 - s1).normalized();
  auto bore = capsule(s1 + 0.55 * (s2 - s1), s2 + 0.02 * dir, 0.003, spout);
  auto hd = torus(Frame::rotate(Vec3::UnitX(), kPi / 2, Vec3(-R - 0.25 * Rh, 0, 0.5 * Hb)), Rh, rh, handle);
  b.d.shape = unite({pot, cover, knob, subtract(sp, bore, 0.001), hd}, 0.004);
  b.d.meshing.target_vertices = 7000;
  b.d.meshing.min_feature_m = 0.0055;
}

void wineglass(Builder& b) {
  int bowl_part = b.part("bowl", {"contain sth"});
  int stem = b.part("stem", {"hold by sth"});
  int base = b.part("base", {"no function"});
  double Rf = b.p("foot_radius_m", 0.03, 0.04);
  double tf = b.p("foot_thickness_m", 0.004, 0.006);
  double Hs = b.p("stem_height_m", 0.05, 0.085);
  double rs = b.p("stem_radius_m", 0.0035, 0.0048);
  double hb = b.p("bowl_height_m", 0.08, 0.11);
  double Rb = b.p("bowl_radius_m", 0.037, 0.047);
  double Rr = Rb * b.p("rim_ratio", 0.72, 0.92);
  double t = b.p("wall_m", 0.0032, 0.004);
  const double um = 0.45;
  double z0 = tf + Hs;
  std::vector<P2> curve;
  const int n = 30;
  for (int k = 0; k <= n; ++k) {
    double u = double(k) / n, r;
    if (u < um) {
      double v = (u - um) / um;
      r = Rb * std::sqrt(std::max(0.0, 1 - v * v));
    } else {
      r = Rr + (Rb - Rr) * std::cos(0.5 * kPi * (u - um) / (1 - um));
    }
    curve.push_back(P2(r, z0 + u * hb));
  }
  std::vector<P2> outer_poly = curve;
  outer_poly.push_back(P2(0, z0 + hb));
  auto cup_outer = lathe(I, outer_poly, bowl_part);
  auto cavity = lathe(I, cavity_from(offset_inward(curve, t), z0 + hb + 0.02), bowl_part);
  auto glass = subtract(cup_outer, cavity, 0.001);
  auto st = capped_cylinder(Vec3(0, 0, tf - 0.001), Vec3(0, 0, z0 + 0.006), rs, 0, stem);
  auto foot = lathe(I, {{0, 0}, {Rf - 0.002, 0}, {Rf, 0.002}, {0.9 * Rf, tf}, {0, tf + 0.003}}, base);
  b.d.shape = unite({glass, st, foot}, 0.006);
  b.d.meshing.target_vertices = 6000;
  b.d.meshing.min_feature_m = t;
}

// ---------------------------------------------------------------- tools

void knife(Builder& b) {
  int blade = b.part("blade", {"cut sth", "stab sth"});
  int handle = b.part("handle", {"handled by sth"});
  double L = b.p("length_m", 0.19, 0.29);
  double Lh = L * b.p("handle_ratio", 0.36, 0.44);
  double hb = b.p("blade_height_m", 0.017, 0.035);
  double tb = b.p("blade_thickness_m", 0.0022, 0.003);
  double hh = b.p("handle_height_m", 0.017, 0.024);
  double th = b.p("handle_thickness_m", 0.012, 0.017);
  double edge_start = b.p("edge_curve_start", 0.35, 0.6);
  double Lb = L - Lh;
  auto hd = rounded_box(at(Lh / 2, 0, 0), Vec3(Lh / 2, hh / 2, th / 2), 0.4 * std::min(hh, th), handle);
  auto bolster = rounded_box(at(Lh - 0.002, 0, 0), Vec3(0.004, 0.45 * hh, 0.32 * th), 0.0025, handle);
  double ys = hh / 2 - 0.002, ye = ys - hb;
  double xtip = L - 0.0005, ytip = ys - 0.15 * hb;
  auto slab = rounded_box(at(Lh + Lb / 2 - 0.002, 0.5 * (ys + ye), 0), Vec3(Lb / 2 + 0.002, hb / 2, tb / 2), 0.45 * tb, blade);
  // Edge: straight, then a circular arc up to the tip; spine: straight, then an arc down.
  double x0 = Lh + edge_start * Lb;
  double Rc = ((xtip - x0) * (xtip - x0) + (ytip - ye) * (ytip - ye)) / (2 * (ytip - ye));
  auto edge = unite({capped_cylinder(Vec3(x0, ye + Rc, -0.01), Vec3(x0, ye + Rc, 0.01), Rc, 0, blade),
                     rounded_box(at(x0 - Lb, ys - hb / 2, 0), Vec3(Lb, hb, 0.01), 0, blade)});
  double x1 = Lh + 0.8 * Lb;
  double Rs = ((xtip - x1) * (xtip - x1) + (ys - ytip) * (ys - ytip)) / (2 * (ys - ytip));
  auto spine = unite({capped_cylinder(Vec3(x1, ys - Rs, -0.01), Vec3(x1, ys - Rs, 0.01), Rs, 0, blade),
                      rounded_box(at(x1 - Lb, ys - hb / 2, 0), Vec3(Lb, hb, 0.01), 0, blade)});
  auto bl = intersect(intersect(slab, edge), spine);
  b.d.shape = unite({hd, bolster, bl}, 0.0015);
  b.d.meshing.target_vertices = 6500;
  b.d.meshing.min_feature_m = tb;
}

void screwdriver(Builder& b) {
  int handle = b.part("handle", {"handled by sth"});
  int shaft = b.part("shaft", {"tighten sth", "loosen sth"});
  double Lh = b.p("handle_length_m", 0.08, 0.115);
  double rh = b.p("handle_radius_m", 0.012, 0.017);
  double Ls = b.p("shaft_length_m", 0.06, 0.14);
  double rs = b.p("shaft_radius_m", 0.0025, 0.0038);
  bool flat = b.coin("flat_tip", 0.5);
  auto core = unite({round_cone(Vec3(0.006, 0, 0), Vec3(Lh - 0.012, 0, 0), 0.85 * rh, rh, handle),
                     round_cone(Vec3(Lh - 0.014, 0, 0), Vec3(Lh + 0.006, 0, 0), 0.9 * rh, 2.2 * rs, handle)},
                    0.006);
  std::vector<ImplicitPtr> flutes;
  for (int k = 0; k < 6; ++k) {
    double a = 2 * kPi * k / 6;
    Vec3 off(0, 1.05 * rh * std::cos(a), 1.05 * rh * std::sin(a));
    flutes.push_back(capsule(Vec3(0.016, 0, 0) + off, Vec3(Lh - 0.022, 0, 0) + off, 0.22 * rh, handle));
  }
  auto hd = subtract(core, unite(flutes), 0.002);
  double x1 = Lh + Ls;
  auto sh = capped_cylinder(Vec3(Lh - 0.002, 0, 0), Vec3(x1, 0, 0), rs, 0.0004, shaft);
  ImplicitPtr tip;
  double feature = 2 * rs;
  if (flat) {
    double tt = std::max(0.0024, 0.7 * rs);
    tip = intersect(cone(Vec3(x1 - 0.001, 0, 0), Vec3(x1 + 0.009, 0, 0), rs, 1.05 * rs, shaft),
                    rounded_box(at(x1 + 0.004, 0, 0), Vec3(0.0062, 2 * rs, tt / 2), 0.0003, shaft));
    tip = unite({tip, cone(Vec3(x1 - 0.012, 0, 0), Vec3(x1 + 0.0005, 0, 0), rs, tt / 2 + 0.0003, shaft)}, 0.0005);
    feature = tt;
  } else {
    tip = round_cone(Vec3(x1 - 0.001, 0, 0), Vec3(x1 + 0.008, 0, 0), rs, 0.0009, shaft);
  }
  b.d.shape = unite({hd, sh, tip}, 0.0015);
  b.d.meshing.target_vertices = 5000;
  b.d.meshing.min_feature_m = feature;
}

void hammer(Builder& b) {
  int head = b.part("head", {"knock sth"});
  int handle = b.part("handle", {"handled by sth"});
  double L = b.p("handle_length_m", 0.26, 0.33);
  double wy = b.p("handle_half_width_m", 0.011, 0.014);
  double wz = b.p("handle_half_depth_m", 0.015, 0.019);
  double Lhd = b.p("head_length_m", 0.1, 0.13);
  double rf = b.p("face_radius_m", 0.013, 0.016);
  auto hd = rounded_box(at(L / 2, 0, 0), Vec3(L / 2, wy, wz), 0.8 * std::min(wy, wz), handle);
  double xh = L - 0.016;
  auto neck = rounded_box(at(xh, 0, 0), Vec3(0.018, 0.0135, 0.022), 0.005, head);
  auto face = capped_cylinder(Vec3(xh, 0, 0), Vec3(xh, 0, 0.45 * Lhd), rf, 0.002, head);
  // The claw: a tapering blade curving back towards the handle, thin along the handle (x) and
  // as wide as the face across it (y), split by a V slot at its end.
  const double sx = 0.55;
  const Vec3 c[4] = {Vec3(0, 0, -0.004), Vec3(-0.004 / sx, 0, -0.3 * Lhd), Vec3(-0.014 / sx, 0, -0.48 * Lhd),
                     Vec3(-0.028 / sx, 0, -0.58 * Lhd)};
  const double rc[4] = {0.95 * rf, 0.85 * rf, 0.65 * rf, 0.4 * rf};
  std::vector<ImplicitPtr> blade;
  for (int k = 0; k < 3; ++k) blade.push_back(round_cone(c[k], c[k + 1], rc[k], rc[k + 1], head));
  auto claw = transformed(at(xh, 0, 0), scaled(unite(blade, 0.004), Vec3(sx, 1, 1)));
  auto slot = rounded_box(Frame::rotate(Vec3::UnitY(), 0.5, Vec3(xh - 0.02, 0, -0.5 * Lhd)), Vec3(0.03, 0.0022, 0.12 * Lhd),
                          0.001, head);
  auto metal = subtract(unite({neck, face, claw}, 0.006), slot, 0.001);
  b.d.shape = unite({hd, metal}, 0.003);
  b.d.meshing.target_vertices = 5500;
  b.d.meshing.min_feature_m = 0.004;
}

void pen(Builder& b) {
  int body = b.part("body", {"hold by sth"});
  int tip = b.part("tip", {"draw sth"});
  int cap = b.part("cap", {"cover sth"});
  int clip = b.part("clip", {"attach to sth"});
  double L = b.p("length_m", 0.13, 0.15);
  double r = b.p("radius_m", 0.0045, 0.006);
  double Lc = L * b.p("cap_ratio", 0.38, 0.45);
  double lt = b.p("tip_length_m", 0.012, 0.018);
  auto bd = capped_cylinder(Vec3(lt, 0, 0), Vec3(L - 0.004, 0, 0), r, 0.0008, body);
  auto tp = unite({cone(Vec3(lt + 0.001, 0, 0), Vec3(0.0015, 0, 0), 0.85 * r, 0.001, tip),
                   capsule(Vec3(0.0012, 0, 0), Vec3(0.0015, 0, 0), 0.0011, tip)},
                  0.0005);
  auto cp = capped_cylinder(Vec3(L - Lc, 0, 0), Vec3(L, 0, 0), r + 0.0008, 0.0012, cap);
  const double gap = 0.0013, tc = 0.0015;
  double zc = r + 0.0008 + gap + tc / 2;
  double x0 = L - 0.75 * Lc, x1 = L - 0.003;
  auto arm = rounded_box(at(0.5 * (x0 + x1), 0, zc), Vec3(0.5 * (x1 - x0), 0.0022, tc / 2), 0.0006, clip);
  auto bridge = rounded_box(at(L - 0.006, 0, 0.5 * (r + zc)), Vec3(0.003, 0.0022, 0.5 * (zc - r) + tc / 2), 0.0006, clip);
  // The clip's end bead rests on the cap, as on a real pen: the clip is a closed loop.
  auto bead = ellipsoid(at(x0 + 0.002, 0, 0.5 * (r + 0.0008 + zc)), Vec3(0.003, 0.0024, 0.5 * (zc - r)), clip);
  b.d.shape = unite({bd, tp, cp, arm, bridge, bead}, 0.0005);
  b.d.meshing.target_vertices = 5000;
  b.d.meshing.min_feature_m = gap;
}

void toothbrush(Builder& b) {
  int handle = b.part("handle", {"handled by sth"});
  int head = b.part("head", {"brush sth"});
  double L = b.p("length_m", 0.17, 0.195);
  double rg = b.p("grip_radius_m", 0.0065, 0.0085);
  double flat = b.p("flatness", 0.62, 0.8);
  auto grip = scaled(round_cone(Vec3(0.006, 0, 0), Vec3(0.105, 0, 0), rg, 0.8 * rg, handle), Vec3(1, 1, flat));
  auto neck = round_cone(Vec3(0.1, 0, 0), Vec3(L - 0.027, 0, 0.0015), 0.78 * rg * flat, 0.0032, handle);
  auto hd = rounded_box(at(L - 0.0145, 0, 0.0015), Vec3(0.0145, 0.0058, 0.003), 0.0027, head);
  auto bristles = rounded_box(at(L - 0.015, 0, 0.0015 + 0.003 + 0.0055), Vec3(0.0125, 0.005, 0.006), 0.0015, head);
  b.d.shape = unite({grip, neck, hd, bristles}, 0.003);
  b.d.meshing.target_vertices = 5000;
  b.d.meshing.min_feature_m = 0.0055;
}

void frying_pan(Builder& b) {
  int body = b.part("body", {"contain sth"});
  int handle = b.part("handle", {"handled by sth"});
  double R = b.p("radius_m", 0.1, 0.135);
  double d = b.p("depth_m", 0.035, 0.05);
  double t = b.p("wall_m", 0.0045, 0.006);
  double Rb = R * b.p("bottom_ratio", 0.75, 0.85);
  double Lh = b.p("handle_length_m", 0.16, 0.21);
  double ang = b.p("handle_angle_rad", 0.08, 0.25);
  std::vector<P2> curve{{0, 0}, {Rb - 0.012, 0}, {Rb - 0.005, 0.0015}, {Rb - 0.0015, 0.005}, {Rb, 0.01}};
  for (int k = 1; k <= 8; ++k) curve.push_back(P2(Rb + (R - Rb) * k / 8.0, 0.01 + (d - 0.01) * k / 8.0));
  std::vector<P2> outer_poly = curve;
  outer_poly.push_back(P2(0, d));
  auto outer = lathe(I, outer_poly, body);
  auto inner = lathe(I, cavity_from(offset_inward(curve, t), d + 0.03), body);
  auto pan = subtract(outer, inner, 0.002);
  Vec3 a(R - 0.006, 0, d - 0.012);
  Frame f = Frame::rotate(Vec3::UnitY(), -ang, a);
  Vec3 axis = f.R.col(0);
  Frame fm = f;
  fm.t = a + 0.5 * Lh * axis;
  auto grip = rounded_box(fm, Vec3(Lh / 2, 0.011, 0.0075), 0.006, handle);
  Vec3 hole = a + (Lh - 0.022) * axis, up = f.R.col(2);
  auto hl = capped_cylinder(hole - 0.02 * up, hole + 0.02 * up, 0.0045, 0, handle);
  b.d.shape = unite({pan, subtract(grip, hl, 0.001)}, 0.006);
  b.d.meshing.target_vertices = 7000;
  b.d.meshing.min_feature_m = t;
}

// ---------------------------------------------------------------- functools

void flashlight(Builder& b) {
  int body = b.part("body", {"hold by sth"});
  int head = b.part("head", {"illuminate sth"});
  int sw = b.part("switch", {"pressed by sth"});
  double Lb = b.p("body_length_m", 0.1, 0.17);
  double r = b.p("radius_m", 0.012, 0.017);
  double Lhd = b.p("head_length_m", 0.025, 0.045);
  double rh = r * b.p("head_ratio", 1.25, 1.7);
  auto tube = capped_cylinder(Vec3(0, 0, 0), Vec3(Lb, 0, 0), r, 0.003, body);
  std::vector<ImplicitPtr> grooves;
  for (int k = 0; k < 3; ++k)
    grooves.push_back(torus(Frame::rotate(Vec3::UnitY(), kPi / 2, Vec3(0.014 + 0.008 * k, 0, 0)), r + 0.0006, 0.0022, body));
  auto bd = subtract(tube, unite(grooves), 0.0005);
  auto hd = cone(Vec3(Lb - 0.004, 0, 0), Vec3(Lb + Lhd, 0, 0), r, rh, head);
  auto lens = capped_cylinder(Vec3(Lb + Lhd - 0.003, 0, 0), Vec3(Lb + Lhd + 0.01, 0, 0), rh - 0.0035, 0, head);
  auto s = rounded_box(at(0.7 * Lb, 0, r + 0.0012), Vec3(0.007, 0.005, 0.0025), 0.002, sw);
  b.d.shape = unite({bd, subtract(hd, lens, 0.001), s}, 0.003);
  b.d.meshing.target_vertices = 5000;
  b.d.meshing.min_feature_m = 0.003;
}

void mouse(Builder& b) {
  int body = b.part("body", {"control sth", "hold by sth"});
  int left = b.part("left button", {"pressed by sth"});
  int right = b.part("right button", {"pressed by sth"});
  int wheel = b.part("wheel", {"pressed by sth"});
  double L = b.p("length_m", 0.095, 0.112);
  double W = b.p("width_m", 0.058, 0.068);
  double H = b.p("height_m", 0.034, 0.042);
  double hump = b.p("hump_offset_m", 0.004, 0.012);
  double split = b.p("button_split_ratio", 0.0, 0.12);
  // Front is +x; the shell is a half ellipsoid whose top is shifted back (the palm hump).
  Frame c = at(-hump, 0, 0);
  Vec3 semi(L / 2 + hump, W / 2, H);
  auto top_z = [&](double x) {
    double u = (x + hump) / semi.x();
    return H * std::sqrt(std::max(0.0, 1 - u * u));
  };
  ImplicitPtr shell = intersect(ellipsoid(c, semi, body), above(0, body), 0.002);
  // Seams: along the middle of the front and across behind the buttons, as chains of short
  // capsules centred on the surface (parametrised by angle so no chord dips inside).
  double xb = split * L;
  std::vector<ImplicitPtr> seams;
  const int n = 12;
  double t0 = std::acos(std::clamp((xb + hump) / semi.x(), -1.0, 1.0));
  auto front_pt = [&](double t) { return Vec3(-hump + semi.x() * std::cos(t), 0, H * std::sin(t)); };
  for (int k = 0; k < n; ++k) seams.push_back(capsule(front_pt(t0 * k / n), front_pt(t0 * (k + 1) / n), 0.0014, body));
  double u = (xb + hump) / semi.x(), shrink = std::sqrt(std::max(0.0, 1 - u * u));
  double by = semi.y() * shrink, bz = H * shrink;
  double s0 = std::acos(std::min(1.0, 0.4 * W / by));
  auto cross_pt = [&](double s) { return Vec3(xb, by * std::cos(s), bz * std::sin(s)); };
  for (int k = 0; k < n; ++k)
    seams.push_back(capsule(cross_pt(s0 + (kPi - 2 * s0) * k / n), cross_pt(s0 + (kPi - 2 * s0) * (k + 1) / n), 0.0014, body));
  double xw = xb + 0.18 * L;
  double zt = top_z(xw);
  auto slot = rounded_box(at(xw, 0, zt), Vec3(0.013, 0.0068, 0.006), 0.002, body);
  shell = subtract(shell, unite(seams), 0.0008);
  shell = subtract(shell, slot, 0.001);
  auto wh = capped_cylinder(Vec3(xw, -0.0035, zt - 0.006), Vec3(xw, 0.0035, zt - 0.006), 0.0085, 0.0015, wheel);
  // The buttons are decals on the top of the shell in front of the cross seam, from the middle
  // seam (y = 0) out to 36% of the width and down to 30% of the height, so they reach the
  // nose and leave the sides to the body.
  auto left_region = rounded_box(at(xb + L / 2, 0.18 * W, H), Vec3(L / 2, 0.18 * W, 0.7 * H), 0, left);
  auto right_region = rounded_box(at(xb + L / 2, -0.18 * W, H), Vec3(L / 2, 0.18 * W, 0.7 * H), 0, right);
  shell = paint(paint(shell, left_region, left), right_region, right);
  b.d.shape = unite({shell, wh}, 0.0005);
  b.d.meshing.target_vertices = 5500;
  b.d.meshing.min_feature_m = 0.0028;
}

void phone(Builder& b) {
  int body = b.part("body", {"hold by sth"});
  int screen = b.part("screen", {"observe sth", "pressed by sth"});
  int buttons = b.part("buttons", {"pressed by sth"});
  double L = b.p("length_m", 0.135, 0.165);
  double W = b.p("width_m", 0.066, 0.078);
  double T = b.p("thickness_m", 0.0075, 0.0095);
  auto slab = rounded_box(I, Vec3(L / 2, W / 2, T / 2), 0.45 * T, body);
  // The screen is the front face inside a 3 mm bezel (a decal, the glass is flush).
  auto glass = rounded_box(at(0, 0, T / 2), Vec3(L / 2 - 0.003, W / 2 - 0.003, 0.0012), 0.002, screen);
  auto power = rounded_box(at(0.15 * L, W / 2 + 0.0002, 0), Vec3(0.011, 0.0012, 0.0016), 0.0008, buttons);
  auto volume = rounded_box(at(0.22 * L, -W / 2 - 0.0002, 0), Vec3(0.016, 0.0012, 0.0016), 0.0008, buttons);
  auto bump = rounded_box(at(L / 2 - 0.02, W / 2 - 0.02, -T / 2), Vec3(0.013, 0.013, 0.0014), 0.005, body);
  b.d.shape = unite({paint(slab, glass, screen), power, volume, bump});
  b.d.meshing.target_vertices = 5000;
  b.d.meshing.min_feature_m = 0.0028;
}

void lightbulb(Builder& b) {
  int bulb = b.part("bulb", {"illuminate sth", "hold by sth"});
  int base = b.part("base", {"connect sth", "screwed by sth", "unscrewed by sth"});
  double Rb = b.p("bulb_radius_m", 0.028, 0.036);
  double rn = b.p("base_radius_m", 0.0125, 0.0135);
  double hs = b.p("base_height_m", 0.02, 0.026);
  double ln = b.p("neck_length_m", 0.015, 0.025);
  std::vector<ImplicitPtr> metal{capped_cylinder(Vec3(0, 0, 0.003), Vec3(0, 0, hs), rn, 0.001, base),
                                 cone(Vec3(0, 0, 0), Vec3(0, 0, 0.0045), 0.0045, 0.8 * rn, base)};
  for (double z = 0.0065; z < hs - 0.003; z += 0.0045) metal.push_back(torus(at(0, 0, z), rn, 0.0011, base));
  double zc = hs + ln + 0.8 * Rb;
  std::vector<P2> poly{{0, hs - 0.002}, {rn, hs - 0.002}, {1.1 * rn, hs + 0.4 * ln}};
  for (int k = 0; k <= 20; ++k) {
    double phi = -0.7 + (0.5 * kPi + 0.7) * k / 20.0;
    poly.push_back(P2(std::max(0.0, Rb * std::cos(phi)), zc + Rb * std::sin(phi)));
  }
  auto glass = lathe(I, poly, bulb);
  b.d.shape = unite({unite(metal, 0.0008), glass}, 0.002);
  b.d.meshing.target_vertices = 5000;
  b.d.meshing.min_feature_m = 0.003;
}

void apple(Builder& b) {
  int body = b.part("body", {"no function"});
  int stem = b.part("stem", {"no function"});
  double R = b.p("radius_m", 0.036, 0.045);
  double sq = b.p("squash", 0.85, 1.0);
  double asym = b.p("asymmetry", 0.95, 1.05);
  double lean = b.p("stem_lean_m", -0.004, 0.004);
  double Hz = R * sq;
  auto flesh = ellipsoid(at(0, 0, Hz), Vec3(R, R * asym, Hz), body);
  auto top = ellipsoid(at(0, 0, 2 * Hz + 0.1 * R), Vec3(0.32 * R, 0.32 * R, 0.3 * R), body);
  auto bottom = ellipsoid(at(0, 0, -0.12 * R), Vec3(0.25 * R, 0.25 * R, 0.22 * R), body);
  auto fruit = subtract(subtract(flesh, top, 0.25 * R), bottom, 0.2 * R);
  auto st = round_cone(Vec3(0, 0, 2 * Hz - 0.2 * R), Vec3(lean, 0.001, 2 * Hz + 0.012), 0.0019, 0.0015, stem);
  b.d.shape = unite({fruit, st}, 0.0015);
  b.d.meshing.target_vertices = 4500;
  b.d.meshing.min_feature_m = 0.003;
}

void banana(Builder& b) {
  int body = b.part("body", {"no function"});
  int stalk = b.part("stalk", {"no function"});
  double Ra = b.p("arc_radius_m", 0.12, 0.17);
  double A = b.p("arc_angle_rad", 1.0, 1.3);
  double rm = b.p("max_radius_m", 0.016, 0.02);
  const int n = 10;
  std::vector<Vec3> c;
  for (int k = 0; k <= n; ++k) {
    double th = -A / 2 + A * k / n;
    c.push_back(Vec3(Ra * std::sin(th), 0, Ra * (1 - std::cos(th))));
  }
  auto radius = [&](int k) { return rm * (0.3 + 0.7 * std::pow(std::sin(kPi * k / n), 0.6)); };
  std::vector<ImplicitPtr> segs;
  for (int k = 0; k < n; ++k) segs.push_back(round_cone(c[std::size_t(k)], c[std::size_t(k + 1)], radius(k), radius(k + 1), body));
  Vec3 tangent = (c[0] - c[1]).normalized();
  auto st = capped_cylinder(c[0] - 0.002 * tangent, c[0] + 0.028 * tangent, 0.0052, 0.0015, stalk);
  b.d.shape = unite({unite(segs, 0.004), st}, 0.003);
  b.d.meshing.target_vertices = 4500;
  b.d.meshing.min_feature_m = 0.006;
}

void donut(Builder& b) {
  int body = b.part("body", {"no function"});
  int icing = b.part("icing", {"no function"});
  double R = b.p("ring_radius_m", 0.034, 0.045);
  double r = b.p("tube_radius_m", 0.015, 0.021);
  double fl = b.p("flatness", 0.75, 0.9);
  double drip = b.p("icing_drip_m", 0.002, 0.005);
  double waves = std::floor(b.p("icing_waves", 5, 9));
  auto dough = scaled(torus(I, R, r, body), Vec3(1, 1, fl));
  // Icing covers the top down to a wavy line; a thin layer blended on and labelled icing.
  double zline = 0.1 * r * fl;
  auto wavy = field([=](const Vec3& p) { return zline + drip * std::sin(waves * std::atan2(p.y(), p.x())) - p.z(); },
                    geom::AABB{Vec3(-R - r, -R - r, -r), Vec3(R + r, R + r, r)}, icing);
  auto layer = intersect(scaled(torus(I, R, r + 0.0012, icing), Vec3(1, 1, fl)), wavy, 0.002);
  b.d.shape = paint(unite({dough, layer}, 0.002), wavy, icing);
  b.d.meshing.target_vertices = 4500;
}

struct Entry {
  const char* category;
  void (*build)(Builder&);
};

const std::vector<Entry>& registry() {
  static const std::vector<Entry> r = {
      {"knife", knife},
      {"screwdriver", screwdriver},
      {"hammer", hammer},
      {"wrench", wrench},
      {"toothbrush", toothbrush},
      {"pen", pen},
      {"frying pan", frying_pan},
      {"drill", drill},
      {"pincer", pincer},
      {"scissors", scissors},
      {"stapler", stapler},
      {"mug", mug},
      {"teapot", teapot},
      {"cup", cup},
      {"can", can},
      {"box", box},
      {"bowl", bowl},
      {"wineglass", wineglass},
      {"cylinder bottle", cylinder_bottle},
      {"trigger sprayer", trigger_sprayer},
      {"lotion bottle", lotion_bottle},
      {"squeeze tube", squeeze_tube},
      {"eyeglasses", eyeglasses},
      {"headphones", headphones},
      {"binoculars", binoculars},
      {"game controller", game_controller},
      {"lightbulb", lightbulb},
      {"camera", camera},
      {"flashlight", flashlight},
      {"mouse", mouse},
      {"phone", phone},
      {"apple", apple},
      {"banana", banana},
      {"donut", donut},
  };
  return r;
}

const Entry* find_entry(const std::string& category) {
  static const Taxonomy taxonomy = Taxonomy::builtin();
  const Category* c = taxonomy.find(category);
  if (!c) return nullptr;
  for (const auto& e : registry())
    if (c->name == e.category) return &e;
  return nullptr;
}

const Entry& entry(const std::string& category) {
  const Entry* e = find_entry(category);
  if (!e) {
    std::string known;
    for (const auto& x : registry()) known += (known.empty() ? "" : ", ") + std::string(x.category);
    throw InvalidInputError("no procedural generator for category '" + category + "'; generators exist for: " + known);
  }
  return *e;
}

}  // namespace

std::vector<std::string> procedural_categories() {
  std::vector<std::string> out;
  const Taxonomy taxonomy = Taxonomy::builtin();
  for (const auto& c : taxonomy.categories())
    if (find_entry(c.name)) out.push_back(c.name);
  return out;
}

bool has_generator(const std::string& category) { return find_entry(category) != nullptr; }

std::string generator_name(const std::string& category) {
  return "oakink.procedural." + slug(entry(category).category) + "/1";
}

Design design_object(const std::string& category, std::uint64_t seed) {
  const Entry& e = entry(category);
  Builder b;
  b.d.category = e.category;
  b.rng.s = seed ^ fnv1a(e.category);
  e.build(b);
  return std::move(b.d);
}

std::uint64_t instance_seed(std::uint64_t base_seed, const std::string& category, int index) {
  Rng r{base_seed * 0x9E3779B97F4A7C15ull ^ fnv1a(normalize_name(category)) ^ (std::uint64_t(index) << 32)};
  r.next();
  return r.next();
}

Object generate_object(const std::string& category, std::uint64_t seed, const GenerateOptions& options,
                       MeshingReport* report) {
  Design d = design_object(category, seed);
  MeshingOptions m = d.meshing;
  if (options.target_vertices > 0) m.target_vertices = options.target_vertices;
  Object o;
  char hex[17];
  std::snprintf(hex, sizeof hex, "%016llx", static_cast<unsigned long long>(seed));
  o.id = options.id.empty() ? "proc-" + slug(d.category) + "-" + hex : options.id;
  o.name = d.category + " " + std::string(hex).substr(0, 6);
  o.category = d.category;
  o.source = Source::Procedural;
  o.mesh = mesh_implicit(*d.shape, m, report);
  center_on_bounding_box(o.mesh);
  for (const auto& p : d.parts) o.parts.push_back({p.name, {}, p.phrases, 0});
  parts_from_labels(o.parts, o.mesh.labels);
  o.provenance.generator = generator_name(d.category);
  o.provenance.seed = seed;
  o.provenance.params = d.params;
  o.num_vertices = o.mesh.num_vertices();
  o.num_faces = o.mesh.num_faces();
  return o;
}

}  // namespace oakink::oak
