// BodyBuilder, trunk (see io/bodygen_body.hpp): the Hip, Abdomen and Chest tube of
// superellipse sections following the anthropometric profile, fitted to the girths,
// with the soft-tissue bumps (bust or pectorals, buttocks, belly, spine groove), and
// the crotch bridge that splits it into the two legs.
#include <algorithm>
#include <cmath>
#include <cstddef>
#include <utility>
#include <vector>

#include "io/bodygen_body.hpp"

namespace simhuman::io::bodygen_detail {

using namespace meshkit;

// --- Trunk section profile ------------------------------------------------
BodyBuilder::Section BodyBuilder::trunk_section(double y) const {
  const double yt = d_.hip_height - 0.012 * H_;  // widest hips (trochanters)
  const double hb = 0.5 * d_.hip_breadth, wb = 0.5 * d_.waist_breadth, cb = 0.5 * d_.chest_breadth;
  const double ynat = d_.navel_height + 0.04 * H_;
  const Profile pa{{y_split(), hb * 0.93},
                   {yt, hb},
                   {d_.waistband_height, mix(hb, wb, 0.72)},
                   {d_.navel_height, wb},
                   {ynat, wb * a_.natural_waist},
                   {d_.rib_height, cb * 0.965},
                   {d_.chest_height, cb},
                   {d_.armpit_height, cb * 0.985}};
  const Profile pf{{y_split(), a_.hip_front * 0.82},
                   {yt, a_.hip_front},
                   {d_.waistband_height, mix(a_.hip_front, a_.waist_front, 0.8)},
                   {d_.navel_height, a_.waist_front},
                   {ynat, mix(a_.waist_front, a_.chest_front, 0.35)},
                   {d_.rib_height, mix(a_.waist_front, a_.chest_front, 0.8)},
                   {d_.chest_height, a_.chest_front},
                   {d_.armpit_height, a_.chest_front * 0.97}};
  const Profile pb{{y_split(), a_.hip_back * 0.85},
                   {yt, a_.hip_back},
                   {d_.waistband_height, mix(a_.hip_back, a_.waist_back, 0.75)},
                   {d_.navel_height, a_.waist_back},
                   {ynat, mix(a_.waist_back, a_.chest_back, 0.45)},
                   {d_.rib_height, a_.chest_back * 0.96},
                   {d_.chest_height, a_.chest_back},
                   {d_.armpit_height, a_.chest_back}};
  Section s{pa(y), pf(y), pb(y), 2.0};
  // Superellipse exponent fitted so the girths match ANSUR at the three
  // measured levels: buttocks (trochanters), waist (navel), chest (nipples).
  s.e = Profile{{yt, e_hip_}, {d_.navel_height, e_waist_}, {d_.chest_height, e_chest_}}(y);
  const double depth_scale = Profile{{yt, k_hip_}, {d_.navel_height, k_waist_}, {d_.chest_height, k_chest_}}(y);
  s.front *= depth_scale;
  s.back *= depth_scale;
  return s;
}

void BodyBuilder::fit_girths() {
  auto fit = [](double a, double f, double bk, double c, double& e, double& k, double e_max) {
    // Pick the exponent in [2, e_max] that matches the perimeter; if even e_max
    // is too short, deepen the section (the [AN] breadths are kept).
    double lo = 2.0, hi = e_max;
    if (superellipse_perimeter(a, f, bk, hi) < c) {
      e = hi;
      k = depth_for_perimeter(a, f, bk, hi, c);
      return;
    }
    if (superellipse_perimeter(a, f, bk, lo) > c) {
      e = lo;
      k = depth_for_perimeter(a, f, bk, lo, c);
      return;
    }
    for (int it = 0; it < 40; ++it) {
      const double mid = 0.5 * (lo + hi);
      if (superellipse_perimeter(a, f, bk, mid) < c)
        lo = mid;
      else
        hi = mid;
    }
    e = 0.5 * (lo + hi);
    k = 1;
  };
  // The bumps added later (buttocks, bust, belly) add a little girth; fit
  // the plain section to slightly less (assumption: 2 %).
  // The [AN] chest breadth and depth only reach the chest girth with a boxy
  // section (a man's chest is nearly flat in front and behind): allow up to 4.
  fit(0.5 * d_.hip_breadth, a_.hip_front, a_.hip_back, d_.hip_circumference * 0.98, e_hip_, k_hip_, 3.0);
  fit(0.5 * d_.waist_breadth, a_.waist_front, a_.waist_back, d_.waist_circumference * 0.98, e_waist_, k_waist_, 3.0);
  fit(0.5 * d_.chest_breadth, a_.chest_front, a_.chest_back, d_.chest_circumference * 0.97, e_chest_, k_chest_, 4.0);
}

double BodyBuilder::trunk_bump(double x, double y, double z) const {
  double dz = 0;
  const double front = smoothstep(0.0, 0.03 * H_, z - torso_z_);
  const double back = smoothstep(0.0, 0.03 * H_, torso_z_ - z);
  // Breasts / pectorals: centres 0.05 H either side; steeper below than above.
  {
    const double xb = (a_.female ? 0.05 : 0.058) * H_;
    const double yb = d_.chest_height + (a_.female ? 0.004 * H_ : 0.012 * H_);
    const double sx = (a_.female ? 0.042 : 0.05) * H_;
    const double sy = (y < yb ? (a_.female ? 0.03 : 0.02) : (a_.female ? 0.055 : 0.05)) * H_;
    // Rounded (flat-topped) below and beside the nipple, a long slope above.
    for (double sgn : {-1.0, 1.0}) {
      const double ux = std::abs(x - sgn * xb) / sx, uy = std::abs(y - yb) / sy;
      const double fy = y < yb ? std::exp(-uy * uy * uy) : std::exp(-uy * uy);
      dz += front * a_.bust * std::exp(-ux * ux * ux) * fy;
    }
  }
  // Buttocks.
  {
    const double xb = 0.045 * H_, yb = d_.hip_height - 0.03 * H_;
    const double sx = 0.045 * H_, sy = (y < yb ? 0.025 : 0.05) * H_;
    for (double sgn : {-1.0, 1.0}) {
      const double ddx = (x - sgn * xb) / sx, ddy = (y - yb) / sy;
      dz -= back * a_.buttock * gauss(ddx * ddx + ddy * ddy);
    }
  }
  // Lower belly.
  {
    const double yb = d_.navel_height - 0.015 * H_;
    const double ddx = x / (0.08 * H_), ddy = (y - yb) / (0.05 * H_);
    dz += front * a_.belly * gauss(ddx * ddx + ddy * ddy);
  }
  // Spine groove.
  {
    const double w = smoothstep(d_.pelvis_height, d_.navel_height, y);
    dz += back * w * 0.003 * H_ * gauss((x * x) / (0.012 * H_ * 0.012 * H_));
  }
  return dz;
}

std::vector<dvec3> BodyBuilder::trunk_ring_points(double y, int n) const {
  const Section s = trunk_section(y);
  std::vector<dvec3> pts;
  for (int i = 0; i < n; ++i) {
    const double phi = kTwoPi * i / n;
    const dvec2 q = superellipse(phi, s.a, s.front, s.back, s.e);
    dvec3 p(q.x, y, torso_z_ + q.y);
    p.z += trunk_bump(p.x, p.y, p.z);
    pts.push_back(p);
  }
  symmetrise_ring(pts);
  return pts;
}

// --- Trunk ---------------------------------------------------------------
void BodyBuilder::build_trunk() {
  const int nt = n_.torso;
  // Joint centres of the trunk (spine behind the section centre).
  const double spine_z = torso_z_ - 0.45 * a_.waist_back;
  centre[kHip] = {0, d_.pelvis_height, torso_z_ - 0.2 * a_.hip_back};
  centre[kAbdomen] = {0, d_.lumbar_height, spine_z};
  centre[kChest] = {0, d_.thoracic_height, torso_z_ - 0.5 * a_.chest_back};

  // Hip, Abdomen and Chest tubes: rings from the crotch split up to just
  // below the armpits, all nt vertices.
  std::vector<std::pair<double, int>> levels;  // y, segment of the band above
  auto add_levels = [&](double y0, double y1, int count, int seg) {
    for (int k = 0; k < count; ++k) levels.push_back({mix(y0, y1, static_cast<double>(k) / count), seg});
  };
  add_levels(y_split(), d_.waistband_height, n_.hip_levels, kHip);
  add_levels(d_.waistband_height, d_.rib_height, n_.abdomen_levels, kAbdomen);
  add_levels(d_.rib_height, y_rc(), n_.chest_levels, kChest);
  levels.push_back({y_rc(), kChest});
  std::vector<Ring> rings;
  rings.reserve(levels.size());
  for (const auto& [y, seg] : levels) rings.push_back(b.ring(trunk_ring_points(y, nt)));
  for (std::size_t k = 0; k + 1 < rings.size(); ++k) b.band(rings[k], rings[k + 1], levels[k].second);

  // Crotch: bridge from the front centre (nt/4) to the back centre (3nt/4),
  // dipping to the crotch height.
  {
    const Ring& r = rings.front();
    const std::size_t f = static_cast<std::size_t>(nt / 4), bk = static_cast<std::size_t>(3 * nt / 4);
    const dvec3 pf = b.pos[r[f]], pb = b.pos[r[bk]];
    Ring bridge;
    for (int k = 1; k <= n_.crotch_bridge; ++k) {
      const double t = static_cast<double>(k) / (n_.crotch_bridge + 1);
      dvec3 p = mix(pf, pb, t);
      const double u = 2.0 * t - 1.0;
      p.y = mix(d_.crotch_height, y_split(), u * u);
      p.x = 0;
      bridge.push_back(b.add(p));
    }
    auto [front_half, back_half] = b.split(r, f, bk, bridge);
    // r[f..bk] runs through -x (the right side).
    crotch_right_loop_ = front_half;
    crotch_left_loop_ = back_half;
  }

  build_shoulders(rings.back());
}

}  // namespace simhuman::io::bodygen_detail
