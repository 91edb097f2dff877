// BodyBuilder, legs (see io/bodygen_body.hpp): the thigh from the crotch loop to
// the knee (patella, vastus medialis), the shin (calf, Achilles tendon, malleoli) and
// the shoe-shaped foot: a fan of sections round the heel, then vertical sections
// forward to the toe over a flat sole.
#include <algorithm>
#include <cmath>
#include <cstddef>
#include <vector>

#include "io/bodygen_body.hpp"

namespace simhuman::io::bodygen_detail {

using namespace meshkit;

// --- Legs ----------------------------------------------------------------
void BodyBuilder::build_leg(int side) {
  const int th = side > 0 ? kLThigh : kRThigh;
  const int sn = side > 0 ? kLShin : kRShin;
  const int ft = side > 0 ? kLFoot : kRFoot;
  const int nl = n_.leg;
  const dvec3 hip(side * d_.hip_x, d_.hip_height, torso_z_);
  const dvec3 knee(side * d_.knee_x, d_.knee_height, torso_z_ + 0.004 * H_);
  const dvec3 ankle(side * d_.ankle_x, d_.ankle_height, torso_z_ - 0.004 * H_);
  centre[th] = hip;
  centre[sn] = knee;
  centre[ft] = ankle;

  // Thigh seam ring (Hip/Thigh): just below the crotch, tilted up laterally.
  const double gap = 0.006 * H_;
  const Section s_top = trunk_section(y_split());
  const double at = std::max(0.03 * H_, 0.5 * (s_top.a - gap) * 0.98);
  const double c_thigh = d_.thigh_circumference * 0.97;
  const double ft_ = a_.hip_front * 0.8, bt = a_.hip_back * 0.75;
  const double depth = depth_for_perimeter(at, 0.5 * (ft_ + bt), 0.5 * (ft_ + bt), 2.2, c_thigh);
  const double bz = std::clamp(0.5 * (ft_ + bt) * depth, 0.9 * at, 1.7 * at);
  const double yt = d_.crotch_height - 0.014 * H_;
  const dvec3 tc(side * (gap + at), yt, torso_z_ + 0.5 * (ft_ - bt) * 0.5);
  const double kr = d_.calf_circumference / kTwoPi * 0.93;  // knee
  const double cr = d_.calf_circumference / kTwoPi;
  const double anr = d_.ankle_circumference / kTwoPi;
  auto thigh_bump = [&](double t) {
    return [=, this](const dvec3& p, double lat, double fwd) {
      dvec3 q = p;
      // Patella at the front of the knee; vastus medialis just above it.
      q.z += 0.008 * H_ * smoothstep(0.8, 1.0, t) * std::pow(std::max(0.0, fwd), 3.0);
      q.x -= side * 0.004 * H_ * gauss((t - 0.82) * (t - 0.82) / 0.006) * std::max(0.0, -lat) *
             std::max(0.0, fwd + 0.3);
      (void)lat;
      return q;
    };
  };
  std::vector<Ring> rings;
  const Profile rad{{0.0, 1.0}, {0.5, 0.83}, {0.85, 0.62}, {1.0, 0.0}};
  for (int k = 0; k <= n_.thigh_levels; ++k) {
    const double t = static_cast<double>(k) / n_.thigh_levels;
    dvec3 c = mix(tc, knee, t);
    const double w = t < 1 ? rad(t) : 0.0;  // blend oval top -> round knee
    const double ax = mix(kr, at, w), azf = mix(kr, bz, w), azb = mix(kr, bz, w);
    auto bump = thigh_bump(t);
    // The inner thighs never meet: the medial half-width stops 0.4 % H short
    // of the midline (heavy builds flatten there instead).
    const double ax_med = std::min(ax,
                                   std::abs(c.x) - 0.004 * H_ - 0.004 * H_ * gauss((t - 0.82) * (t - 0.82) / 0.006));
    std::vector<dvec3> pts = section_ring(c, tc - knee, nl, {ax, ax_med, azf * 0.95, azb * 1.05}, 2.2, side, bump);
    if (k == 0)
      for (dvec3& p : pts) p.y += 0.008 * H_ * std::clamp(side * (p.x - c.x) / at, -1.0, 1.0);  // tilt
    rings.push_back(b.ring(pts));
  }
  for (std::size_t k = 0; k + 1 < rings.size(); ++k) b.band(rings[k + 1], rings[k], th);
  Ring loop = side > 0 ? crotch_left_loop_ : crotch_right_loop_;
  b.align(loop, dvec3(1, 0, 0), dvec3(0, 1, 0));
  b.band(rings.front(), loop, kHip);

  // Shin: knee -> calf -> ankle seam.
  const double y_as = d_.ankle_seam_height;
  const dvec3 ac(side * d_.ankle_x, y_as, torso_z_ - 0.006 * H_);
  // The calf bump (below) adds about 6 % girth at the calf.
  const Profile r_sh{{0.0, kr}, {0.28, cr * 0.94}, {0.75, mix(cr, anr, 0.8)}, {1.0, anr}};
  std::vector<Ring> srings{rings.back()};
  for (int k = 1; k <= n_.shin_levels; ++k) {
    const double t = static_cast<double>(k) / n_.shin_levels;
    const dvec3 c = mix(knee, ac, t);
    const double r = r_sh(t);
    const double calf = gauss((t - 0.3) * (t - 0.3) / 0.03);
    auto bump = [&](const dvec3& p, double lat, double fwd) {
      dvec3 q = p;
      // Calf bulges backwards (the medial head lower and fuller); tibia flat in front.
      q.z -= 0.012 * H_ * calf * std::max(0.0, -fwd) * (1.0 + 0.3 * std::max(0.0, -lat));
      q.z -= 0.004 * H_ * smoothstep(0.6, 1.0, t) * std::pow(std::max(0.0, -fwd), 4.0);  // Achilles
      // Malleoli.
      q.x += side * 0.003 * H_ * smoothstep(0.85, 1.0, t) * (lat > 0 ? 1 : -1) * gauss(fwd * fwd / 0.1) * std::abs(lat);
      return q;
    };
    srings.push_back(b.ring(section_ring(c, knee - ac, nl, {r * 0.97, r * 0.95, r * 0.95, r * 1.0}, 2.1, side, bump)));
  }
  for (std::size_t k = 0; k + 1 < srings.size(); ++k) b.band(srings[k + 1], srings[k], sn);

  build_foot(side, srings.back(), ac, anr);
}

void BodyBuilder::build_foot(int side, const Ring& ankle_ring, const dvec3& ac, double anr) {
  const int ft = side > 0 ? kLFoot : kRFoot;
  const double L = d_.foot_length, W = d_.foot_breadth;
  const int nf = n_.foot_around;
  // Ankle ring extents (from the shin's last ring).
  double zmin = 1e9, zmax = -1e9;
  for (std::uint32_t v : ankle_ring) {
    zmin = std::min(zmin, b.pos[v].z);
    zmax = std::max(zmax, b.pos[v].z);
  }
  const double y_as = ac.y;
  // Side profile: heel back 0.22 L behind the ankle joint (assumption), toe
  // tip L ahead of it; instep 0.045 H high at the ankle front.
  const double z_heel = d_.ankle_height > 0 ? centre[ft].z - 0.22 * L : 0;
  const double z_tip = z_heel + L;
  const double r_heel = 0.022 * H_;
  const double g0 = 0.006 * H_, g1 = y_as - 0.045 * H_;
  const dvec3 pivot(ac.x, y_as, zmax + g0);
  // Back boundary of the side profile, z as a function of y.
  auto z_back = [&](double y) {
    if (y < r_heel) {
      const double dy = r_heel - y;
      return z_heel + r_heel - std::sqrt(std::max(0.0, r_heel * r_heel - dy * dy));
    }
    return mix(z_heel, zmin, (y - r_heel) / (y_as - r_heel));
  };
  auto inside = [&](double y, double z) { return y >= 0 && z >= z_back(std::min(y, y_as)); };
  auto vmax_at = [&](double alpha) {
    // March from the pivot along (0, -sin a, -cos a) to the profile boundary.
    const double sa = std::sin(alpha), ca = std::cos(alpha);
    double lo = g0 + 1e-4, hi = 0.5 * L;
    for (int it = 0; it < 60; ++it) {
      const double mid = 0.5 * (lo + hi);
      if (inside(pivot.y - sa * mid, pivot.z - ca * mid))
        lo = mid;
      else
        hi = mid;
    }
    return 0.5 * (lo + hi);
  };
  const double w_ankle = (anr * 0.97 + anr * 0.95) * 0.5;
  const double w_mid = 0.42 * W;
  std::vector<Ring> rings{ankle_ring};
  const int nfan = n_.foot_fan;
  for (int k = 1; k <= nfan; ++k) {
    const double t = static_cast<double>(k) / nfan;
    const double alpha = 0.5 * kPi * t;
    const double vmin = mix(g0, g1, smoothstep(0, 1, t));
    const double vmax = vmax_at(alpha);
    const double half = 0.5 * (vmax - vmin);
    const double w = mix(w_ankle, w_mid, smoothstep(0, 1, t)) * (1 + 0.1 * std::sin(kPi * t));
    // Ring in the half-plane through the pivot's x axis: u = x, w-axis
    // W = (0, sin a, cos a) pointing back towards the pivot.
    const dvec3 W_(0, std::sin(alpha), std::cos(alpha));
    const dvec3 c = pivot - W_ * (vmin + half);
    std::vector<dvec3> pts;
    for (int i = 0; i < nf; ++i) {
      const double phi = kTwoPi * i / nf;
      const double e = mix(2.2, 3.0, t);
      pts.push_back(c + dvec3(w * spow(std::cos(phi), 2.0 / e), 0, 0) + W_ * (half * spow(std::sin(phi), 2.0 / e)));
    }
    for (dvec3& p : pts) p.y = std::max(p.y, 0.0);
    rings.push_back(b.ring(pts));
  }
  // Forward part: vertical sections, flat sole.
  const double z0 = pivot.z;
  const double h0 = y_as - g1;
  const double z_ball = z_heel + 0.72 * L;
  const double r_toe = 0.12 * L;
  const int nfw = n_.foot_forward;
  const double toe_out = std::tan(6.0 * kPi / 180.0);
  for (int k = 1; k <= nfw; ++k) {
    const double t = static_cast<double>(k) / nfw;
    const double z = mix(z0, z_tip - 0.2 * r_toe, std::pow(t, 0.9));
    const double h = Profile{{z0, h0}, {z_ball, 0.022 * H_}, {z_tip - r_toe, 0.018 * H_}}(z);
    double w = Profile{{z0, w_mid}, {z_ball, 0.5 * W}, {z_tip - r_toe, 0.44 * W}}(z);
    double hh = h;
    if (z > z_tip - r_toe) {
      const double u = (z - (z_tip - r_toe)) / r_toe;
      const double k2 = std::sqrt(std::max(0.0, 1 - u * u));
      w *= k2;
      hh = h * (0.35 + 0.65 * k2);
    }
    const dvec3 c(ac.x + side * toe_out * (z - z0),
                  0.5 * hh + (z > z_ball ? 0.003 * H_ * smoothstep(z_ball, z_tip, z) : 0.0), z);
    std::vector<dvec3> pts;
    for (int i = 0; i < nf; ++i) {
      const double phi = kTwoPi * i / nf;
      const double sphi = std::sin(phi);
      const double e = sphi < 0 ? 5.0 : 2.4;  // flat sole, rounded top
      pts.push_back(c + dvec3(w * spow(std::cos(phi), 2.0 / e), 0.5 * hh * spow(sphi, 2.0 / e), 0));
    }
    for (dvec3& p : pts) p.y = std::max(p.y, 0.0);
    rings.push_back(b.ring(pts));
  }
  for (std::size_t k = 0; k + 1 < rings.size(); ++k) b.band(rings[k + 1], rings[k], ft);
  const dvec3 last = b.centroid(rings.back());
  const std::uint32_t pole = b.add(
      dvec3(ac.x + side * toe_out * (z_tip - z0), std::max(0.3 * 0.018 * H_, last.y * 0.9), z_tip));
  b.cap_below(pole, rings.back(), ft);
}

}  // namespace simhuman::io::bodygen_detail
