// BodyBuilder, arms (see io/bodygen_body.hpp): where the arms hang, the upper arm
// from the armpit loop to the elbow, the forearm, and the hand: palm, the thumb split
// off at the web, the fingers held together, rounded ends.
#include <algorithm>
#include <cmath>
#include <cstddef>
#include <functional>
#include <glm/geometric.hpp>
#include <utility>
#include <vector>

#include "io/bodygen_body.hpp"

namespace simhuman::io::bodygen_detail {

using namespace meshkit;

dvec3 BodyBuilder::arm_axis_at(int side, double y) const {
  // The soft-tissue axis of the upper arm, from below the shoulder to the elbow.
  const double t = (d_.shoulder_height - y) / (d_.shoulder_height - d_.elbow_height);
  const double x = mix(a_.upper_arm_x, d_.elbow_x, std::clamp(t, 0.0, 1.0));
  const double z = mix(arm_z0(), elbow_z(), std::clamp(t, 0.0, 1.0));
  return {side * x, y, z};
}

Profile BodyBuilder::upper_arm_profile() const {
  const double ua = upper_arm_r(), er = elbow_r();
  return Profile{{0.0, ua * 1.06}, {0.35, ua}, {0.8, mix(ua, er, 0.6)}, {1.0, er}};
}

Profile BodyBuilder::forearm_profile() const {
  const double fr = d_.forearm_circumference / kTwoPi, wr = d_.wrist_circumference / kTwoPi;
  return Profile{{0.0, elbow_r()}, {0.2, fr}, {0.6, mix(fr, wr, 0.55)}, {1.0, wr}};
}

Profile BodyBuilder::forearm_flat() { return Profile{{0.0, 0.0}, {0.3, 0.07}, {1.0, 0.22}}; }

/// Move the arm axis out where the upper arm, forearm or hand would come
/// closer than a clearance (assumption: 0.8 % H) to the trunk; heavy builds
/// and wide hips then hold the arms a little abducted.
void BodyBuilder::place_arms() {
  const double clr = 0.008 * H_;
  auto trunk_half = [&](double y) { return trunk_section(std::clamp(y, y_split(), d_.armpit_height)).a; };
  const Profile up = upper_arm_profile(), fore = forearm_profile(), flat = forearm_flat();
  // Push the line x0 -> x1 (over y0 -> y1) out until every sample clears.
  auto fix = [&](double& x0, double& x1, double y0, double y1, const std::function<double(double)>& medial) {
    for (int it = 0; it < 30; ++it) {
      double worst = 0, wt = 0;
      for (int k = 0; k <= 20; ++k) {
        const double t = k / 20.0;
        const double need = trunk_half(mix(y0, y1, t)) + clr + medial(t);
        const double deficit = need - mix(x0, x1, t);
        if (deficit > worst) {
          worst = deficit;
          wt = t;
        }
      }
      if (worst <= 1e-6) return;
      x0 += (worst + 1e-4) * (1 - wt);
      x1 += (worst + 1e-4) * wt;
    }
  };
  for (int pass = 0; pass < 3; ++pass) {
    double x_top = a_.upper_arm_x;
    fix(x_top, d_.elbow_x, y_armring(), d_.elbow_height, [&](double t) { return 0.9 * up(t); });
    a_.upper_arm_x = x_top;
    fix(d_.elbow_x, d_.wrist_x, d_.elbow_height, d_.wrist_height, [&](double t) { return (1 - flat(t)) * fore(t); });
    double w0 = d_.wrist_x, w1 = d_.wrist_x;
    fix(w0, w1, d_.wrist_height, d_.fingertip_height, [&](double) { return 0.28 * d_.hand_breadth; });
    d_.wrist_x = std::max(w0, w1);
  }
  d_.bideltoid_breadth = 2.0 * (a_.upper_arm_x + 0.92 * upper_arm_r());
}

void BodyBuilder::build_arm(int side) {
  const int sh = side > 0 ? kLShoulder : kRShoulder;
  const int fa = side > 0 ? kLForearm : kRForearm;
  const int hd = side > 0 ? kLHand : kRHand;
  const int co = side > 0 ? kLCollar : kRCollar;
  const int na = n_.arm;
  const double wr = d_.wrist_circumference / kTwoPi;
  const dvec3 elbow(side * d_.elbow_x, d_.elbow_height, elbow_z());
  const dvec3 wrist(side * d_.wrist_x, d_.wrist_height, wrist_z());
  centre[fa] = elbow;
  centre[hd] = wrist;

  // Upper arm: from the arm ring below the armpit to the elbow.
  const double y0 = y_armring();
  const dvec3 top = arm_axis_at(side, y0);
  const Profile r_up = upper_arm_profile();
  std::vector<Ring> rings;
  for (int k = 0; k <= n_.upper_arm_levels; ++k) {
    const double t = static_cast<double>(k) / n_.upper_arm_levels;
    const dvec3 c = mix(top, elbow, t);
    const double r = r_up(t);
    auto bump = [&](const dvec3& p, double lat, double fwd) {
      dvec3 q = p;
      // Olecranon at the back of the elbow; biceps in front.
      q.z -= 0.006 * H_ * smoothstep(0.75, 1.0, t) * gauss(lat * lat / 0.15) * std::max(0.0, -fwd);
      q.z += 0.004 * H_ * gauss((t - 0.45) * (t - 0.45) / 0.04) * std::max(0.0, fwd) * gauss(lat * lat / 0.3);
      return q;
    };
    rings.push_back(b.ring(section_ring(c, top - elbow, na, {r * 0.92, r * 0.9, r * 1.08, r * 1.08}, 2.2, side, bump)));
  }
  for (std::size_t k = 0; k + 1 < rings.size(); ++k) b.band(rings[k + 1], rings[k], sh);
  // The collar band from the armpit loop down to the arm ring.
  Ring loop = side > 0 ? armpit_left_loop_ : armpit_right_loop_;
  b.align(loop, dvec3(1, 0, 0), dvec3(0, 1, 0));
  b.band(rings.front(), loop, co);

  // Forearm.
  const Profile r_fa = forearm_profile(), flat = forearm_flat();
  std::vector<Ring> frings{rings.back()};
  for (int k = 1; k <= n_.forearm_levels; ++k) {
    const double t = static_cast<double>(k) / n_.forearm_levels;
    const dvec3 c = mix(elbow, wrist, t);
    const double r = r_fa(t), fl = flat(t);
    frings.push_back(b.ring(
        section_ring(c, elbow - wrist, na, {r * (1 - fl), r * (1 - fl), r * (1 + fl), r * (1 + fl)}, 2.2, side)));
  }
  for (std::size_t k = 0; k + 1 < frings.size(); ++k) b.band(frings[k + 1], frings[k], fa);

  build_hand(side, frings.back(), wrist, wr * (1 - flat(1.0)), wr * (1 + flat(1.0)));
  sleeve_y = long_sleeves ? d_.wrist_height + 0.01 * H_ : mix(y0, d_.elbow_height, 0.45);
}

void BodyBuilder::build_thumb(int side, Ring thumb_loop, const dvec3& base, const dvec3& tip, double r_thumb) {
  const int hd = side > 0 ? kLHand : kRHand;
  std::vector<Ring> tr;
  const int nl = n_.thumb_levels;
  for (int k = 0; k < nl; ++k) {
    const double t = static_cast<double>(k) / nl;
    const double r = r_thumb * mix(1.12, 0.85, std::sqrt(t));
    tr.push_back(
        b.ring(section_ring(mix(base, tip, t), base - tip, n_.thumb_around, {r * 0.95, r * 0.95, r, r}, 2.0, side)));
  }
  // Rounded end: two shrinking rings and the pole.
  const dvec3 dir = glm::normalize(tip - base);
  const double re = r_thumb * 0.85;
  for (double ang : {0.45, 0.9}) {
    const double rr = re * std::cos(ang * kPi / 2 * 1.0);
    tr.push_back(b.ring(section_ring(tip + dir * (re * std::sin(ang * kPi / 2)), base - tip, n_.thumb_around,
                                     {rr, rr, rr, rr}, 2.0, side)));
  }
  const std::uint32_t pole = b.add(tip + dir * re);
  b.align(thumb_loop, dvec3(1, 0, 0), dvec3(0, 1, 0));
  b.band(tr.front(), thumb_loop, hd);
  for (std::size_t k = 0; k + 1 < tr.size(); ++k) b.band(tr[k + 1], tr[k], hd);
  b.cap_below(pole, tr.back(), hd);
}

void BodyBuilder::build_hand(int side, const Ring& wrist_ring, const dvec3& wrist, double wtx, double wtz) {
  const int hd = side > 0 ? kLHand : kRHand;
  const double L = d_.hand_length, hb = d_.hand_breadth;
  const int nh = n_.hand_around;
  const dvec3 down(0, -1, 0), up(0, 1, 0);
  auto at = [&](double s, double dx_palm, double dz) {
    // Point on the hand axis s below the wrist, moved towards the palm (medial) and forwards.
    return wrist + down * s + dvec3(-side * dx_palm, 0, dz);
  };
  // Wrist -> carpus -> web (the split ring includes the thumb base).
  const double s_web = 0.36 * L;
  const double tx_palm = 0.15 * hb, tz_palm = 0.5 * hb;
  const double r_thumb = 0.125 * hb;
  std::vector<Ring> rings{wrist_ring};
  const int pre = std::max(1, n_.palm_levels / 2);
  for (int k = 1; k <= pre; ++k) {
    const double t = static_cast<double>(k) / pre;
    const double s = s_web * t;
    const double tx = mix(wtx, tx_palm * 1.05, smoothstep(0, 1, t));
    const double tzf = mix(wtz, tz_palm + 2.5 * r_thumb, smoothstep(0, 1, t));
    const double tzb = mix(wtz, tz_palm, smoothstep(0, 1, t));
    const double zc = 0.5 * (tzf - tzb);
    std::vector<dvec3> pts = section_ring(at(s, 0.02 * hb * t, zc), up, nh,
                                          {tx, tx * (1 + 0.25 * t), 0.5 * (tzf + tzb), 0.5 * (tzf + tzb)}, 2.4, side);
    rings.push_back(b.ring(pts));
  }
  for (std::size_t k = 0; k + 1 < rings.size(); ++k) b.band(rings[k + 1], rings[k], hd);
  const Ring& web = rings.back();
  // Bridge across the web between thumb and index, from the palm side to the back.
  const double z_web = wrist.z + tz_palm + 0.12 * r_thumb;
  const dvec3 web_c = b.centroid(web);
  const std::size_t i_back = b.nearest(web, dvec3(web_c.x + side * 0.3 * hb, web_c.y, z_web));
  const std::size_t i_palm = b.nearest(web, dvec3(web_c.x - side * 0.3 * hb, web_c.y, z_web));
  Ring bridge;
  const int nbr = std::max(1, nh / 8);
  for (int k = 1; k <= nbr; ++k) {
    const double t = static_cast<double>(k) / (nbr + 1);
    dvec3 p = mix(b.pos[web[i_palm]], b.pos[web[i_back]], t);
    p.y -= 0.012 * hb * std::sin(kPi * t);
    bridge.push_back(b.add(p));
  }
  auto [h1, h2] = b.split(web, i_palm, i_back, bridge);
  // The thumb half holds the web's most forward vertex.
  std::uint32_t front_v = web[0];
  for (std::uint32_t v : web)
    if (b.pos[v].z > b.pos[front_v].z) front_v = v;
  const bool h1_thumb = std::find(h1.begin(), h1.end(), front_v) != h1.end();
  Ring thumb_loop = h1_thumb ? h1 : h2, palm_loop = h1_thumb ? h2 : h1;

  // Thumb: down and a little forward and towards the palm.
  build_thumb(side, std::move(thumb_loop), at(s_web + 0.03 * L, 0.1 * hb, tz_palm + 1.38 * r_thumb),
              at(0.64 * L, 0.13 * hb, tz_palm + 1.2 * r_thumb), r_thumb);
  // Palm and fingers (held together), slightly curled towards the palm.
  {
    std::vector<Ring> pr;
    const int nl = n_.palm_levels - pre + n_.finger_levels;
    const double s0 = s_web + 0.05 * L, s1 = 0.93 * L;
    for (int k = 0; k <= nl; ++k) {
      const double t = static_cast<double>(k) / nl;
      const double s = mix(s0, s1, t);
      const double fing = smoothstep(0.5 * L, 0.6 * L, s);
      const double tz = tz_palm * mix(1.0, 0.9, fing) * (1 - 0.25 * smoothstep(0.8 * L, s1, s));
      const double tx = tx_palm * mix(1.0, 0.72, fing);
      const double curl = 0.06 * hb * smoothstep(0.45 * L, L, s);
      const double zc = 0.06 * hb * smoothstep(0.6 * L, L, s);  // the middle finger is longest
      auto grooves = [&](const dvec3& p, double, double) {
        // Shallow grooves between the four fingers (front-back positions).
        dvec3 q = p;
        if (fing > 0) {
          const double zz = (p.z - (wrist.z + zc)) / tz;
          double g = 0;
          for (double zg : {-0.5, 0.0, 0.5}) g += gauss((zz - zg) * (zz - zg) / 0.008);
          const dvec3 c = at(s, curl, zc);
          q.x = c.x + (q.x - c.x) * (1 - 0.28 * fing * g);
        }
        return q;
      };
      pr.push_back(b.ring(section_ring(at(s, curl, zc), up, nh, {tx, tx, tz, tz}, 2.6, side, grooves)));
    }
    const dvec3 c_end = at(s1, 0.06 * hb, 0.06 * hb);
    const double rtx = tx_palm * 0.72, rtz = tz_palm * 0.9 * 0.75;
    const double cap_len = L - s1;
    for (double ang : {0.4, 0.75}) {
      const double k = std::cos(ang * kPi / 2);
      pr.push_back(b.ring(section_ring(c_end + down * (cap_len * std::sin(ang * kPi / 2)), up, nh,
                                       {rtx * k, rtx * k, rtz * k, rtz * k}, 2.4, side)));
    }
    const std::uint32_t pole = b.add(c_end + down * cap_len);
    b.align(palm_loop, dvec3(1, 0, 0), dvec3(0, 1, 0));
    b.band(pr.front(), palm_loop, hd);
    for (std::size_t k = 0; k + 1 < pr.size(); ++k) b.band(pr[k + 1], pr[k], hd);
    b.cap_below(pole, pr.back(), hd);
  }
}

}  // namespace simhuman::io::bodygen_detail
