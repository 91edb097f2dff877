// A small toolkit for building closed, welded triangle surfaces out of rings of
// vertices, as the body generator (io/bodygen.cpp) does; usable for any swept or
// lofted shape.
//
// A MeshBuilder holds ONE vertex pool and a list of triangles, each tagged with an
// integer part id (a body segment, say), so that neighbouring parts share the very
// same seam vertices; cutting the pool into one mesh per part is the caller's job.
// The surface is made of
//  * rings: closed loops of vertex indices (Ring), all in the same angular sense
//    about the direction in which the sweep "rises" (angle from u towards w, with
//    the rise direction d = w × u, see Frame), so that band() between two rings of
//    any vertex counts (a zipper over normalised angle or arc length) always faces
//    outwards;
//  * caps: a fan from a ring to a pole vertex (cap_above, cap_below);
//  * splits: a ring cut in two by a "bridge" chain of vertices across it; each half
//    plus the bridge is again a ring (split). Each bridge edge is used once by each
//    half, so a closed surface stays a closed 2-manifold.
// Ring shapes come from superellipse sections (superellipse, section_ring) whose
// radii may follow a monotone profile along the sweep (Profile). Everything is
// double precision and deterministic (no unordered containers, no randomness).
#pragma once
#include <array>
#include <cmath>
#include <cstddef>
#include <cstdint>
#include <functional>
#include <initializer_list>
#include <map>
#include <utility>
#include <vector>

#include <glm/vec2.hpp>
#include <glm/vec3.hpp>

namespace simhuman::io::meshkit {

using dvec2 = glm::dvec2;
using dvec3 = glm::dvec3;

inline constexpr double kPi = 3.14159265358979323846;
inline constexpr double kTwoPi = 2.0 * kPi;

// ---- Small maths ----------------------------------------------------------------

/// Hermite smoothstep: 0 below e0, 1 above e1, 3t² − 2t³ between.
double smoothstep(double e0, double e1, double x);
inline double mix(double a, double b, double t) { return a + (b - a) * t; }
inline dvec3 mix(const dvec3& a, const dvec3& b, double t) { return a + (b - a) * t; }
/// exp(−d2): a Gaussian bump of a squared (scaled) distance.
inline double gauss(double d2) { return std::exp(-d2); }
/// Signed power: sign(v) |v|^e.
inline double spow(double v, double e) { return v < 0 ? -std::pow(-v, e) : std::pow(v, e); }
/// The mirror image of p in the plane x = 0.
inline dvec3 mirror_x(const dvec3& p) { return {-p.x, p.y, p.z}; }

/// Monotone piecewise-cubic interpolation (Fritsch & Carlson 1980) through knots
/// (x ascending); constant beyond the first and last knot.
class Profile {
 public:
  Profile(std::initializer_list<std::pair<double, double>> knots);
  double operator()(double x) const;

 private:
  std::vector<std::pair<double, double>> k_;
  std::vector<double> m_;
};

/// Point of a superellipse with half-axes (a, b+) / (a, b−) for the positive /
/// negative second coordinate, exponent e (2 = ellipse), at angle phi.
dvec2 superellipse(double phi, double a, double b_pos, double b_neg, double e);
/// Perimeter of that superellipse (numerically, 256 chords).
double superellipse_perimeter(double a, double b_pos, double b_neg, double e);
/// Scale s in [0.3, 3] of the second half-axes so that the superellipse
/// (a, b_pos·s, b_neg·s, e) has perimeter c (bisection).
double depth_for_perimeter(double a, double b_pos, double b_neg, double e, double c);
/// n samples of x in [x0, x1] with density proportional to rho(x) (inverse CDF);
/// the last is x1 when include_end, else the samples stop one step short of it.
std::vector<double> warp_samples(double x0, double x1, int n, bool include_end,
                                 const std::function<double(double)>& rho);

/// Make points sampled at angles 2πi/n about a vertical axis through x = 0 (index 0
/// on +x, n a multiple of 4) exactly mirror-symmetric: the points with x < 0 are
/// replaced by the mirror images of their partners, those on the plane get x = 0.
void symmetrise_ring(std::vector<dvec3>& pts);

// ---- Ring frames and sections --------------------------------------------------------

/// Frame of a ring whose sweep rises along d: u ⟂ d (towards +x where possible),
/// w = u × d, so that the angle u → w is the standard sense.
struct Frame {
  dvec3 u, w, d;
};
Frame frame_rising(const dvec3& rise);

/// Displacement of a section point: (point, lateral cosine, forward sine) -> point.
using SectionBump = std::function<dvec3(const dvec3&, double, double)>;

/// A section's half-axes: along u, rx_lat on the lateral side and rx_med on the
/// medial side; along w, rz_f in front (+w) and rz_b behind.
struct SectionRadii {
  double rx_lat, rx_med, rz_f, rz_b;
};

/// n points of a superellipse section about centre c, rising along `rise`
/// (frame_rising), at angles 2πi/n from u, with half-axes r, where lateral is +u
/// for side > 0 and −u for side < 0. bump (optional) is called with the point,
/// cos(phi)·side and sin(phi).
std::vector<dvec3> section_ring(const dvec3& c, const dvec3& rise, int n, const SectionRadii& r, double e, int side,
                                const SectionBump& bump = nullptr);

// ---- The surface builder ----------------------------------------------------------------

/// Indices into MeshBuilder::pos forming a closed loop.
using Ring = std::vector<std::uint32_t>;

struct MeshBuilder {
  std::vector<dvec3> pos;
  std::vector<std::array<std::uint32_t, 3>> tris;
  std::vector<int> tri_seg;  ///< part id of each triangle

  std::uint32_t add(const dvec3& p);
  /// Adds the points as new vertices, in order.
  Ring ring(const std::vector<dvec3>& pts);
  void tri(std::uint32_t a, std::uint32_t b, std::uint32_t c, int seg);

  /// Normalised cumulative arc length of each vertex of a closed ring.
  std::vector<double> params(const Ring& r) const;
  /// Zipper between a lower and an upper ring (both in the standard angular sense,
  /// index 0 at corresponding places), by angle about their common axis where both
  /// are star-shaped about it, else by arc length.
  void band(const Ring& lo, const Ring& up, int seg);
  /// As above; seg_at(t) picks the part by the position t (0..1) along the lower ring.
  void band(const Ring& lo, const Ring& up, const std::function<int(double)>& seg_at);
  /// Newell normal of a ring (along its rise direction for a standard ring).
  dvec3 ring_normal(const Ring& r) const;
  /// Angle about the common axis of two rings, in turns from the lower ring's first
  /// vertex, for both rings; false when a ring is not star-shaped about the axis.
  bool angular_params(const Ring& lo, const Ring& up, std::vector<double>& pa, std::vector<double>& pb) const;
  /// Band between two rings with equal counts, quad by quad; seg_of(column). The
  /// quads' diagonals mirror across x = 0, so a symmetric grid gives a symmetric mesh.
  void grid_band(const Ring& lo, const Ring& up, const std::function<int(std::size_t)>& seg_of);
  /// Close a ring with a pole above it (the pole lies in the rise direction).
  void cap_above(const Ring& lo, std::uint32_t pole, int seg);
  /// Close a ring with a pole below it.
  void cap_below(std::uint32_t pole, const Ring& up, int seg);
  /// Cut ring r by a bridge of interior vertices running from r[ia] to r[ib].
  /// Returns the two halves, each in the ring's angular sense: first the half
  /// holding r[ia..ib] (forward), then the one holding r[ib..ia].
  std::pair<Ring, Ring> split(const Ring& r, std::size_t ia, std::size_t ib, const Ring& bridge) const;
  /// Rotate a ring so that it starts at the vertex whose direction from the ring's
  /// centroid, within the plane ⟂ d, is closest to dir.
  void align(Ring& r, const dvec3& dir, const dvec3& d) const;
  dvec3 centroid(const Ring& r) const;
  /// Index within r of the vertex nearest to p.
  std::size_t nearest(const Ring& r, const dvec3& p) const;

  /// Append the mirror image (x → −x) of the vertices from v0 and the triangles
  /// from t0 (winding reversed, parts renamed by part_map). Triangle corners that
  /// are older vertices (the seam the part hangs from) map to the older vertex at
  /// the mirrored position, which must exist (std::logic_error otherwise).
  void mirror_appended(std::size_t v0, std::size_t t0, const std::map<int, int>& part_map);

  /// Smooth vertex normals: the area-weighted sum of the normals of the triangles
  /// using each vertex, normalised ((0, 1, 0) for an unused vertex).
  std::vector<dvec3> vertex_normals() const;
};

}  // namespace simhuman::io::meshkit
