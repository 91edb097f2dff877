// Tests for io/mesh_toolkit.hpp: the shape maths (profiles, superellipses, warped
// sampling, symmetric rings, frames, sections) and the surface builder (bands,
// caps, splits, mirroring, normals), checked on closed test solids: every edge is
// used once in each direction, the Euler characteristic is 2 and the surface faces
// outwards.
#include "io/mesh_toolkit.hpp"

#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <map>
#include <set>
#include <stdexcept>
#include <tuple>
#include <utility>
#include <vector>

#include <glm/geometric.hpp>

using namespace simhuman::io::meshkit;

namespace {

/// n points of a circle of radius r at height y, in the standard sense for a sweep
/// rising along +y (frame_rising((0, 1, 0)): from +x towards +z).
std::vector<dvec3> circle(double y, double r, int n) {
  return section_ring(dvec3(0, y, 0), dvec3(0, 1, 0), n, {r, r, r, r}, 2.0, 1);
}

/// True when every directed edge appears once and its reverse once (a closed,
/// consistently oriented 2-manifold), and the Euler characteristic is 2.
::testing::AssertionResult closed_sphere(const MeshBuilder& b) {
  std::map<std::pair<std::uint32_t, std::uint32_t>, int> edges;
  std::set<std::uint32_t> used;
  for (const auto& t : b.tris)
    for (int k = 0; k < 3; ++k) {
      ++edges[{t[static_cast<std::size_t>(k)], t[static_cast<std::size_t>((k + 1) % 3)]}];
      used.insert(t[static_cast<std::size_t>(k)]);
    }
  for (const auto& [e, n] : edges) {
    if (n != 1)
      return ::testing::AssertionFailure() << "edge " << e.first << "-" << e.second << " used " << n << " times";
    if (!edges.count({e.second, e.first}))
      return ::testing::AssertionFailure() << "edge " << e.first << "-" << e.second << " has no twin";
  }
  const long chi = static_cast<long>(used.size()) - static_cast<long>(edges.size() / 2) +
                   static_cast<long>(b.tris.size());
  if (chi != 2) return ::testing::AssertionFailure() << "Euler characteristic " << chi;
  return ::testing::AssertionSuccess();
}

/// Signed volume (positive when the triangles face outwards).
double volume(const MeshBuilder& b) {
  double v = 0;
  for (const auto& t : b.tris) v += glm::dot(b.pos[t[0]], glm::cross(b.pos[t[1]], b.pos[t[2]])) / 6.0;
  return v;
}

}  // namespace

TEST(MeshToolkit, SmallMaths) {
  EXPECT_EQ(smoothstep(1, 2, 0.5), 0.0);
  EXPECT_EQ(smoothstep(1, 2, 3.0), 1.0);
  EXPECT_DOUBLE_EQ(smoothstep(1, 2, 1.5), 0.5);
  EXPECT_DOUBLE_EQ(mix(2.0, 4.0, 0.25), 2.5);
  EXPECT_EQ(mix(dvec3(0), dvec3(2, 4, 6), 0.5), dvec3(1, 2, 3));
  EXPECT_DOUBLE_EQ(spow(-8.0, 1.0 / 3.0), -2.0);
  EXPECT_DOUBLE_EQ(gauss(0.0), 1.0);
  EXPECT_EQ(mirror_x(dvec3(1, 2, 3)), dvec3(-1, 2, 3));
}

TEST(MeshToolkit, ProfileIsMonotoneThroughItsKnots) {
  const Profile p{{0.0, 1.0}, {1.0, 3.0}, {2.0, 3.5}, {3.0, 0.5}};
  EXPECT_DOUBLE_EQ(p(-1.0), 1.0);
  EXPECT_DOUBLE_EQ(p(5.0), 0.5);
  for (double x : {0.0, 1.0, 2.0, 3.0}) EXPECT_NEAR(p(x), (x == 0 ? 1.0 : x == 1 ? 3.0 : x == 2 ? 3.5 : 0.5), 1e-12);
  double prev = p(0.0);
  for (int i = 1; i <= 200; ++i) {  // rising to x = 2, falling after: no overshoot
    const double x = 3.0 * i / 200, v = p(x);
    if (x <= 2.0)
      EXPECT_GE(v, prev - 1e-12) << x;
    else
      EXPECT_LE(v, prev + 1e-12) << x;
    EXPECT_LE(v, 3.5 + 1e-12);
    prev = v;
  }
}

TEST(MeshToolkit, SuperellipsePerimeterAndDepthFit) {
  EXPECT_NEAR(superellipse_perimeter(1, 1, 1, 2), 2 * kPi, 1e-3);  // a circle
  // Towards the enclosing square (perimeter 8) as the exponent grows.
  EXPECT_LT(superellipse_perimeter(1, 1, 1, 2), superellipse_perimeter(1, 1, 1, 4));
  EXPECT_LT(superellipse_perimeter(1, 1, 1, 4), superellipse_perimeter(1, 1, 1, 8));
  EXPECT_LT(superellipse_perimeter(1, 1, 1, 8), 8.0);
  const dvec2 p = superellipse(kPi / 2, 2, 3, 5, 2), q = superellipse(-kPi / 2, 2, 3, 5, 2);
  EXPECT_NEAR(p.y, 3, 1e-12);  // b+ above, b- below
  EXPECT_NEAR(q.y, -5, 1e-12);
  const double s = depth_for_perimeter(1, 0.5, 0.5, 2.5, 5.0);
  EXPECT_NEAR(superellipse_perimeter(1, 0.5 * s, 0.5 * s, 2.5), 5.0, 1e-6);
}

TEST(MeshToolkit, WarpSamplesFollowTheDensity) {
  const auto u = warp_samples(0, 1, 5, true, [](double) { return 1.0; });
  ASSERT_EQ(u.size(), 5u);
  for (int k = 0; k < 5; ++k) EXPECT_NEAR(u[static_cast<std::size_t>(k)], k / 4.0, 1e-9);
  const auto open = warp_samples(0, 1, 4, false, [](double) { return 1.0; });
  EXPECT_NEAR(open.back(), 0.75, 1e-9);
  // Denser where rho is larger: more samples in the first half.
  const auto w = warp_samples(0, 1, 21, true, [](double x) { return x < 0.5 ? 3.0 : 1.0; });
  EXPECT_GT(std::count_if(w.begin(), w.end(), [](double x) { return x < 0.5; }), 13);
  EXPECT_TRUE(std::is_sorted(w.begin(), w.end()));
}

TEST(MeshToolkit, SymmetriseRingMirrorsTheRightHalf) {
  std::vector<dvec3> pts = circle(0, 1, 16);
  for (std::size_t i = 0; i < pts.size(); ++i) pts[i] += dvec3(0.01 * static_cast<double>(i % 3), 0, 0);
  symmetrise_ring(pts);
  for (std::size_t i = 0; i < 16; ++i) {
    const std::size_t j = (8 + 16 - i) % 16;
    EXPECT_EQ(pts[i], mirror_x(pts[j])) << i;
  }
}

TEST(MeshToolkit, FrameAndSectionRing) {
  const Frame f = frame_rising(dvec3(0, 2, 0));
  EXPECT_NEAR(glm::length(f.u), 1, 1e-12);
  EXPECT_NEAR(glm::dot(f.u, f.d), 0, 1e-12);
  EXPECT_NEAR(f.u.x, 1, 1e-12) << "u towards +x";
  EXPECT_NEAR(glm::length(glm::cross(f.w, f.u) - f.d), 0, 1e-12) << "d = w × u";
  // An ellipse 2 wide (lateral) / 1 medial, 3 in front / 0.5 behind, for either side.
  for (int side : {1, -1}) {
    const auto r = section_ring(dvec3(0, 1, 0), dvec3(0, 1, 0), 4, {2, 1, 3, 0.5}, 2, side);
    ASSERT_EQ(r.size(), 4u);
    EXPECT_NEAR(r[0].x, side > 0 ? 2 : 1, 1e-12);
    EXPECT_NEAR(r[2].x, side > 0 ? -1 : -2, 1e-12);
    EXPECT_NEAR(glm::dot(r[1] - dvec3(0, 1, 0), f.w), 3, 1e-12);
    EXPECT_NEAR(glm::dot(r[3] - dvec3(0, 1, 0), f.w), -0.5, 1e-12);
  }
  const auto bumped = section_ring(dvec3(0), dvec3(0, 1, 0), 8, {1, 1, 1, 1}, 2, 1,
                                   [](const dvec3& p, double lat, double) { return p + dvec3(0, lat, 0); });
  EXPECT_NEAR(bumped[0].y, 1, 1e-12);
}

TEST(MeshToolkit, CappedBandsOfAnyCountsCloseAnOutwardSurface) {
  MeshBuilder b;
  const Ring r0 = b.ring(circle(0, 1, 12)), r1 = b.ring(circle(1, 0.8, 7)), r2 = b.ring(circle(2, 1.1, 20));
  b.band(r0, r1, 1);
  b.band(r1, r2, [](double t) { return t < 0.5 ? 2 : 3; });
  b.cap_below(b.add(dvec3(0, -0.3, 0)), r0, 0);
  b.cap_above(r2, b.add(dvec3(0, 2.4, 0)), 4);
  EXPECT_TRUE(closed_sphere(b));
  EXPECT_GT(volume(b), 0) << "faces outwards";
  EXPECT_EQ(b.tris.size(), b.tri_seg.size());
  EXPECT_EQ(std::set<int>(b.tri_seg.begin(), b.tri_seg.end()), (std::set<int>{0, 1, 2, 3, 4}));
  // Smooth normals point away from the axis on the side walls.
  const auto n = b.vertex_normals();
  for (std::uint32_t v : r1) EXPECT_GT(glm::dot(n[v], dvec3(b.pos[v].x, 0, b.pos[v].z)), 0);
  for (const dvec3& nv : n) EXPECT_NEAR(glm::length(nv), 1, 1e-12);
}

TEST(MeshToolkit, GridBandIsMirrorSymmetric) {
  MeshBuilder b;
  const Ring lo = b.ring(circle(0, 1, 8)), up = b.ring(circle(1, 1, 8));
  b.grid_band(lo, up, [](std::size_t) { return 0; });
  EXPECT_EQ(b.tris.size(), 16u);
  // The set of triangles (as position triples) maps onto itself under x -> -x.
  std::set<std::vector<double>> tris, mirrored;
  auto key = [&](std::array<dvec3, 3> c) {
    std::sort(c.begin(), c.end(),
              [](const dvec3& a, const dvec3& d) { return std::tie(a.x, a.y, a.z) < std::tie(d.x, d.y, d.z); });
    std::vector<double> k;
    for (const dvec3& p : c)
      for (double v : {p.x, p.y, p.z}) k.push_back(std::round(v * 1e9) / 1e9 + 0.0);
    return k;
  };
  for (const auto& t : b.tris) {
    tris.insert(key({b.pos[t[0]], b.pos[t[1]], b.pos[t[2]]}));
    mirrored.insert(key({mirror_x(b.pos[t[0]]), mirror_x(b.pos[t[1]]), mirror_x(b.pos[t[2]])}));
  }
  EXPECT_EQ(tris, mirrored);
}

TEST(MeshToolkit, SplitRingsMakeTrousersThatStayClosed) {
  // A tube whose bottom ring is split by a bridge into two legs, each closed by a cap.
  MeshBuilder b;
  const Ring top = b.ring(circle(1, 1, 16)), bottom = b.ring(circle(0, 1, 16));
  b.band(bottom, top, 0);
  b.cap_above(top, b.add(dvec3(0, 1.5, 0)), 0);
  // A bridge across x = 0 from the front of the bottom ring (index 4, +z) to its back (index 12).
  const dvec3 pf = b.pos[bottom[4]], pb = b.pos[bottom[12]];
  const Ring bridge{b.add(mix(pf, pb, 1.0 / 3) + dvec3(0, -0.1, 0)), b.add(mix(pf, pb, 2.0 / 3) + dvec3(0, -0.1, 0))};
  auto [a, c] = b.split(bottom, 4, 12, bridge);
  EXPECT_EQ(a.size(), 9u + 2u);
  EXPECT_EQ(c.size(), 9u + 2u);
  EXPECT_EQ(a.front(), bottom[4]);
  EXPECT_EQ(c.front(), bottom[12]);
  for (Ring* leg : {&a, &c}) {
    b.align(*leg, dvec3(1, 0, 0), dvec3(0, 1, 0));
    const dvec3 cen = b.centroid(*leg);
    std::vector<dvec3> pts;
    for (std::uint32_t v : *leg)
      pts.push_back(dvec3(cen.x, -1, cen.z) + 0.5 * (b.pos[v] - dvec3(cen.x, b.pos[v].y, cen.z)));
    const Ring foot = b.ring(pts);
    b.band(foot, *leg, 1);
    b.cap_below(b.add(dvec3(cen.x, -1.3, cen.z)), foot, 1);
  }
  EXPECT_TRUE(closed_sphere(b));
  EXPECT_GT(volume(b), 0);
}

TEST(MeshToolkit, AlignCentroidNearest) {
  MeshBuilder b;
  Ring r = b.ring(circle(0, 1, 8));
  const std::uint32_t first = r[3];
  b.align(r, glm::normalize(b.pos[first]), dvec3(0, 1, 0));
  EXPECT_EQ(r.front(), first);
  EXPECT_NEAR(glm::length(b.centroid(r)), 0, 1e-12);
  EXPECT_EQ(r[b.nearest(r, b.pos[r[5]] * 1.1)], r[5]);
  const auto t = b.params(r);
  EXPECT_EQ(t.front(), 0.0);
  EXPECT_NEAR(t[4], 0.5, 1e-12);
}

TEST(MeshToolkit, MirrorAppendedReflectsAPartOntoItsSeam) {
  // A "limb" hanging from a seam on the +x side of a symmetric base.
  MeshBuilder b;
  const std::uint32_t s0 = b.add(dvec3(1, 0, 0)), s1 = b.add(dvec3(1, 0, 1));
  b.add(dvec3(-1, 0, 0));
  b.add(dvec3(-1, 0, 1));
  const std::size_t v0 = b.pos.size(), t0 = b.tris.size();
  const std::uint32_t tip = b.add(dvec3(2, 0, 0.5));
  b.tri(s0, s1, tip, 7);
  b.mirror_appended(v0, t0, {{7, 8}});
  ASSERT_EQ(b.tris.size(), 2u);
  ASSERT_EQ(b.pos.size(), 6u);
  EXPECT_EQ(b.pos[5], dvec3(-2, 0, 0.5));
  EXPECT_EQ(b.tri_seg[1], 8);
  // Corners mapped to the mirror vertices, winding reversed.
  EXPECT_EQ(b.tris[1], (std::array<std::uint32_t, 3>{2, 5, 3}));
  const dvec3 n0 = glm::cross(b.pos[b.tris[0][1]] - b.pos[b.tris[0][0]], b.pos[b.tris[0][2]] - b.pos[b.tris[0][0]]);
  const dvec3 n1 = glm::cross(b.pos[b.tris[1][1]] - b.pos[b.tris[1][0]], b.pos[b.tris[1][2]] - b.pos[b.tris[1][0]]);
  EXPECT_EQ(n1, dvec3(-n0.x, n0.y, n0.z)) << "the mirrored face faces the mirrored way";
  // A seam vertex without a mirror image is a logic error.
  MeshBuilder bad;
  const std::uint32_t lone = bad.add(dvec3(1, 0, 0));
  const std::size_t w0 = bad.pos.size();
  bad.tri(lone, bad.add(dvec3(2, 0, 0)), bad.add(dvec3(2, 0, 1)), 0);
  EXPECT_THROW(bad.mirror_appended(w0, 0, {{0, 1}}), std::logic_error);
}
