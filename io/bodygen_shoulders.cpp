// BodyBuilder, shoulder girdle (see io/bodygen_body.hpp).
//
// The armpit ring R_a (just above the armpits) goes round the chest and both
// upper arms; two bridges through the armpits cut it into left arm, chest and
// right arm. Above it a Bézier loft rises over the shoulders to the neck base.
#include <algorithm>
#include <array>
#include <cmath>
#include <cstddef>
#include <glm/geometric.hpp>
#include <vector>

#include "io/bodygen_body.hpp"

namespace simhuman::io::bodygen_detail {

using namespace meshkit;

std::vector<dvec3> BodyBuilder::armpit_ring_points(const Section& ts, double rx, double rz) const {
  const int ns = n_.shoulder;
  const double ya = d_.armpit_height;
  // Polar outline about the trunk axis: outer envelope of the chest section
  // and the two arm sections, softly maxed so the armpit folds are rounded.
  const dvec3 c0(0, ya, torso_z_);
  auto trunk_r = [&](double phi) {
    // Radius of the chest superellipse along direction phi (ray/curve by bisection).
    const dvec2 dir(std::cos(phi), std::sin(phi));
    double lo = 0, hi = 1;
    for (int it = 0; it < 40; ++it) {
      const double mid = 0.5 * (lo + hi);
      const dvec2 p = dir * mid;
      const double bz = p.y >= 0 ? ts.front : ts.back;
      const double v = std::pow(std::abs(p.x) / ts.a, ts.e) + std::pow(std::abs(p.y) / bz, ts.e);
      if (v < 1)
        lo = mid;
      else
        hi = mid;
    }
    return 0.5 * (lo + hi);
  };
  auto arm_r = [&](double phi) {
    // Exit distance of the ray from the arm ellipse, 0 if it misses.
    double best = 0;
    for (int side : {-1, 1}) {
      const dvec3 ac = arm_axis_at(side, ya);
      const dvec2 cc(ac.x, ac.z - torso_z_);
      const dvec2 dir(std::cos(phi), std::sin(phi));
      // Solve |(t dir - cc) / (rx, rz)|^2 = 1.
      const dvec2 dd(dir.x / rx, dir.y / rz), oc(-cc.x / rx, -cc.y / rz);
      const double A = glm::dot(dd, dd), B = 2 * glm::dot(dd, oc), C = glm::dot(oc, oc) - 1;
      const double disc = B * B - 4 * A * C;
      if (disc < 0) continue;
      const double t1 = (-B + std::sqrt(disc)) / (2 * A);
      best = std::max(best, t1);
    }
    return best;
  };
  // Dense polar outline, then resampled uniformly by arc length.
  constexpr int kFine = 4096;
  std::vector<dvec3> fine;
  const double soft = 0.02 * H_;
  for (int i = 0; i < kFine; ++i) {
    const double phi = kTwoPi * i / kFine;
    const double r1 = trunk_r(phi), r2 = arm_r(phi);
    // Smooth maximum (log-sum-exp with scale `soft`).
    const double m = std::max(r1, r2);
    const double r = m + soft * std::log(std::exp((r1 - m) / soft) + std::exp((r2 - m) / soft));
    const double r_out = r2 > 0 ? r : r1;
    fine.push_back(c0 + dvec3(std::cos(phi) * r_out, 0, std::sin(phi) * r_out));
  }
  std::vector<double> acc(kFine + 1, 0.0);
  for (int i = 0; i < kFine; ++i)
    acc[static_cast<std::size_t>(i) + 1] = acc[static_cast<std::size_t>(i)] +
                                           glm::length(fine[static_cast<std::size_t>((i + 1) % kFine)] -
                                                       fine[static_cast<std::size_t>(i)]);
  // Uniform in arc length over the front half (x axis to x axis through +z)
  // and over the back half separately, so that the samples pair up as mirror
  // images (the front and back halves differ in length).
  std::vector<dvec3> ra_pts;
  const double half_front = acc[kFine / 2], half_back = acc.back() - half_front;
  const int half_ns = ns / 2;  // samples per half (ns is even)
  for (int k = 0; k < ns; ++k) {
    const double target = k < half_ns ? half_front * k / half_ns : half_front + half_back * (k - half_ns) / half_ns;
    std::size_t i = 0;
    while (acc[i + 1] < target) ++i;
    const double f = (target - acc[i]) / (acc[i + 1] - acc[i]);
    ra_pts.push_back(mix(fine[i], fine[(i + 1) % kFine], f));
  }
  for (dvec3& p : ra_pts) p.z += trunk_bump(p.x, p.y, p.z);  // the top of the bust
  symmetrise_ring(ra_pts);
  return ra_pts;
}

void BodyBuilder::build_neck_base() {
  const int ns = n_.shoulder;
  // Neck base ring (Chest/Neck seam): tilted ellipse, low at the front
  // (suprasternale, [AN] 0.819 / 0.8165 H), high at the back (cervicale,
  // [AN] 0.864 / 0.857 H).
  // The neck widens at its base ([AN] 0.435 vs 0.398 m); the tilt of the ring
  // adds about 6 % to its length.
  const double nr = d_.neck_circumference * 1.03 / kTwoPi;
  const double nb_a = nr * 1.05, nb_b = nr * 0.95;
  const double nz = torso_z_ - 0.012 * H_;
  const double y_front = (a_.female ? 0.8165 : 0.819) * H_ + 0.004 * H_;
  const double y_back = (a_.female ? 0.857 : 0.864) * H_;
  neck_base_centre_ = {0, 0.5 * (y_front + y_back), nz};
  std::vector<dvec3> nb_pts;
  for (int i = 0; i < ns; ++i) {
    // Column i keeps the arc-length position of R_a's vertex i.
    const double psi = kTwoPi * i / ns;
    const double ca = std::cos(psi), sa = std::sin(psi);
    dvec3 p(nb_a * ca, 0, nz + nb_b * sa);
    p.y = mix(y_back, y_front, 0.5 + 0.5 * sa);
    nb_pts.push_back(p);
  }
  symmetrise_ring(nb_pts);
  neck_base_ = b.ring(nb_pts);

  // Collar joints: the sternoclavicular joints, beside the suprasternal notch.
  for (int side : {1, -1}) {
    centre[side > 0 ? kLCollar : kRCollar] = {side * 0.018 * H_, y_front - 0.008 * H_, nz + nb_b * 0.6};
    centre[side > 0 ? kLShoulder : kRShoulder] = {side * d_.shoulder_x, d_.shoulder_height, arm_z0()};
  }
}

std::vector<Ring> BodyBuilder::shoulder_loft(const Ring& ra_ring, const Section& ts) {
  const int ns = n_.shoulder;
  const int m = n_.blob_levels;
  const double nz = neck_base_centre_.z;
  // Bézier loft from R_a to the neck base, column by column.
  const double y_top = d_.shoulder_top_height;
  std::vector<Ring> levels{ra_ring};
  std::vector<std::array<dvec3, 4>> ctrl(static_cast<std::size_t>(ns));
  for (int i = 0; i < ns; ++i) {
    const dvec3 p0 = b.pos[ra_ring[static_cast<std::size_t>(i)]];
    const dvec3 p3 = b.pos[neck_base_[static_cast<std::size_t>(i)]];
    const double wl = smoothstep(ts.a * 0.95, ts.a * 1.3, std::abs(p0.x));
    dvec3 out(p3.x, 0, p3.z - nz);
    out = glm::length(out) > 1e-9 ? glm::normalize(out) : dvec3(1, 0, 0);
    const double hd = glm::length(dvec3(p0.x - p3.x, 0, p0.z - p3.z));
    // Trunk columns rise and curve in to the neck; arm columns rise over the
    // deltoid to the acromion, then follow the trapezius slope up to the neck.
    const dvec3 top_pt(p0.x * 0.93, y_top, mix(p0.z, p3.z, 0.3));
    const dvec3 p1 = p0 + dvec3(0, mix(0.55 * (p3.y - p0.y), 1.05 * (y_top - p0.y), wl), 0);
    const dvec3 p2_trunk = p3 + out * (0.4 * hd) - dvec3(0, 0.25 * (p3.y - p0.y), 0);
    const dvec3 p2_arm = p3 + (top_pt - p3) * 0.7;
    ctrl[static_cast<std::size_t>(i)] = {p0, p1, mix(p2_trunk, p2_arm, wl), p3};
  }
  for (int k = 1; k < m; ++k) {
    const double t = static_cast<double>(k) / m;
    std::vector<dvec3> pts;
    for (int i = 0; i < ns; ++i) {
      const auto& c = ctrl[static_cast<std::size_t>(i)];
      const double s = 1 - t;
      pts.push_back(s * s * s * c[0] + 3 * s * s * t * c[1] + 3 * s * t * t * c[2] + t * t * t * c[3]);
    }
    // Relax the ring along itself so the armpit folds of R_a fade out going
    // up (more with height); the two end rings stay fixed.
    const int iters = static_cast<int>(std::lround(16.0 * std::sqrt(std::sin(kPi * t)) * ns / 64.0));
    for (int it = 0; it < iters; ++it) {
      std::vector<dvec3> q = pts;
      for (int i = 0; i < ns; ++i) {
        const dvec3& pa = pts[static_cast<std::size_t>((i + ns - 1) % ns)];
        const dvec3& pb = pts[static_cast<std::size_t>((i + 1) % ns)];
        q[static_cast<std::size_t>(i)] = mix(pts[static_cast<std::size_t>(i)], 0.5 * (pa + pb), 0.5);
      }
      pts = q;
    }
    levels.push_back(b.ring(pts));
  }
  levels.push_back(neck_base_);
  return levels;
}

void BodyBuilder::build_shoulders(const Ring& rc) {
  const int ns = n_.shoulder;
  const Section ts = trunk_section(d_.armpit_height);
  const double ra = upper_arm_r() * 1.0;
  const double rx = ra * 0.9, rz = ra * 1.1;  // the upper arm's ellipse
  Ring ra_ring = b.ring(armpit_ring_points(ts, rx, rz));

  // Armpit bridges at x_pit, between the chest side and the arm's inner side.
  const double x_pit = 0.5 * (ts.a + (a_.upper_arm_x - rx));
  auto pick = [&](int side, bool front) {
    std::size_t best = 0;
    double bd = 1e300;
    for (std::size_t i = 0; i < ra_ring.size(); ++i) {
      const dvec3& p = b.pos[ra_ring[i]];
      if ((p.z > torso_z_) != front || p.x * side <= 0) continue;
      const double dd = std::abs(p.x - side * x_pit);
      if (dd < bd) {
        bd = dd;
        best = i;
      }
    }
    return best;
  };
  auto make_bridge = [&](std::size_t ia, std::size_t ib) {
    Ring br;
    const dvec3 pa = b.pos[ra_ring[ia]], pb = b.pos[ra_ring[ib]];
    for (int k = 1; k <= n_.armpit_bridge; ++k) {
      const double t = static_cast<double>(k) / (n_.armpit_bridge + 1);
      dvec3 p = mix(pa, pb, t);
      p.y += 0.004 * H_ * std::sin(kPi * t);  // the armpit vault
      br.push_back(b.add(p));
    }
    return br;
  };
  const std::size_t lf = pick(+1, true), lb = pick(+1, false);
  // The right folds are the mirror partners of the left ones.
  const std::size_t rf = (static_cast<std::size_t>(ns) / 2 + static_cast<std::size_t>(ns) - lf) %
                         static_cast<std::size_t>(ns);
  const std::size_t rb = (static_cast<std::size_t>(ns) / 2 + static_cast<std::size_t>(ns) - lb) %
                         static_cast<std::size_t>(ns);
  // Left: bridge from the back fold (lb) to the front fold (lf); the ring
  // runs lb -> 0 -> lf around the left arm.
  Ring bridge_l = make_bridge(lb, lf);
  auto [left_arm, rest] = b.split(ra_ring, lb, lf, bridge_l);
  // rest runs lf -> (front) -> rf -> (right arm) -> rb -> (back) -> lb, then the
  // bridge lf... reversed. Cut it with the right bridge from rf to rb.
  auto index_in = [](const Ring& r, std::uint32_t v) {
    return static_cast<std::size_t>(std::find(r.begin(), r.end(), v) - r.begin());
  };
  Ring bridge_r;  // mirror of the left bridge, front to back
  for (auto it = bridge_l.rbegin(); it != bridge_l.rend(); ++it) bridge_r.push_back(b.add(mirror_x(b.pos[*it])));
  auto [right_arm, chest_loop] = b.split(rest, index_in(rest, ra_ring[rf]), index_in(rest, ra_ring[rb]), bridge_r);
  armpit_left_loop_ = left_arm;
  armpit_right_loop_ = right_arm;
  Ring chest_top = chest_loop;
  b.align(chest_top, dvec3(1, 0, 0), dvec3(0, 1, 0));
  b.band(rc, chest_top, kChest);

  build_neck_base();
  const std::vector<Ring> levels = shoulder_loft(ra_ring, ts);
  // Collar patches: the columns of the arm arcs, up to just past the shoulder top.
  const int m = n_.blob_levels;
  const int k1 = std::max(1, static_cast<int>(std::lround(0.55 * m)));
  auto in_left_arc = [&](std::size_t i) {  // columns lb .. ns-1, 0 .. lf-1 (quads i..i+1)
    return i >= lb || i < lf;
  };
  auto in_right_arc = [&](std::size_t i) { return i >= rf && i < rb; };
  for (int k = 0; k < m; ++k) {
    b.grid_band(levels[static_cast<std::size_t>(k)], levels[static_cast<std::size_t>(k) + 1], [&](std::size_t i) {
      if (k < k1 && in_left_arc(i)) return static_cast<int>(kLCollar);
      if (k < k1 && in_right_arc(i)) return static_cast<int>(kRCollar);
      return static_cast<int>(kChest);
    });
  }
}

}  // namespace simhuman::io::bodygen_detail
