// generate_body(): the segment meshes and joint tree of a procedural human.
//
// Construction. The whole skin is first built as ONE vertex pool with triangles
// tagged by segment, so that neighbouring segments use the very same seam
// vertices; only at the end is it cut into one Mesh per segment (each with its
// own copy of its seam vertices, as the dissertation's Design §4.2 describes).
// The surface is made of
//  * rings: closed loops of vertices, all in the same angular sense about the
//    direction in which the sweep "rises" (angle from u towards w, with the rise
//    direction d = w × u), so that band() between two rings of any vertex counts
//    (a zipper over normalised arc length) always faces outwards;
//  * caps: a fan from a ring to a pole vertex (top of the head, finger and thumb
//    tips, toes);
//  * splits: a ring cut in two by a "bridge" chain of vertices across it; each
//    half plus the bridge is again a ring. The crotch splits the trunk into the
//    two legs, the armpits split the shoulder girdle into the arms and the
//    chest, the thumb web splits the hand into thumb and fingers. Each bridge
//    edge is used once by each half, so the union stays a closed 2-manifold of
//    genus 0 (Euler characteristic 2).
// Shapes are generalised cylinders: superellipse cross-sections whose radii
// follow the anthropometric profile along the bone (see bodygen_anthro.cpp),
// with smooth bumps (bust, buttocks, patella, calf, elbow, nose, ears...). The
// head and the shoulder girdle are lofts: the head is a star-shaped radial
// surface about its centre, the shoulders are Bézier lofts from the armpit ring
// up to the neck base. Normals are area-weighted over the welded surface, so
// copies of a seam vertex get identical normals.
#include <algorithm>
#include <array>
#include <cmath>
#include <cstdint>
#include <functional>
#include <map>
#include <stdexcept>
#include <string>
#include <utility>
#include <vector>

#include <glm/geometric.hpp>
#include <glm/vec2.hpp>
#include <glm/vec3.hpp>

#include "io/bodygen.hpp"
#include "io/bodygen_detail.hpp"

namespace simhuman::io {

namespace {

using bodygen_detail::Anthro;
using dvec2 = glm::dvec2;
using dvec3 = glm::dvec3;

constexpr double kPi = 3.14159265358979323846;
constexpr double kTwoPi = 2.0 * kPi;

// ---------------------------------------------------------------------------
// Segments, in joint-tree order (depth first, parents first).
enum Seg : int {
  kHip,
  kAbdomen,
  kChest,
  kNeck,
  kHead,
  kLCollar,
  kLShoulder,
  kLForearm,
  kLHand,
  kRCollar,
  kRShoulder,
  kRForearm,
  kRHand,
  kLThigh,
  kLShin,
  kLFoot,
  kRThigh,
  kRShin,
  kRFoot,
  kSegCount
};
const std::array<const char*, kSegCount> kSegNames = {
    "Hip",           "Abdomen",      "Chest",       "Neck",          "Head",
    "Left_Collar",   "Left_Shoulder", "Left_Forearm", "Left_Hand",    "Right_Collar",
    "Right_Shoulder", "Right_Forearm", "Right_Hand",  "Left_Thigh",   "Left_Shin",
    "Left_Foot",     "Right_Thigh",  "Right_Shin",  "Right_Foot"};
const std::array<int, kSegCount> kSegParent = {-1, kHip,      kAbdomen,   kChest,     kNeck,
                                               kChest,        kLCollar,   kLShoulder, kLForearm,
                                               kChest,        kRCollar,   kRShoulder, kRForearm,
                                               kHip,          kLThigh,    kLShin,     kHip,
                                               kRThigh,       kRShin};

// ---------------------------------------------------------------------------
// Small maths.
double smoothstep(double e0, double e1, double x) {
  const double t = std::clamp((x - e0) / (e1 - e0), 0.0, 1.0);
  return t * t * (3.0 - 2.0 * t);
}
double mix(double a, double b, double t) { return a + (b - a) * t; }
dvec3 mix(const dvec3& a, const dvec3& b, double t) { return a + (b - a) * t; }
double gauss(double d2) { return std::exp(-d2); }
/// Signed power: sign(v) |v|^e.
double spow(double v, double e) { return v < 0 ? -std::pow(-v, e) : std::pow(v, e); }

/// Monotone piecewise-cubic interpolation (Fritsch & Carlson 1980) through knots.
class Profile {
 public:
  Profile(std::initializer_list<std::pair<double, double>> knots) : k_(knots) {
    const std::size_t n = k_.size();
    m_.assign(n, 0.0);
    if (n < 2) return;
    std::vector<double> delta(n - 1);
    for (std::size_t i = 0; i + 1 < n; ++i)
      delta[i] = (k_[i + 1].second - k_[i].second) / (k_[i + 1].first - k_[i].first);
    m_[0] = delta[0];
    m_[n - 1] = delta[n - 2];
    for (std::size_t i = 1; i + 1 < n; ++i)
      m_[i] = (delta[i - 1] * delta[i] <= 0) ? 0.0 : 0.5 * (delta[i - 1] + delta[i]);
    for (std::size_t i = 0; i + 1 < n; ++i) {
      if (delta[i] == 0) {
        m_[i] = m_[i + 1] = 0;
        continue;
      }
      const double a = m_[i] / delta[i], b = m_[i + 1] / delta[i];
      const double s = a * a + b * b;
      if (s > 9.0) {
        const double t = 3.0 / std::sqrt(s);
        m_[i] = t * a * delta[i];
        m_[i + 1] = t * b * delta[i];
      }
    }
  }
  double operator()(double x) const {
    if (x <= k_.front().first) return k_.front().second;
    if (x >= k_.back().first) return k_.back().second;
    std::size_t i = 0;
    while (x > k_[i + 1].first) ++i;
    const double h = k_[i + 1].first - k_[i].first;
    const double t = (x - k_[i].first) / h;
    const double t2 = t * t, t3 = t2 * t;
    return (2 * t3 - 3 * t2 + 1) * k_[i].second + (t3 - 2 * t2 + t) * h * m_[i] +
           (-2 * t3 + 3 * t2) * k_[i + 1].second + (t3 - t2) * h * m_[i + 1];
  }

 private:
  std::vector<std::pair<double, double>> k_;
  std::vector<double> m_;
};

/// Point of a superellipse with half-axes (a, b+) / (a, b-) for the positive /
/// negative second coordinate, exponent e (2 = ellipse), at angle phi.
dvec2 superellipse(double phi, double a, double b_pos, double b_neg, double e) {
  const double c = std::cos(phi), s = std::sin(phi);
  return {a * spow(c, 2.0 / e), (s >= 0 ? b_pos : b_neg) * spow(s, 2.0 / e)};
}

/// Perimeter of that superellipse (numerically).
double superellipse_perimeter(double a, double b_pos, double b_neg, double e) {
  constexpr int kN = 256;
  double len = 0;
  dvec2 prev = superellipse(0, a, b_pos, b_neg, e);
  for (int i = 1; i <= kN; ++i) {
    const dvec2 p = superellipse(kTwoPi * i / kN, a, b_pos, b_neg, e);
    len += glm::length(p - prev);
    prev = p;
  }
  return len;
}

/// Depth scale so that the ellipse (a, b·s) has perimeter c (bisection).
double depth_for_perimeter(double a, double b_pos, double b_neg, double e, double c) {
  double lo = 0.3, hi = 3.0;
  for (int it = 0; it < 50; ++it) {
    const double mid = 0.5 * (lo + hi);
    if (superellipse_perimeter(a, b_pos * mid, b_neg * mid, e) < c)
      lo = mid;
    else
      hi = mid;
  }
  return 0.5 * (lo + hi);
}

/// Samples x in [x0, x1] with density proportional to rho(x) (inverse CDF).
std::vector<double> warp_samples(double x0, double x1, int n, bool include_end,
                                 const std::function<double(double)>& rho) {
  constexpr int kFine = 2048;
  std::vector<double> cdf(kFine + 1, 0.0);
  for (int i = 1; i <= kFine; ++i) {
    const double xa = x0 + (x1 - x0) * (i - 1) / kFine, xb = x0 + (x1 - x0) * i / kFine;
    cdf[static_cast<std::size_t>(i)] = cdf[static_cast<std::size_t>(i - 1)] + 0.5 * (rho(xa) + rho(xb));
  }
  std::vector<double> out;
  const int denom = include_end ? n - 1 : n;
  for (int k = 0; k < n; ++k) {
    const double target = cdf.back() * k / denom;
    std::size_t i = 1;
    while (i < cdf.size() - 1 && cdf[i] < target) ++i;
    const double f = (target - cdf[i - 1]) / std::max(1e-300, cdf[i] - cdf[i - 1]);
    out.push_back(x0 + (x1 - x0) * (static_cast<double>(i - 1) + f) / kFine);
  }
  return out;
}

// ---------------------------------------------------------------------------
// Level-of-detail counts. Every ring count that meets another segment's ring is
// derived from these, so seams match at both levels.
struct Counts {
  int torso;          ///< hip / abdomen / chest ring vertices (multiple of 4)
  int crotch_bridge;  ///< interior vertices of the crotch bridge
  int leg;            ///< thigh / shin rings
  int arm;            ///< upper arm / forearm rings
  int shoulder;       ///< armpit ring, shoulder loft, neck (multiple of 4)
  int armpit_bridge;
  int hip_levels, abdomen_levels, chest_levels;
  int blob_levels, neck_levels;
  int head_around, head_rings;
  int thigh_levels, shin_levels, upper_arm_levels, forearm_levels;
  int hand_around, palm_levels, finger_levels, thumb_around, thumb_levels;
  int foot_around, foot_fan, foot_forward;
};
Counts counts_for(BodyLod lod) {
  if (lod == BodyLod::reduced)
    return Counts{24, 1, 12, 10, 32, 1, 2, 2, 2, 5, 2, 22, 13, 4, 5, 4, 4,
                  10, 2, 3, 6, 2, 12, 3, 4};
  return Counts{48, 5, 26, 20, 64, 3, 6, 4, 5, 12, 5, 60, 34, 9, 10, 9, 9,
                20, 4, 7, 12, 5, 24, 7, 9};
}

// ---------------------------------------------------------------------------
// The single-pool surface builder.
using Ring = std::vector<std::uint32_t>;

struct Builder {
  std::vector<dvec3> pos;
  std::vector<std::array<std::uint32_t, 3>> tris;
  std::vector<int> tri_seg;

  std::uint32_t add(const dvec3& p) {
    pos.push_back(p);
    return static_cast<std::uint32_t>(pos.size() - 1);
  }
  Ring ring(const std::vector<dvec3>& pts) {
    Ring r;
    r.reserve(pts.size());
    for (const dvec3& p : pts) r.push_back(add(p));
    return r;
  }
  void tri(std::uint32_t a, std::uint32_t b, std::uint32_t c, int seg) {
    tris.push_back({a, b, c});
    tri_seg.push_back(seg);
  }
  /// Normalised cumulative arc length of each vertex of a closed ring.
  std::vector<double> params(const Ring& r) const {
    std::vector<double> t(r.size(), 0.0);
    double total = 0;
    for (std::size_t i = 0; i < r.size(); ++i) {
      total += glm::length(pos[r[(i + 1) % r.size()]] - pos[r[i]]);
      if (i + 1 < r.size()) t[i + 1] = total;
    }
    for (double& v : t) v /= total;
    return t;
  }
  /// Zipper between a lower and an upper ring (both in the standard angular
  /// sense, index 0 at corresponding places). seg_of(i) may pick the segment
  /// by position along the lower ring.
  void band(const Ring& lo, const Ring& up, int seg) {
    band(lo, up, [seg](double) { return seg; });
  }
  void band(const Ring& lo, const Ring& up, const std::function<int(double)>& seg_at) {
    const std::size_t n = lo.size(), m = up.size();
    std::vector<double> pa, pb;
    if (!angular_params(lo, up, pa, pb)) {
      pa = params(lo);
      pb = params(up);
    }
    std::size_t i = 0, j = 0;
    while (i < n || j < m) {
      const double na = i < n ? (i + 1 < n ? pa[i + 1] : pa[0] + 1.0) : 1e9;
      const double nb = j < m ? (j + 1 < m ? pb[j + 1] : pb[0] + 1.0) : 1e9;
      const double at = i < n ? pa[i] : 1.0;
      if (na <= nb) {
        tri(lo[i % n], up[j % m], lo[(i + 1) % n], seg_at(at));
        ++i;
      } else {
        tri(lo[i % n], up[j % m], up[(j + 1) % m], seg_at(at));
        ++j;
      }
    }
  }
  /// Newell normal of a ring (along its rise direction for a standard ring).
  dvec3 ring_normal(const Ring& r) const {
    dvec3 nrm(0);
    for (std::size_t i = 0; i < r.size(); ++i) nrm += glm::cross(pos[r[i]], pos[r[(i + 1) % r.size()]]);
    return nrm;
  }
  /// Angle about the common axis of two rings, in turns from the lower ring's
  /// first vertex, for both rings; false when a ring is not star-shaped about
  /// the axis (then the zipper falls back to arc length).
  bool angular_params(const Ring& lo, const Ring& up, std::vector<double>& pa, std::vector<double>& pb) const {
    dvec3 d = ring_normal(lo) + ring_normal(up);
    if (glm::length(d) < 1e-12) return false;
    d = glm::normalize(d);
    const dvec3 c = 0.5 * (centroid(lo) + centroid(up));
    dvec3 e1 = pos[lo[0]] - c;
    e1 -= d * glm::dot(e1, d);
    if (glm::length(e1) < 1e-12) return false;
    e1 = glm::normalize(e1);
    const dvec3 e2 = glm::cross(d, e1);
    auto turns = [&](const Ring& r, std::vector<double>& t) {
      t.clear();
      double prev = 0;
      for (std::size_t i = 0; i < r.size(); ++i) {
        const dvec3 v = pos[r[i]] - c;
        double a = std::atan2(glm::dot(v, e2), glm::dot(v, e1)) / kTwoPi;  // (-0.5, 0.5]
        if (i == 0) {
          if (a > 0.25 || a < -0.25) return false;
        } else {
          while (a < prev) a += 1.0;
          if (a - prev > 0.5) return false;  // jumped backwards: not star-shaped
        }
        t.push_back(a);
        prev = a;
      }
      return t.back() < t.front() + 1.0;
    };
    return turns(lo, pa) && turns(up, pb);
  }
  /// Band between two rings with equal counts, quad by quad; seg_of(column).
  void grid_band(const Ring& lo, const Ring& up, const std::function<int(std::size_t)>& seg_of) {
    const std::size_t n = lo.size();
    for (std::size_t i = 0; i < n; ++i) {
      const std::size_t k = (i + 1) % n;
      const int s = seg_of(i);
      // Diagonals mirror across x = 0, so a symmetric grid gives a symmetric mesh.
      if (pos[lo[i]].x + pos[lo[k]].x + pos[up[i]].x + pos[up[k]].x >= 0) {
        tri(lo[i], up[i], lo[k], s);
        tri(lo[k], up[i], up[k], s);
      } else {
        tri(lo[i], up[i], up[k], s);
        tri(lo[i], up[k], lo[k], s);
      }
    }
  }
  /// Close a ring with a pole above it (the pole lies in the rise direction).
  void cap_above(const Ring& lo, std::uint32_t pole, int seg) {
    for (std::size_t i = 0; i < lo.size(); ++i) tri(lo[i], pole, lo[(i + 1) % lo.size()], seg);
  }
  /// Close a ring with a pole below it.
  void cap_below(std::uint32_t pole, const Ring& up, int seg) {
    for (std::size_t j = 0; j < up.size(); ++j) tri(pole, up[j], up[(j + 1) % up.size()], seg);
  }
  /// Cut ring r by a bridge of interior vertices running from r[ia] to r[ib].
  /// Returns the two halves, each in the ring's angular sense: first the half
  /// holding r[ia..ib] (forward), then the one holding r[ib..ia].
  std::pair<Ring, Ring> split(const Ring& r, std::size_t ia, std::size_t ib, const Ring& bridge) const {
    const std::size_t n = r.size();
    Ring a, b;
    for (std::size_t k = ia;; k = (k + 1) % n) {
      a.push_back(r[k]);
      if (k == ib) break;
    }
    for (auto it = bridge.rbegin(); it != bridge.rend(); ++it) a.push_back(*it);
    for (std::size_t k = ib;; k = (k + 1) % n) {
      b.push_back(r[k]);
      if (k == ia) break;
    }
    for (std::uint32_t v : bridge) b.push_back(v);
    return {a, b};
  }
  /// Rotate a ring so that it starts at the vertex whose direction from the
  /// ring's centroid, within the plane ⟂ d, is closest to dir.
  void align(Ring& r, const dvec3& dir, const dvec3& d) const {
    const dvec3 c = centroid(r);
    std::size_t best = 0;
    double best_dot = -2;
    for (std::size_t i = 0; i < r.size(); ++i) {
      dvec3 v = pos[r[i]] - c;
      v -= d * glm::dot(v, d);
      const double l = glm::length(v);
      if (l < 1e-12) continue;
      const double dd = glm::dot(v / l, dir);
      if (dd > best_dot + 1e-12) {
        best_dot = dd;
        best = i;
      }
    }
    std::rotate(r.begin(), r.begin() + static_cast<std::ptrdiff_t>(best), r.end());
  }
  dvec3 centroid(const Ring& r) const {
    dvec3 c(0);
    for (std::uint32_t v : r) c += pos[v];
    return c / static_cast<double>(r.size());
  }
  std::size_t nearest(const Ring& r, const dvec3& p) const {
    std::size_t best = 0;
    double bd = 1e300;
    for (std::size_t i = 0; i < r.size(); ++i) {
      const double dd = glm::dot(pos[r[i]] - p, pos[r[i]] - p);
      if (dd < bd) {
        bd = dd;
        best = i;
      }
    }
    return best;
  }
};

/// Frame of a ring whose sweep rises along d: u ⟂ d (towards +x where possible),
/// w = u × d, so that angle u→w is the standard sense.
struct Frame {
  dvec3 u, w, d;
};
Frame frame_rising(const dvec3& rise) {
  Frame f;
  f.d = glm::normalize(rise);
  dvec3 u = dvec3(1, 0, 0) - f.d * f.d.x;
  f.u = glm::normalize(u);
  f.w = glm::cross(f.u, f.d);
  return f;
}

// ---------------------------------------------------------------------------
// The body.
class BodyBuilder {
 public:
  explicit BodyBuilder(const Anthro& a) : a_(a), d_(a_.d), n_(counts_for(a.params.lod)), H_(a.H) {}

  /// Fit the trunk to the girths and hang the arms clear of it; after this
  /// dims() holds the final dimensions.
  void prepare() {
    fit_girths();
    place_arms();
  }
  const BodyDimensions& dims() const { return d_; }

  void build() {
    prepare();
    build_trunk();
    // The left limbs are built, then mirrored: the right side is the exact
    // mirror image of the left (the trunk is built exactly symmetric).
    std::size_t v0 = b.pos.size(), t0 = b.tris.size();
    build_arm(+1);
    mirror_part(v0, t0, {{kLCollar, kRCollar}, {kLShoulder, kRShoulder}, {kLForearm, kRForearm}, {kLHand, kRHand}});
    v0 = b.pos.size();
    t0 = b.tris.size();
    build_leg(+1);
    mirror_part(v0, t0, {{kHip, kHip}, {kLThigh, kRThigh}, {kLShin, kRShin}, {kLFoot, kRFoot}});
    for (auto [l, r] : {std::pair{kLCollar, kRCollar}, {kLShoulder, kRShoulder}, {kLForearm, kRForearm},
                        {kLHand, kRHand}, {kLThigh, kRThigh}, {kLShin, kRShin}, {kLFoot, kRFoot}})
      centre[static_cast<std::size_t>(r)] = mirror(centre[static_cast<std::size_t>(l)]);
    build_neck_and_head();
  }

  Builder b;
  // Joint centres, by segment.
  std::array<dvec3, kSegCount> centre{};
  // Head frame, for face colouring.
  dvec3 head_centre{0}, head_axis{0, 1, 0};
  double head_scale = 1;  ///< head height / the 1.75 m man's (feature sizes scale with it)
  double sleeve_y = 0;
  bool long_sleeves = false;

 private:
  Anthro a_;
  BodyDimensions& d_;
  Counts n_;
  double H_;

  // Rings shared between parts.
  Ring armpit_left_loop_, armpit_right_loop_;
  Ring crotch_left_loop_, crotch_right_loop_;
  Ring neck_base_;
  dvec3 neck_base_centre_{0};
  double torso_z_ = 0;  ///< z of the trunk's section centres (coronal reference)

  static dvec3 mirror(const dvec3& p) { return {-p.x, p.y, p.z}; }

  /// Append the mirror image (x -> -x) of the vertices from v0 and triangles
  /// from t0, with segments renamed; triangle corners that are older vertices
  /// (the trunk seam the part hangs from) map to the trunk's own mirror vertex.
  void mirror_part(std::size_t v0, std::size_t t0, const std::map<int, int>& seg_map) {
    std::map<std::array<double, 3>, std::uint32_t> old;
    for (std::size_t v = 0; v < v0; ++v) old.emplace(std::array<double, 3>{b.pos[v].x, b.pos[v].y, b.pos[v].z}, static_cast<std::uint32_t>(v));
    const std::size_t v1 = b.pos.size(), t1 = b.tris.size();
    std::vector<std::uint32_t> vmap(v1, 0);
    for (std::size_t v = v0; v < v1; ++v) vmap[v] = b.add(mirror(b.pos[v]));
    auto map_v = [&](std::uint32_t v) {
      if (v >= v0) return vmap[v];
      const dvec3 m = mirror(b.pos[v]);
      const auto it = old.find({m.x, m.y, m.z});
      if (it == old.end()) throw std::logic_error("bodygen: trunk is not mirror-symmetric at a limb seam");
      return it->second;
    };
    for (std::size_t t = t0; t < t1; ++t) {
      const auto tri = b.tris[t];
      b.tri(map_v(tri[0]), map_v(tri[2]), map_v(tri[1]), seg_map.at(b.tri_seg[t]));
    }
  }

  /// Make a ring sampled at angles 2 pi i / n exactly mirror-symmetric: the
  /// points with x < 0 are replaced by the mirror images of their partners.
  static void symmetrise(std::vector<dvec3>& pts) {
    const std::size_t n = pts.size();
    for (std::size_t i = 0; i < n; ++i) {
      const std::size_t j = (n / 2 + n - i) % n;  // partner of i
      if (4 * i == n || 4 * i == 3 * n) pts[i].x = 0.0;
      else if (4 * i > n && 4 * i < 3 * n) pts[i] = mirror(pts[j]);
    }
  }

  // --- Trunk section profile ------------------------------------------------
  struct Section {
    double a, front, back, e;
  };
  double y_split() const { return d_.crotch_height + 0.012 * H_; }
  double y_rc() const { return d_.armpit_height - 0.012 * H_; }

  Section trunk_section(double y) const {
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
  double e_hip_ = 2.3, e_waist_ = 2.3, e_chest_ = 2.5;
  double k_hip_ = 1, k_waist_ = 1, k_chest_ = 1;

  void fit_girths() {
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

  /// Move the arm axis out where the upper arm, forearm or hand would come
  /// closer than a clearance (assumption: 0.8 % H) to the trunk; heavy builds
  /// and wide hips then hold the arms a little abducted.
  void place_arms() {
    const double clr = 0.008 * H_;
    auto trunk_half = [&](double y) {
      return trunk_section(std::clamp(y, y_split(), d_.armpit_height)).a;
    };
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

  /// Soft-tissue bumps of the trunk, as a z displacement at (x, y) on the front
  /// (side > 0) or back (side < 0).
  double trunk_bump(double x, double y, double z) const {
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

  std::vector<dvec3> trunk_ring_points(double y, int n) const {
    const Section s = trunk_section(y);
    std::vector<dvec3> pts;
    for (int i = 0; i < n; ++i) {
      const double phi = kTwoPi * i / n;
      const dvec2 q = superellipse(phi, s.a, s.front, s.back, s.e);
      dvec3 p(q.x, y, torso_z_ + q.y);
      p.z += trunk_bump(p.x, p.y, p.z);
      pts.push_back(p);
    }
    symmetrise(pts);
    return pts;
  }

  // --- Trunk ---------------------------------------------------------------
  void build_trunk() {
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

  // --- Shoulder girdle -------------------------------------------------------
  // The armpit ring R_a (just above the armpits) goes round the chest and both
  // upper arms; two bridges through the armpits cut it into left arm, chest and
  // right arm. Above it a Bézier loft rises over the shoulders to the neck base.
  dvec3 arm_axis_at(int side, double y) const {
    // The soft-tissue axis of the upper arm, from below the shoulder to the elbow.
    const double t = (d_.shoulder_height - y) / (d_.shoulder_height - d_.elbow_height);
    const double x = mix(a_.upper_arm_x, d_.elbow_x, std::clamp(t, 0.0, 1.0));
    const double z = mix(arm_z0(), elbow_z(), std::clamp(t, 0.0, 1.0));
    return {side * x, y, z};
  }
  double arm_z0() const { return torso_z_ - 0.004 * H_; }
  double elbow_z() const { return torso_z_ - 0.012 * H_; }
  double wrist_z() const { return torso_z_ + 0.004 * H_; }
  double upper_arm_r() const { return d_.upper_arm_circumference / kTwoPi; }
  double elbow_r() const { return 0.9 * d_.forearm_circumference / kTwoPi; }
  /// Radius along the upper arm (0 = arm ring below the armpit, 1 = elbow).
  Profile upper_arm_profile() const {
    const double ua = upper_arm_r(), er = elbow_r();
    return Profile{{0.0, ua * 1.06}, {0.35, ua}, {0.8, mix(ua, er, 0.6)}, {1.0, er}};
  }
  /// Radius along the forearm (0 = elbow, 1 = wrist) and its flattening: the
  /// wrist is wider front-back than side to side (radius and ulna side by side).
  Profile forearm_profile() const {
    const double fr = d_.forearm_circumference / kTwoPi, wr = d_.wrist_circumference / kTwoPi;
    return Profile{{0.0, elbow_r()}, {0.2, fr}, {0.6, mix(fr, wr, 0.55)}, {1.0, wr}};
  }
  static Profile forearm_flat() { return Profile{{0.0, 0.0}, {0.3, 0.07}, {1.0, 0.22}}; }
  double y_armring() const { return d_.armpit_height - 0.02 * H_; }

  void build_shoulders(const Ring& rc) {
    const int ns = n_.shoulder;
    const double ya = d_.armpit_height;
    const Section ts = trunk_section(ya);
    const double ra = upper_arm_r() * 1.0;
    const double rx = ra * 0.9, rz = ra * 1.1;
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
      acc[static_cast<std::size_t>(i + 1)] =
          acc[static_cast<std::size_t>(i)] +
          glm::length(fine[static_cast<std::size_t>((i + 1) % kFine)] - fine[static_cast<std::size_t>(i)]);
    // Uniform in arc length over the front half (x axis to x axis through +z)
    // and over the back half separately, so that the samples pair up as mirror
    // images (the front and back halves differ in length).
    std::vector<dvec3> ra_pts;
    const double half_front = acc[kFine / 2], half_back = acc.back() - half_front;
    for (int k = 0; k < ns; ++k) {
      const double target = k < ns / 2 ? half_front * k / (ns / 2) : half_front + half_back * (k - ns / 2) / (ns / 2);
      std::size_t i = 0;
      while (acc[i + 1] < target) ++i;
      const double f = (target - acc[i]) / (acc[i + 1] - acc[i]);
      ra_pts.push_back(mix(fine[i], fine[(i + 1) % kFine], f));
    }
    for (dvec3& p : ra_pts) p.z += trunk_bump(p.x, p.y, p.z);  // the top of the bust
    symmetrise(ra_pts);
    Ring ra_ring = b.ring(ra_pts);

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
    const std::size_t rf = (static_cast<std::size_t>(ns) / 2 + static_cast<std::size_t>(ns) - lf) % static_cast<std::size_t>(ns);
    const std::size_t rb = (static_cast<std::size_t>(ns) / 2 + static_cast<std::size_t>(ns) - lb) % static_cast<std::size_t>(ns);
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
    for (auto it = bridge_l.rbegin(); it != bridge_l.rend(); ++it) bridge_r.push_back(b.add(mirror(b.pos[*it])));
    auto [right_arm, chest_loop] = b.split(rest, index_in(rest, ra_ring[rf]), index_in(rest, ra_ring[rb]), bridge_r);
    armpit_left_loop_ = left_arm;
    armpit_right_loop_ = right_arm;
    Ring chest_top = chest_loop;
    b.align(chest_top, dvec3(1, 0, 0), dvec3(0, 1, 0));
    Ring rc_aligned = rc;
    b.band(rc_aligned, chest_top, kChest);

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
    symmetrise(nb_pts);
    neck_base_ = b.ring(nb_pts);

    // Bézier loft from R_a to the neck base, column by column.
    const int m = n_.blob_levels;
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
    // Collar patches: the columns of the arm arcs, up to just past the shoulder top.
    const int k1 = std::max(1, static_cast<int>(std::lround(0.55 * m)));
    auto in_left_arc = [&](std::size_t i) {  // columns lb .. ns-1, 0 .. lf-1 (quads i..i+1)
      return i >= lb || i < lf;
    };
    auto in_right_arc = [&](std::size_t i) { return i >= rf && i < rb; };
    for (int k = 0; k < m; ++k) {
      b.grid_band(levels[static_cast<std::size_t>(k)], levels[static_cast<std::size_t>(k + 1)],
                  [&](std::size_t i) {
                    if (k < k1 && in_left_arc(i)) return static_cast<int>(kLCollar);
                    if (k < k1 && in_right_arc(i)) return static_cast<int>(kRCollar);
                    return static_cast<int>(kChest);
                  });
    }
    // Collar joints: the sternoclavicular joints, beside the suprasternal notch.
    for (int side : {1, -1}) {
      centre[side > 0 ? kLCollar : kRCollar] = {side * 0.018 * H_, y_front - 0.008 * H_, nz + nb_b * 0.6};
      centre[side > 0 ? kLShoulder : kRShoulder] = {side * d_.shoulder_x, d_.shoulder_height, arm_z0()};
    }
  }

  // --- Arms --------------------------------------------------------------------
  /// Ring about centre c rising along d, superellipse half-axes rx (lateral
  /// side x, medial side xm), rz front / rzb back, plus a displacement callback.
  std::vector<dvec3> limb_ring(const dvec3& c, const dvec3& rise, int n, double rx_lat, double rx_med,
                               double rz_f, double rz_b, double e, int side,
                               const std::function<dvec3(const dvec3&, double, double)>& bump = nullptr) const {
    const Frame f = frame_rising(rise);
    std::vector<dvec3> pts;
    for (int i = 0; i < n; ++i) {
      const double phi = kTwoPi * i / n;
      const double cu = std::cos(phi), sw = std::sin(phi);
      // Lateral is +u for the left side, -u for the right.
      const bool lateral = (cu * side) >= 0;
      const double ax = lateral ? rx_lat : rx_med;
      const double az = sw >= 0 ? rz_f : rz_b;
      dvec3 p = c + f.u * (ax * spow(cu, 2.0 / e)) + f.w * (az * spow(sw, 2.0 / e));
      if (bump) p = bump(p, cu * side, sw);
      pts.push_back(p);
    }
    return pts;
  }

  void build_arm(int side) {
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
      rings.push_back(b.ring(limb_ring(c, top - elbow, na, r * 0.92, r * 0.9, r * 1.08, r * 1.08, 2.2, side, bump)));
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
      frings.push_back(b.ring(limb_ring(c, elbow - wrist, na, r * (1 - fl), r * (1 - fl), r * (1 + fl), r * (1 + fl), 2.2, side)));
    }
    for (std::size_t k = 0; k + 1 < frings.size(); ++k) b.band(frings[k + 1], frings[k], fa);

    build_hand(side, frings.back(), wrist, wr * (1 - flat(1.0)), wr * (1 + flat(1.0)));
    sleeve_y = long_sleeves ? d_.wrist_height + 0.01 * H_ : mix(y0, d_.elbow_height, 0.45);
  }

  void build_hand(int side, const Ring& wrist_ring, const dvec3& wrist, double wtx, double wtz) {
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
      std::vector<dvec3> pts = limb_ring(at(s, 0.02 * hb * t, zc), up, nh, tx, tx * (1 + 0.25 * t), 0.5 * (tzf + tzb),
                                         0.5 * (tzf + tzb), 2.4, side);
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

    // Thumb: down and a little forward and towards the palm, rounded tip.
    {
      const dvec3 base = at(s_web + 0.03 * L, 0.1 * hb, tz_palm + 1.38 * r_thumb);
      const dvec3 tip = at(0.64 * L, 0.13 * hb, tz_palm + 1.2 * r_thumb);
      std::vector<Ring> tr;
      const int nl = n_.thumb_levels;
      for (int k = 0; k < nl; ++k) {
        const double t = static_cast<double>(k) / nl;
        const double r = r_thumb * mix(1.12, 0.85, std::sqrt(t));
        tr.push_back(b.ring(limb_ring(mix(base, tip, t), base - tip, n_.thumb_around, r * 0.95, r * 0.95, r, r, 2.0, side)));
      }
      // Rounded end: two shrinking rings and the pole.
      const dvec3 dir = glm::normalize(tip - base);
      const double re = r_thumb * 0.85;
      for (double ang : {0.45, 0.9}) {
        const double rr = re * std::cos(ang * kPi / 2 * 1.0);
        tr.push_back(b.ring(limb_ring(tip + dir * (re * std::sin(ang * kPi / 2)), base - tip, n_.thumb_around, rr, rr, rr, rr, 2.0, side)));
      }
      const std::uint32_t pole = b.add(tip + dir * re);
      b.align(thumb_loop, dvec3(1, 0, 0), dvec3(0, 1, 0));
      b.band(tr.front(), thumb_loop, hd);
      for (std::size_t k = 0; k + 1 < tr.size(); ++k) b.band(tr[k + 1], tr[k], hd);
      b.cap_below(pole, tr.back(), hd);
    }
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
        pr.push_back(b.ring(limb_ring(at(s, curl, zc), up, nh, tx, tx, tz, tz, 2.6, side, grooves)));
      }
      const dvec3 c_end = at(s1, 0.06 * hb, 0.06 * hb);
      const double rtx = tx_palm * 0.72, rtz = tz_palm * 0.9 * 0.75;
      const double cap_len = L - s1;
      for (double ang : {0.4, 0.75}) {
        const double k = std::cos(ang * kPi / 2);
        pr.push_back(b.ring(limb_ring(c_end + down * (cap_len * std::sin(ang * kPi / 2)), up, nh, rtx * k, rtx * k,
                                      rtz * k, rtz * k, 2.4, side)));
      }
      const std::uint32_t pole = b.add(c_end + down * cap_len);
      b.align(palm_loop, dvec3(1, 0, 0), dvec3(0, 1, 0));
      b.band(pr.front(), palm_loop, hd);
      for (std::size_t k = 0; k + 1 < pr.size(); ++k) b.band(pr[k + 1], pr[k], hd);
      b.cap_below(pole, pr.back(), hd);
    }
  }

  // --- Legs ----------------------------------------------------------------
  void build_leg(int side) {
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
        q.x -= side * 0.004 * H_ * gauss((t - 0.82) * (t - 0.82) / 0.006) * std::max(0.0, -lat) * std::max(0.0, fwd + 0.3);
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
      const double ax_med = std::min(ax, std::abs(c.x) - 0.004 * H_ - 0.004 * H_ * gauss((t - 0.82) * (t - 0.82) / 0.006));
      std::vector<dvec3> pts = limb_ring(c, tc - knee, nl, ax, ax_med, azf * 0.95, azb * 1.05, 2.2, side, bump);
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
      srings.push_back(b.ring(limb_ring(c, knee - ac, nl, r * 0.97, r * 0.95, r * 0.95, r * 1.0, 2.1, side, bump)));
    }
    for (std::size_t k = 0; k + 1 < srings.size(); ++k) b.band(srings[k + 1], srings[k], sn);

    build_foot(side, srings.back(), ac, anr);
  }

  void build_foot(int side, const Ring& ankle_ring, const dvec3& ac, double anr) {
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
      const dvec3 c(ac.x + side * toe_out * (z - z0), 0.5 * hh + (z > z_ball ? 0.003 * H_ * smoothstep(z_ball, z_tip, z) : 0.0), z);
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
    const std::uint32_t pole = b.add(dvec3(ac.x + side * toe_out * (z_tip - z0), std::max(0.3 * 0.018 * H_, last.y * 0.9), z_tip));
    b.cap_below(pole, rings.back(), ft);
  }

  // --- Neck and head ------------------------------------------------------
  void build_neck_and_head() {
    const int ns = n_.shoulder;
    const double hh = d_.head_height;
    head_scale = hh / (0.130 * 1.75);
    const double s = head_scale;
    // Head frame: centre half a head below the vertex (at eye level, [DC]),
    // axis tilted forwards so that the opening at the bottom points down and
    // back, to the neck.
    const double beta = 16.0 * kPi / 180.0;
    const dvec3 axis(0, std::cos(beta), std::sin(beta));
    const double zc = neck_base_centre_.z + 0.022 * H_;
    const dvec3 C(0, H_ - 0.5 * hh, zc);
    head_centre = C;
    head_axis = axis;
    const Frame f{dvec3(1, 0, 0), glm::cross(dvec3(1, 0, 0), axis), axis};
    const double theta_max = 141.0 * kPi / 180.0;
    const double rx = 0.5 * d_.head_breadth, ry_top = 0.5 * hh - hair_thickness() * s, ry_bot = 0.5 * hh;
    const double rz_f = 0.5 * d_.head_length * 0.93, rz_b = 0.5 * d_.head_length * 1.07;
    auto dir_of = [&](double theta, double phi) {
      return f.d * std::cos(theta) + (f.u * std::cos(phi) + f.w * std::sin(phi)) * std::sin(theta);
    };
    auto surface = [&, s](const dvec3& dir) {
      // Base: ellipsoid with separate top/bottom and front/back half-axes.
      // The lower front (face below the eyes) is squarer than an ellipsoid.
      const double ry = dir.y >= 0 ? ry_top : ry_bot, rz = dir.z >= 0 ? rz_f : rz_b;
      const double e = 2.0 + 0.9 * smoothstep(0.0, 0.5, dir.z) * smoothstep(0.0, 0.5, -dir.y);
      const double yz = std::pow(std::pow(std::abs(dir.y) / ry, e) + std::pow(std::abs(dir.z) / rz, e), 2.0 / e);
      double r = 1.0 / std::sqrt(yz + (dir.x / rx) * (dir.x / rx));
      const dvec3 p0 = dir * r;
      // Features, as radial offsets (metres for the 1.75 m man, scaled by s).
      const double X = p0.x / s, Y = p0.y / s, Z = p0.z / s;
      double dr = 0;
      const double front = smoothstep(0.03, 0.08, Z);
      auto g2 = [](double dx, double sx, double dy, double sy) { return gauss(dx * dx / (sx * sx) + dy * dy / (sy * sy)); };
      // Nose: a ridge from the root (eye level) down to a rounded tip 0.04 below
      // it, with the nostril wings either side.
      {
        const double ridge = 0.0075 * smoothstep(0.012, -0.004, Y) * smoothstep(-0.05, -0.036, Y);
        const double tip = 0.0115 * gauss((Y + 0.039) * (Y + 0.039) / (0.0105 * 0.0105));
        dr += front * (ridge * gauss(X * X / (0.0075 * 0.0075)) + tip * gauss(X * X / (0.0115 * 0.0115)));
        dr += front * 0.004 * (g2(X - 0.015, 0.006, Y + 0.041, 0.006) + g2(X + 0.015, 0.006, Y + 0.041, 0.006));
      }
      // Eye sockets, eyeballs, brow ridge, cheekbones.
      for (double sx : {-1.0, 1.0}) {
        dr -= front * 0.007 * g2(X - sx * 0.032, 0.016, Y - 0.002, 0.012);
        dr += front * 0.004 * g2(X - sx * 0.032, 0.011, Y, 0.006);
        dr += front * 0.004 * g2(X - sx * 0.03, 0.022, Y - 0.02, 0.006);
        dr += front * 0.005 * g2(X - sx * 0.048, 0.014, Y + 0.03, 0.014);
      }
      // Lips, mouth line and chin.
      dr += front * 0.005 * g2(X, 0.02, Y + 0.061, 0.005);
      dr += front * 0.0045 * g2(X, 0.018, Y + 0.074, 0.005);
      dr -= front * 0.002 * g2(X, 0.022, Y + 0.067, 0.0018);
      dr += front * 0.007 * g2(X, 0.02, Y + 0.1, 0.012);
      // Ears: on the sides, centred a little behind the head centre.
      for (double sx : {-1.0, 1.0}) {
        const double side_w = smoothstep(0.5, 0.8, sx * X / (rx / s));
        dr += side_w * 0.024 * g2(Y + 0.01, 0.03, Z + 0.014, 0.013);
      }
      // Hair volume.
      dr += hair_weight(dvec3(X, Y, Z)) * hair_thickness();
      if (a_.long_hair) dr += 0.03 * g2(X, 0.035, Y - 0.04, 0.03) * smoothstep(-0.03, -0.09, Z);  // bun
      // Jaw: the lower face narrows towards the chin; the back of the lower
      // head blends into the neck.
      r += dr * s;
      dvec3 p = dir * r;
      const double below = std::max(0.0, -p.y / ry_bot);
      p.x *= 1.0 - 0.3 * smoothstep(0.1, 1.0, below) * smoothstep(-0.5, 0.5, dir.z);
      // The lower face comes forwards (mouth and chin over the neck): a shear
      // that grows below the nose, for the front half only.
      const double yy = -p.y / s - 0.03;
      if (yy > 0) p.z += s * 0.3 * yy * smoothstep(0.0, 0.06, p.z / s);
      return p;
    };
    auto head_point = [&](double theta, double phi) { return C + surface(dir_of(theta, phi)); };

    // Head rim (Neck/Head seam) at theta_max, one vertex per neck column.
    std::vector<dvec3> rim;
    for (int i = 0; i < ns; ++i) {
      const dvec3 p = b.pos[neck_base_[static_cast<std::size_t>(i)]] - C;
      const double phi = std::atan2(glm::dot(p, f.w), glm::dot(p, f.u));
      rim.push_back(head_point(theta_max, phi));
    }
    // Shrink the rim about its centre (horizontally) to the neck's girth just
    // under the skull ([AN] neck circumference); the head's lowest band then
    // forms the underside of the jaw and the base of the occiput.
    const dvec3 rim_c = [&] {
      dvec3 c(0);
      for (const dvec3& p : rim) c += p;
      return c / static_cast<double>(rim.size());
    }();
    {
      double len = 0;
      for (std::size_t i = 0; i < rim.size(); ++i) len += glm::length(rim[(i + 1) % rim.size()] - rim[i]);
      const double k = std::min(1.0, 1.0 * d_.neck_circumference / len);
      for (dvec3& p : rim) p = dvec3(rim_c.x + (p.x - rim_c.x) * k, p.y, rim_c.z + (p.z - rim_c.z) * k);
    }
    // Neck rings between the base and the rim, narrowest at mid-neck ([AN]
    // neck circumference 0.398 m below the larynx vs 0.435 m at the base).
    std::vector<Ring> rings{neck_base_};
    const int nl = n_.neck_levels;
    for (int k = 1; k <= nl; ++k) {
      const double t = static_cast<double>(k) / (nl + 1);
      std::vector<dvec3> pts;
      const dvec3 cb = neck_base_centre_, ct = rim_c;
      const dvec3 cc = mix(cb, ct, t);
      const double pinch = 1.0 - 0.06 * std::sin(kPi * t);
      for (int i = 0; i < ns; ++i) {
        const dvec3 pb = b.pos[neck_base_[static_cast<std::size_t>(i)]], pt = rim[static_cast<std::size_t>(i)];
        dvec3 p = mix(pb - cb, pt - ct, t) * pinch + cc;
        if (a_.long_hair) {
          // Long hair falls over the back of the neck to the shoulders.
          dvec3 radial(p.x - cc.x, 0, p.z - cc.z);
          const double l = glm::length(radial);
          const double backw = smoothstep(0.2, 0.8, -(p.z - cc.z) / std::max(1e-9, l));
          if (l > 1e-9) p += radial / l * (0.014 * H_ * backw * std::sqrt(std::sin(kPi * t)));
        }
        pts.push_back(p);
      }
      rings.push_back(b.ring(pts));
    }
    Ring rim_ring = b.ring(rim);
    rings.push_back(rim_ring);
    for (std::size_t k = 0; k + 1 < rings.size(); ++k) b.band(rings[k], rings[k + 1], kNeck);
    centre[kNeck] = {0, d_.neck_base_height, neck_base_centre_.z - 0.004 * H_};
    centre[kHead] = {0, d_.skull_base_height, rim_c.z - 0.004 * H_};

    // Head rings: dense over the face (front, brow to chin).
    const int na = n_.head_around, nr = n_.head_rings;
    const double theta_face = 95.0 * kPi / 180.0;
    std::vector<double> thetas = warp_samples(0.0, theta_max - 0.035, nr + 1, true, [&](double th) {
      const double d = (th - theta_face) / (35.0 * kPi / 180.0);
      return 1.0 + 1.6 * gauss(d * d);
    });
    std::vector<double> phis = warp_samples(0.0, kTwoPi, na, false, [&](double ph) {
      double d = ph - 0.5 * kPi;
      d = std::remainder(d, kTwoPi) / (45.0 * kPi / 180.0);
      return 1.0 + 2.2 * gauss(d * d);
    });
    std::vector<Ring> hr;
    for (std::size_t j = thetas.size() - 1; j >= 1; --j) {
      std::vector<dvec3> pts;
      for (double ph : phis) pts.push_back(head_point(thetas[j], ph));
      hr.push_back(b.ring(pts));
    }
    b.band(rim_ring, hr.front(), kHead);
    for (std::size_t k = 0; k + 1 < hr.size(); ++k) b.band(hr[k], hr[k + 1], kHead);
    const std::uint32_t pole = b.add(head_point(0.0, 0.0));
    b.cap_above(hr.back(), pole, kHead);
  }

 public:
  double hair_thickness() const { return a_.long_hair ? 0.008 : 0.004; }
  /// Head-local coordinates (metres of the 1.75 m man): 1 on the hairy scalp,
  /// 0 on the skin, a smooth 3 mm transition at the hairline.
  double hair_weight(const dvec3& q) const {
    const double az = std::atan2(std::abs(q.x), q.z);  // 0 front, pi back
    const double deg = az * 180.0 / kPi;
    const Profile line = a_.long_hair ? Profile{{0, 0.052}, {45, 0.04}, {75, 0.012}, {100, -0.02}, {125, -0.2}}
                                      : Profile{{0, 0.05}, {45, 0.038}, {75, 0.02}, {100, 0.0}, {130, -0.06}};
    double w = smoothstep(line(deg) - 0.0015, line(deg) + 0.0015, q.y);
    // Keep the ears skin.
    const double ey = (q.y + 0.012) / 0.032, ez = (q.z + 0.014) / 0.017;
    if (std::abs(q.x) > 0.055) w *= smoothstep(0.8, 1.1, ey * ey + ez * ez);
    return w;
  }
  bool hair_region(const dvec3& q) const { return hair_weight(q) > 0.5; }
};

// ---------------------------------------------------------------------------
// Colours of each triangle.
enum Paint : int { kSkin, kLips, kHair, kEyeWhite, kIris, kShirt, kTrousers, kBelt, kShoes, kSole, kEar, kPaintCount };

glm::vec3 paint_colour(const bodygen_detail::Palette& p, int paint) {
  switch (paint) {
    case kSkin: return p.skin;
    case kLips: return p.lips;
    case kHair: return p.hair;
    case kEyeWhite: return p.eye_white;
    case kIris: return p.iris;
    case kShirt: return p.shirt;
    case kTrousers: return p.trousers;
    case kBelt: return p.belt;
    case kShoes: return p.shoes;
    case kSole: return p.sole;
    default: return p.skin * 0.93f + (p.lips - p.skin) * 0.25f;  // ears, a little redder and darker
  }
}

int paint_of(const BodyBuilder& bb, const Anthro& a, int seg, const dvec3& c) {
  const double H = a.H;
  const BodyDimensions& d = a.d;
  switch (seg) {
    case kHip:
      return c.y > d.waistband_height - 0.012 * H ? kBelt : kTrousers;
    case kAbdomen:
    case kChest:
      return kShirt;
    case kLCollar:
    case kRCollar:
      return kShirt;
    case kLShoulder:
    case kRShoulder:
    case kLForearm:
    case kRForearm:
      return c.y > bb.sleeve_y ? kShirt : kSkin;
    case kLHand:
    case kRHand:
      return kSkin;
    case kNeck: {
      if (a.long_hair && c.z < bb.head_centre.z - 0.035 * bb.head_scale && c.y > d.neck_base_height) return kHair;
      return kSkin;
    }
    case kHead: {
      const dvec3 q = (c - bb.head_centre) / bb.head_scale;
      const double front = q.z;
      if (front > 0.05) {
        for (double sx : {-1.0, 1.0}) {
          const double ex = (q.x - sx * 0.032) / 0.0125, ey = (q.y - 0.0015) / 0.0062;
          if (ex * ex + ey * ey < 1.0) {
            const double ix = q.x - sx * 0.032, iy = q.y - 0.0015;
            return ix * ix + iy * iy < 0.0056 * 0.0056 ? kIris : kEyeWhite;
          }
          const double bx = (q.x - sx * 0.031) / 0.021, by = (q.y - 0.0155 - 0.004 * (1 - bx * bx)) / 0.0032;
          if (bx * bx + by * by < 1.0) return kHair;  // eyebrows
        }
        const double ly = (q.y + 0.067) / 0.0095, lx = q.x / 0.022;
        if (lx * lx + ly * ly < 1.0) return kLips;
      }
      if (bb.hair_region(q)) return kHair;
      const double ey = (q.y + 0.01) / 0.03, ez = (q.z + 0.014) / 0.0135;
      if (std::abs(q.x) > 0.062 && ey * ey + ez * ez < 1.0) return kEar;
      return kSkin;
    }
    case kLThigh:
    case kRThigh:
    case kLShin:
    case kRShin:
      return kTrousers;
    default:  // feet
      return c.y < 0.006 * H ? kSole : kShoes;
  }
}

}  // namespace

const std::vector<std::string>& body_joint_names() {
  static const std::vector<std::string> names(kSegNames.begin(), kSegNames.end());
  return names;
}

BodyDimensions body_dimensions(const BodyParams& params) {
  BodyBuilder bb(bodygen_detail::make_anthro(params));
  bb.prepare();
  return bb.dims();
}

BodyModel generate_body(const BodyParams& params) {
  const Anthro a = bodygen_detail::make_anthro(params);
  BodyBuilder bb(a);
  {
    // Sleeve length follows the seed (independent of the shape stream).
    bodygen_detail::Rng r(params.seed ^ 0xA5A5A5A5DEADBEEFull);
    bb.long_sleeves = r.uniform() < 0.5;
  }
  bb.build();
  const Builder& b = bb.b;

  // Smooth normals on the welded surface (the pool is welded by construction).
  std::vector<dvec3> vn(b.pos.size(), dvec3(0));
  for (const auto& t : b.tris) {
    const dvec3 n = glm::cross(b.pos[t[1]] - b.pos[t[0]], b.pos[t[2]] - b.pos[t[0]]);  // area-weighted
    for (std::uint32_t v : t) vn[v] += n;
  }
  for (dvec3& n : vn) {
    const double l = glm::length(n);
    n = l > 0 ? n / l : dvec3(0, 1, 0);
  }

  BodyModel model;
  model.name = params.name.empty() ? (params.sex == Sex::female ? "woman" : "man") : params.name;
  model.meshes.resize(kSegCount);
  model.joints.resize(kSegCount);
  for (int s = 0; s < kSegCount; ++s) {
    Mesh& m = model.meshes[static_cast<std::size_t>(s)];
    m.name = kSegNames[static_cast<std::size_t>(s)];
    JointDef& j = model.joints[static_cast<std::size_t>(s)];
    j.name = m.name;
    j.parent = kSegParent[static_cast<std::size_t>(s)];
    j.mesh = s;
    const dvec3& c = bb.centre[static_cast<std::size_t>(s)];
    j.centre = glm::vec3(static_cast<float>(c.x), static_cast<float>(c.y), static_cast<float>(c.z));
    bodygen_detail::joint_limits(j.name, j.min, j.max);
  }
  // Cut the pool into segment meshes: vertices in first-use order.
  std::vector<std::vector<std::int64_t>> remap(kSegCount, std::vector<std::int64_t>(b.pos.size(), -1));
  std::vector<std::array<int, kPaintCount>> palette_index(kSegCount);
  for (auto& pi : palette_index) pi.fill(-1);
  for (std::size_t t = 0; t < b.tris.size(); ++t) {
    const int s = b.tri_seg[t];
    Mesh& m = model.meshes[static_cast<std::size_t>(s)];
    std::array<std::uint32_t, 3> tri{};
    for (int k = 0; k < 3; ++k) {
      const std::uint32_t v = b.tris[t][static_cast<std::size_t>(k)];
      std::int64_t& r = remap[static_cast<std::size_t>(s)][v];
      if (r < 0) {
        r = static_cast<std::int64_t>(m.positions.size());
        const dvec3& p = b.pos[v];
        const dvec3& n = vn[v];
        m.positions.emplace_back(static_cast<float>(p.x), static_cast<float>(p.y), static_cast<float>(p.z));
        m.normals.emplace_back(static_cast<float>(n.x), static_cast<float>(n.y), static_cast<float>(n.z));
      }
      tri[static_cast<std::size_t>(k)] = static_cast<std::uint32_t>(r);
    }
    m.triangles.push_back(tri);
    const dvec3 cen = (b.pos[b.tris[t][0]] + b.pos[b.tris[t][1]] + b.pos[b.tris[t][2]]) / 3.0;
    const int paint = paint_of(bb, a, s, cen);
    int& pi = palette_index[static_cast<std::size_t>(s)][static_cast<std::size_t>(paint)];
    if (pi < 0) {
      pi = static_cast<int>(m.colors.size());
      m.colors.push_back(paint_colour(a.colours, paint));
    }
    m.face_colors.push_back(static_cast<std::uint32_t>(pi));
  }
  for (Mesh& m : model.meshes) {
    // Material: the mesh's first colour, matte skin-like shading.
    if (!m.colors.empty()) m.material.diffuse = m.colors.front();
    m.material.specular = glm::vec3(0.05f);
    m.material.shininess = 0.1f;
  }
  return model;
}

}  // namespace simhuman::io
