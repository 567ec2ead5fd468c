// Procedural generators of hand tools and dispensers: wrench, drill, pincer, scissors, stapler,
// squeeze tube. Conventions as in library.cpp: sizes in metres, the parts declared first (their
// index is the label the primitives carry), every shape parameter drawn through b.p / b.coin.
#include <cmath>

#include "oakink/oak/library_builder.hpp"

namespace oakink::oak::detail {

namespace {

// A prism along z (|z| <= half_z) whose cross-section is the regular hexagon with the given
// distance across flats, rotated by `angle` about z, centred at c.
ImplicitPtr hex_prism(const Vec3& c, double across_flats, double angle, double half_z, int part) {
  std::vector<ImplicitPtr> slabs;
  for (int k = 0; k < 3; ++k) {
    Frame f = Frame::rotate(Vec3::UnitZ(), angle + kPi * k / 3, c);
    slabs.push_back(rounded_box(f, Vec3(across_flats, across_flats / 2, half_z), 0, part));
  }
  return intersect(intersect(slabs[0], slabs[1]), slabs[2]);
}

}  // namespace

// Combination spanner lying flat (z is its thickness): an open jaw at +x turned by the usual
// 15 degrees, a 12-point ring at -x, a flat handle between (genus 1: the ring).
void wrench(Builder& b) {
  int handle = b.part("handle", {"handled by sth"});
  int open_end = b.part("open end", {"tighten sth", "loosen sth"});
  int ring_end = b.part("ring end", {"tighten sth", "loosen sth"});
  double nut = b.p("opening_m", 0.008, 0.019);  // across flats of the nut it fits
  double L = 0.045 + nut * b.p("length_per_opening", 8.5, 11.0);
  double T = b.p("thickness_m", 0.0045, 0.0065);
  double wr = b.p("handle_width_ratio", 0.9, 1.15);
  double jaw = b.p("jaw_angle_rad", 0.2, 0.3);
  double Ro = 0.9 * nut + 0.0065;  // open head radius
  double Rr = 0.75 * nut + 0.005;  // ring head radius
  double Th = 1.2 * T;             // heads are thicker than the handle
  double W = wr * (0.75 * nut + 0.008);
  double Lc = L - Ro - Rr;  // ring centre at x = 0, open head centre at x = Lc
  // The handle runs between the heads, a flat bar with rounded edges.
  double xa = 0.6 * Rr, xb = Lc - 0.6 * Ro;
  auto hd = rounded_box(at(0.5 * (xa + xb), 0, 0), Vec3(0.5 * (xb - xa), W / 2, T / 2), 0.45 * T, handle);
  auto head_o = capped_cylinder(Vec3(Lc, 0, -Th / 2), Vec3(Lc, 0, Th / 2), Ro, 0.4 * T, open_end);
  // The jaw: parallel flats nut apart, a round bottom at the head centre, open towards +x
  // turned by `jaw` about z.
  Frame fj = Frame::rotate(Vec3::UnitZ(), jaw, Vec3(Lc, 0, 0));
  Vec3 ax = fj.R.col(0);
  auto slot = unite({rounded_box(Frame{fj.R, Vec3(Lc, 0, 0) + ax * (0.5 * Ro + 0.006)},
                                 Vec3(0.5 * Ro + 0.006, nut / 2, Th), 0, open_end),
                     capped_cylinder(Vec3(Lc, 0, -Th), Vec3(Lc, 0, Th), nut / 2, 0, open_end)});
  auto open = subtract(head_o, slot, 0.0012);
  auto head_r = capped_cylinder(Vec3(0, 0, -Th / 2), Vec3(0, 0, Th / 2), Rr, 0.4 * T, ring_end);
  auto hole =
      unite({hex_prism(Vec3::Zero(), nut, 0, Th, ring_end), hex_prism(Vec3::Zero(), nut, kPi / 6, Th, ring_end)});
  auto ring = subtract(head_r, hole, 0.0008);
  b.d.shape = unite({hd, open, ring}, 0.005);
  b.d.meshing.target_vertices = 5500;
  b.d.meshing.min_feature_m = 0.9 * T;
}

// Cordless drill/driver, chuck towards +x, z up: motor housing on top, the handle raked back
// below it with the trigger at its front under the housing, a battery pack at its foot.
void drill(Builder& b) {
  int body = b.part("body", {"no function"});
  int handle = b.part("handle", {"handled by sth"});
  int trigger = b.part("trigger", {"trigger sth", "pressed by sth"});
  int chuck = b.part("chuck", {"screwed by sth", "unscrewed by sth"});
  int bit = b.part("bit", {"tighten sth", "loosen sth"});
  int battery = b.part("battery", {"plug by sth", "unplug by sth"});
  double Lb = b.p("body_length_m", 0.13, 0.17);
  double rb = b.p("body_radius_m", 0.026, 0.033);
  double Lh = b.p("handle_length_m", 0.085, 0.11);
  double hw = b.p("handle_width_m", 0.03, 0.036);
  double hd = b.p("handle_depth_m", 0.04, 0.05);
  double rake = b.p("handle_rake_rad", 0.2, 0.35);
  double lc = b.p("chuck_length_m", 0.035, 0.045);
  double rc = b.p("chuck_radius_m", 0.016, 0.02);
  double lbit = b.p("bit_length_m", 0.03, 0.07);
  double rbit = b.p("bit_radius_m", 0.0025, 0.004);
  double bl = b.p("battery_length_m", 0.075, 0.1);
  double bw = b.p("battery_width_m", 0.06, 0.075);
  double bh = b.p("battery_height_m", 0.025, 0.038);
  // Housing: a tapering round cone along x, a little narrower across (y), a gearbox collar.
  auto motor =
      scaled(round_cone(Vec3(0.9 * rb, 0, 0), Vec3(Lb - 0.8 * rb, 0, 0), rb, 0.8 * rb, body), Vec3(1, 0.88, 1));
  auto collar = capped_cylinder(Vec3(Lb - 0.012, 0, 0), Vec3(Lb + 0.006, 0, 0), 0.72 * rb, 0.002, body);
  auto housing = unite({motor, collar}, 0.004);
  // Chuck: a knurled sleeve, then a cone to the jaws; the bit runs out of it to a point.
  double x0 = Lb + 0.004, x1 = x0 + 0.62 * lc, x2 = x0 + lc;
  std::vector<ImplicitPtr> ch{capped_cylinder(Vec3(x0, 0, 0), Vec3(x1, 0, 0), rc, 0.002, chuck),
                              cone(Vec3(x1 - 0.001, 0, 0), Vec3(x2, 0, 0), 0.97 * rc, 0.5 * rc, chuck)};
  std::vector<ImplicitPtr> knurl;
  for (int k = 0; k < 3; ++k)
    knurl.push_back(torus(Frame::rotate(Vec3::UnitY(), kPi / 2, Vec3(x0 + 0.006 + k * (0.62 * lc - 0.012) / 2, 0, 0)),
                          rc + 0.0004, 0.0013, chuck));
  auto chk = subtract(unite(ch, 0.002), unite(knurl), 0.0006);
  auto shank = capped_cylinder(Vec3(x2 - 0.004, 0, 0), Vec3(x2 + lbit - 2 * rbit, 0, 0), rbit, 0.0003, bit);
  auto tip = round_cone(Vec3(x2 + lbit - 2.2 * rbit, 0, 0), Vec3(x2 + lbit - 0.0006, 0, 0), rbit, 0.0006, bit);
  // Handle: local z up the handle (raked forward at the top), x forward across its depth.
  Vec3 top(0.42 * Lb, 0, 0);
  Frame fh = Frame::rotate(Vec3::UnitY(), rake, top);
  Vec3 up = fh.R.col(2), fwd = fh.R.col(0);
  Vec3 foot = top - up * (rb + Lh);
  Frame fhc = fh;
  fhc.t = top - up * (0.5 * (rb + Lh) - 0.2 * rb);
  auto grip = rounded_box(fhc, Vec3(hd / 2, hw / 2, 0.5 * (rb + Lh) + 0.2 * rb), 0.42 * std::min(hd, hw), handle);
  // The trigger: in front of the handle just below the housing, clear of it (a gap, so the
  // housing, handle and trigger close no loop).
  Frame ft = fh;
  ft.t = top - up * (rb + 0.018) + fwd * (hd / 2 + 0.002);
  auto trig = rounded_box(ft, Vec3(0.0065, 0.0065, 0.0115), 0.0045, trigger);
  Vec3 bc = foot + Vec3(0.2 * bl - 0.01, 0, -bh / 2 + 0.006);
  auto pack = rounded_box(at(bc.x(), bc.y(), bc.z()), Vec3(bl / 2, bw / 2, bh / 2), 0.007, battery);
  b.d.shape = unite({unite({housing, grip}, 0.012), trig, chk, unite({shank, tip}, 0.0005), pack}, 0.002);
  b.d.meshing.target_vertices = 8000;
  b.d.meshing.min_feature_m = 0.005;
}

// Pliers (closed), lying flat: a tapered nose of two jaws at +x, the joint at the origin,
// two plastic-coated handles spreading towards -x.
void pincer(Builder& b) {
  int jaws = b.part("jaws", {"clamp sth"});
  int left = b.part("left handle", {"handled by sth", "squeeze by sth"});
  int right = b.part("right handle", {"handled by sth", "squeeze by sth"});
  double Lj = b.p("jaw_length_m", 0.035, 0.065);
  double Lh = b.p("handle_length_m", 0.1, 0.14);
  double spread = b.p("handle_spread_m", 0.035, 0.055);
  double T = b.p("thickness_m", 0.0085, 0.011);
  double wj = b.p("jaw_width_m", 0.016, 0.022);
  double tipw = b.p("tip_width_m", 0.0035, 0.008);
  double tipz = b.p("tip_thickness_m", 0.0035, 0.0055);
  double rg = b.p("grip_radius_m", 0.0055, 0.0072);
  double bow = b.p("handle_bow_m", 0.0, 0.008);
  // Nose: width tapering wj -> tipw (a flat cone), thickness tapering 0.9 T -> tipz.
  auto in_plane = scaled(round_cone(Vec3(0, 0, 0), Vec3(Lj, 0, 0), wj / 2, tipw / 2, jaws), Vec3(1, 1, 4));
  auto in_depth = scaled(round_cone(Vec3(0, 0, 0), Vec3(Lj, 0, 0), 0.45 * T, tipz / 2, jaws), Vec3(1, 4, 1));
  auto nose = intersect(in_plane, in_depth, 0.0012);
  // The closing line between the two jaws, as a shallow groove on both faces.
  std::vector<ImplicitPtr> seam;
  for (int s = -1; s <= 1; s += 2)
    seam.push_back(capsule(Vec3(0.35 * Lj, 0, s * 0.45 * T), Vec3(Lj + 0.002, 0, s * 0.5 * tipz), 0.0007, jaws));
  nose = subtract(nose, unite(seam), 0.0004);
  auto joint = capped_cylinder(Vec3(0, 0, -0.5 * T), Vec3(0, 0, 0.5 * T), 0.6 * wj + 0.003, 0.35 * T, jaws);
  auto rivet = capped_cylinder(Vec3(0, 0, -0.5 * T - 0.0008), Vec3(0, 0, 0.5 * T + 0.0008), 0.0035, 0.0006, jaws);
  std::vector<ImplicitPtr> parts{nose, joint, rivet};
  for (int s = -1; s <= 1; s += 2) {
    int part = s > 0 ? left : right;
    // Metal shank from the joint, then the coated grip bowing outwards to a rounded end.
    Vec3 a(-0.5 * wj, s * 0.003, 0);
    Vec3 m(-0.28 * Lh, s * (0.3 * spread + 0.5 * bow), 0);
    Vec3 e(-Lh, s * spread / 2, 0);
    Vec3 mid = 0.5 * (m + e) + Vec3(0, s * bow, 0);
    parts.push_back(scaled(round_cone(a, m, 0.62 * T, 0.5 * T, part), Vec3(1, 1, 0.72)));
    parts.push_back(round_cone(m + 0.0025 * (m - a).normalized(), mid, 0.85 * rg, rg, part));
    parts.push_back(round_cone(mid, e, rg, 1.05 * rg, part));
  }
  b.d.shape = unite(parts, 0.004);
  b.d.meshing.target_vertices = 5500;
  b.d.meshing.min_feature_m = std::min(tipw, tipz);
}

namespace {

// A stadium ring in the xy plane: the points at distance R from the segment (c - hx, c + hx)
// along x, swept by an ellipse of half width r (in plane) and half height hz (z).
ImplicitPtr stadium_ring(const Vec3& c, double hx, double R, double r, double hz, int part) {
  double o = R + r;
  geom::AABB box{c - Vec3(hx + o, o, hz), c + Vec3(hx + o, o, hz)};
  return field(
      [=](const Vec3& p) {
        Vec3 q = p - c;
        double dx = std::max(std::abs(q.x()) - hx, 0.0);
        double radial = std::hypot(dx, q.y()) - R;
        // Distance in the (radial, z) plane with z squeezed to the ellipse (a lower bound).
        return std::hypot(radial, q.z() * r / hz) - r;
      },
      box, part);
}

}  // namespace

// Scissors (closed), lying flat: two stacked blades to the tip at +x, the pivot screw at the
// origin, a round thumb loop and a longer finger loop at -x (genus 2).
void scissors(Builder& b) {
  int blades = b.part("blades", {"cut sth", "shear sth"});
  int thumb = b.part("thumb handle", {"handled by sth"});
  int finger = b.part("finger handle", {"handled by sth"});
  double Lb = b.p("blade_length_m", 0.06, 0.11);
  double wb = b.p("blade_width_m", 0.014, 0.02);
  double tb = b.p("blade_thickness_m", 0.0032, 0.0042);
  double tip = b.p("tip_radius_m", 0.001, 0.003);
  double Lh = b.p("handle_length_m", 0.06, 0.085);
  double rl = b.p("loop_thickness_m", 0.0032, 0.0042);
  double hz = b.p("handle_depth_m", 0.007, 0.01) / 2;
  double rt = b.p("thumb_loop_radius_m", 0.0085, 0.011);
  double rf = b.p("finger_loop_radius_m", 0.0085, 0.011);
  double fl = b.p("finger_loop_stretch_m", 0.004, 0.012);
  // Blades: the upper blade's outline a little to +y, the lower one's to -y, so the closed
  // pair shows its two edges.
  const double step = 0.0007;
  std::vector<ImplicitPtr> bl;
  for (int s = -1; s <= 1; s += 2) {
    auto outline = round_cone(Vec3(-0.004, s * step, 0), Vec3(Lb, s * step, 0), wb / 2, tip, blades);
    double z0 = s > 0 ? -0.0002 : -tb / 2, z1 = s > 0 ? tb / 2 : 0.0002;
    auto slab = rounded_box(at(Lb / 2, 0, 0.5 * (z0 + z1)), Vec3(Lb, wb, 0.5 * (z1 - z0)), 0.45 * (z1 - z0), blades);
    bl.push_back(intersect(outline, slab));
  }
  auto screw = capped_cylinder(Vec3(0, 0, -tb / 2 - 0.0008), Vec3(0, 0, tb / 2 + 0.0008), 0.0035, 0.0007, blades);
  // Loops side by side behind the pivot, their outer edges flush with the handle's end, a
  // gap between them; shanks from the pivot to their fronts.
  const double gap = 0.004;
  Vec3 ct(-Lh + rt + rl, gap / 2 + rt + rl, 0);
  Vec3 cf(-Lh + rf + rl + fl, -(gap / 2 + rf + rl), 0);
  auto lt = stadium_ring(ct, 0.0, rt + 0.5 * rl, rl / 2 + 0.0005, hz, thumb);
  auto lf = stadium_ring(cf, fl, rf + 0.5 * rl, rl / 2 + 0.0005, hz, finger);
  double tz = std::min(hz, 0.5 * tb + 0.0015);
  // Shanks end on the loops' front edges (not reaching into the finger holes).
  auto shank = [&](const Vec3& a, const Vec3& e, int part) {
    return scaled(round_cone(a, e, 0.45 * wb, 0.75 * rl, part), Vec3(1, 1, tz / (0.45 * wb)));
  };
  auto shank_t = shank(Vec3(-0.5 * wb - 0.002, 0.0015, 0), Vec3(ct.x() + rt + rl, 0.8 * ct.y(), 0), thumb);
  auto shank_f = shank(Vec3(-0.5 * wb - 0.002, -0.0015, 0), Vec3(cf.x() + fl + rf + rl, 0.8 * cf.y(), 0), finger);
  b.d.shape = unite({unite(bl, 0.0003), screw, unite({shank_t, lt}, 0.004), unite({shank_f, lf}, 0.004)}, 0.002);
  b.d.meshing.target_vertices = 6000;
  b.d.meshing.min_feature_m = tb;
}

// Desk stapler, head at +x: a base plate, the top arm hinged on a post at its back and held
// over it with a throat gap widening to the front over the anvil (one piece, genus 0: the
// throat is open at the sides).
void stapler(Builder& b) {
  int base = b.part("base", {"hold by sth"});
  int arm = b.part("top arm", {"secure sth", "pressed by sth"});
  double L = b.p("length_m", 0.12, 0.19);
  double W = b.p("width_m", 0.032, 0.045);
  double hb = b.p("base_height_m", 0.008, 0.013);
  double ha = b.p("arm_height_m", 0.022, 0.032);
  double gap = b.p("throat_gap_m", 0.01, 0.018);
  double taper = b.p("arm_taper", 0.6, 0.85);  // cover radius at the front / at the back
  double nose = b.p("nose_drop_m", 0.002, 0.004);
  auto plate = rounded_box(at(L / 2, 0, hb / 2), Vec3(L / 2, W / 2, hb / 2), 0.45 * hb, base);
  auto anvil = rounded_box(at(L - 0.018, 0, hb), Vec3(0.011, 0.4 * W, 0.0012), 0.001, base);
  // The hinge post at the back holds the arm 0.6 gap above the base; the spring lifts its
  // front a little more.
  double zr = hb + 0.6 * gap;
  auto hinge =
      rounded_box(at(0.016, 0, 0.5 * (hb + zr) + 0.002), Vec3(0.016, 0.45 * W, 0.5 * (zr - hb) + 0.005), 0.005, base);
  auto pin =
      capped_cylinder(Vec3(0.014, -0.47 * W, zr - 0.001), Vec3(0.014, 0.47 * W, zr - 0.001), 0.0055, 0.001, base);
  // Arm: bottom rear corner on the hinge post, the bottom rising to `gap` at the front.
  double alpha = std::asin(0.4 * gap / (0.96 * L));
  Frame fa = Frame::rotate(Vec3::UnitY(), -alpha, Vec3(0.006, 0, zr));
  Vec3 ax = fa.R.col(0), az = fa.R.col(2);
  double La = L - 0.006;
  // The magazine (a flat box along the arm's bottom) under the cover: a tapering, rounded
  // cone along the arm, as wide as the base, lower at the front.
  Frame fc = fa;
  fc.t = fa.t + ax * (La / 2) + az * (0.25 * ha);
  auto shell = rounded_box(fc, Vec3(La / 2, 0.46 * W, 0.25 * ha), 0.2 * ha, arm);
  double r0 = 0.5 * ha, r1 = taper * r0;
  auto cover = transformed(
      fa, transformed(at(0, 0, r0), scaled(round_cone(Vec3(r0 + 0.004, 0, 0), Vec3(0.9 * La, 0, 0), r0, r1, arm),
                                           Vec3(1, 0.5 * W / r0, 1))));
  Frame fn = fa;
  fn.t = fa.t + ax * (La - 0.012) + az * (0.5 * (r0 + r1 - nose));
  auto head = rounded_box(fn, Vec3(0.012, 0.48 * W, 0.5 * (r0 + r1 + nose)), 0.006, arm);
  b.d.shape = unite({unite({plate, anvil, hinge, pin}, 0.002), unite({shell, cover, head}, 0.006)}, 0.004);
  b.d.meshing.target_vertices = 6000;
  b.d.meshing.min_feature_m = 0.005;
}

// Squeeze tube lying along x: the cap at -x, a round shoulder, the body flattening towards the
// crimped seal at +x (cross-sections: ellipses from a circle to a flat band of about the same
// perimeter).
void squeeze_tube(Builder& b) {
  int body = b.part("body", {"contain sth", "hold by sth", "squeeze by sth"});
  int cap = b.part("cap", {"cover sth", "screwed by sth", "unscrewed by sth"});
  double L = b.p("length_m", 0.1, 0.18);
  double R = b.p("radius_m", 0.014, 0.024);
  double ls = b.p("seal_length_m", 0.008, 0.014);
  double ts = b.p("seal_thickness_m", 0.0026, 0.0034);
  double rn = b.p("neck_radius_m", 0.0055, 0.0075);
  double sh = b.p("shoulder_length_m", 0.006, 0.011);
  bool stand = b.coin("stand_up_cap", 0.5);
  double hc = stand ? b.p("cap_height_m", 0.014, 0.022) : b.p("cap_height_m", 0.01, 0.018);
  double rcap = stand ? R * b.p("cap_radius_ratio", 0.85, 1.0) : rn + b.p("cap_wall_m", 0.0025, 0.004);
  double Lt = L - ls;             // body until the seal starts
  double half_w = 0.5 * kPi * R;  // the flat end keeps the perimeter 2 pi R (two faces)
  auto section = [=](double x, double& a, double& c) {
    double u = std::clamp(x / Lt, 0.0, 1.0);
    double s = u * u * (3 - 2 * u);
    a = R + (0.98 * half_w - R) * s;
    c = R + (0.5 * ts - R) * s;
  };
  geom::AABB box{Vec3(-0.001, -half_w, -R), Vec3(Lt + 0.002, half_w, R)};
  auto tube = field(
      [=](const Vec3& p) {
        double a, c;
        section(p.x(), a, c);
        // Ellipse (a, c) in yz: the approximate distance of the ellipsoid formula in 2D.
        double k0 = std::hypot(p.y() / a, p.z() / c), k1 = std::hypot(p.y() / (a * a), p.z() / (c * c));
        double d = k1 > 0 ? k0 * (k0 - 1) / k1 : -std::min(a, c);
        double dx = std::max(-p.x(), p.x() - (Lt + 0.001));
        return std::max(d, dx);
      },
      box, body);
  auto seal =
      rounded_box(at(Lt + 0.5 * ls - 0.0015, 0, 0), Vec3(0.5 * ls + 0.0015, 0.98 * half_w, 0.5 * ts), 0.45 * ts, body);
  std::vector<ImplicitPtr> ridges;
  for (int k = 1; k <= 2; ++k)
    for (int s = -1; s <= 1; s += 2)
      ridges.push_back(capsule(Vec3(Lt + k * ls / 3, -half_w, s * (0.5 * ts + 0.0002)),
                               Vec3(Lt + k * ls / 3, half_w, s * (0.5 * ts + 0.0002)), 0.0006, body));
  auto shoulder = cone(Vec3(0.002, 0, 0), Vec3(-sh, 0, 0), R, rn, body);
  auto neck = capped_cylinder(Vec3(-sh + 0.001, 0, 0), Vec3(-sh - 0.005, 0, 0), rn, 0.0005, body);
  double xc = -sh - 0.003;
  ImplicitPtr c;
  if (stand) {
    // A flip-top cap the tube stands on: a wide drum with the lid's seam.
    auto drum = capped_cylinder(Vec3(xc, 0, 0), Vec3(xc - hc, 0, 0), rcap, 0.003, cap);
    auto seam = torus(Frame::rotate(Vec3::UnitY(), kPi / 2, Vec3(xc - 0.35 * hc, 0, 0)), rcap + 0.0003, 0.0007, cap);
    c = subtract(drum, seam, 0.0003);
  } else {
    // A small ribbed screw cap.
    auto drum = capped_cylinder(Vec3(xc, 0, 0), Vec3(xc - hc, 0, 0), rcap, 0.0015, cap);
    std::vector<ImplicitPtr> ribs;
    for (int k = 0; k < 12; ++k) {
      double a = 2 * kPi * k / 12;
      Vec3 o(0, (rcap + 0.0003) * std::cos(a), (rcap + 0.0003) * std::sin(a));
      ribs.push_back(capsule(Vec3(xc - 0.002, 0, 0) + o, Vec3(xc - hc + 0.002, 0, 0) + o, 0.0007, cap));
    }
    c = subtract(drum, unite(ribs), 0.0003);
  }
  b.d.shape = unite({subtract(unite({tube, seal, shoulder, neck}, 0.003), unite(ridges), 0.0003), c}, 0.001);
  b.d.meshing.target_vertices = 5500;
  b.d.meshing.min_feature_m = 1.4 * ts;  // the seal is a flat plate: 3+ grid cells across suffice
}

}  // namespace oakink::oak::detail
