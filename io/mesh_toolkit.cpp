// The mesh toolkit (see io/mesh_toolkit.hpp).
#include "io/mesh_toolkit.hpp"

#include <algorithm>
#include <stdexcept>

#include <glm/geometric.hpp>

namespace simhuman::io::meshkit {

double smoothstep(double e0, double e1, double x) {
  const double t = std::clamp((x - e0) / (e1 - e0), 0.0, 1.0);
  return t * t * (3.0 - 2.0 * t);
}

Profile::Profile(std::initializer_list<std::pair<double, double>> knots) : k_(knots) {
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

double Profile::operator()(double x) const {
  if (x <= k_.front().first) return k_.front().second;
  if (x >= k_.back().first) return k_.back().second;
  std::size_t i = 0;
  while (x > k_[i + 1].first) ++i;
  const double h = k_[i + 1].first - k_[i].first;
  const double t = (x - k_[i].first) / h;
  const double t2 = t * t, t3 = t2 * t;
  return (2 * t3 - 3 * t2 + 1) * k_[i].second + (t3 - 2 * t2 + t) * h * m_[i] + (-2 * t3 + 3 * t2) * k_[i + 1].second +
         (t3 - t2) * h * m_[i + 1];
}

dvec2 superellipse(double phi, double a, double b_pos, double b_neg, double e) {
  const double c = std::cos(phi), s = std::sin(phi);
  return {a * spow(c, 2.0 / e), (s >= 0 ? b_pos : b_neg) * spow(s, 2.0 / e)};
}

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

void symmetrise_ring(std::vector<dvec3>& pts) {
  const std::size_t n = pts.size();
  for (std::size_t i = 0; i < n; ++i) {
    const std::size_t j = (n / 2 + n - i) % n;  // partner of i
    if (4 * i == n || 4 * i == 3 * n)
      pts[i].x = 0.0;
    else if (4 * i > n && 4 * i < 3 * n)
      pts[i] = mirror_x(pts[j]);
  }
}

Frame frame_rising(const dvec3& rise) {
  Frame f;
  f.d = glm::normalize(rise);
  dvec3 u = dvec3(1, 0, 0) - f.d * f.d.x;
  f.u = glm::normalize(u);
  f.w = glm::cross(f.u, f.d);
  return f;
}

std::vector<dvec3> section_ring(const dvec3& c, const dvec3& rise, int n, const SectionRadii& r, double e, int side,
                                const SectionBump& bump) {
  const Frame f = frame_rising(rise);
  std::vector<dvec3> pts;
  for (int i = 0; i < n; ++i) {
    const double phi = kTwoPi * i / n;
    const double cu = std::cos(phi), sw = std::sin(phi);
    // Lateral is +u for the left side, -u for the right.
    const bool lateral = (cu * side) >= 0;
    const double ax = lateral ? r.rx_lat : r.rx_med;
    const double az = sw >= 0 ? r.rz_f : r.rz_b;
    dvec3 p = c + f.u * (ax * spow(cu, 2.0 / e)) + f.w * (az * spow(sw, 2.0 / e));
    if (bump) p = bump(p, cu * side, sw);
    pts.push_back(p);
  }
  return pts;
}

// ---- MeshBuilder ---------------------------------------------------------------

std::uint32_t MeshBuilder::add(const dvec3& p) {
  pos.push_back(p);
  return static_cast<std::uint32_t>(pos.size() - 1);
}

Ring MeshBuilder::ring(const std::vector<dvec3>& pts) {
  Ring r;
  r.reserve(pts.size());
  for (const dvec3& p : pts) r.push_back(add(p));
  return r;
}

void MeshBuilder::tri(std::uint32_t a, std::uint32_t b, std::uint32_t c, int seg) {
  tris.push_back({a, b, c});
  tri_seg.push_back(seg);
}

std::vector<double> MeshBuilder::params(const Ring& r) const {
  std::vector<double> t(r.size(), 0.0);
  double total = 0;
  for (std::size_t i = 0; i < r.size(); ++i) {
    total += glm::length(pos[r[(i + 1) % r.size()]] - pos[r[i]]);
    if (i + 1 < r.size()) t[i + 1] = total;
  }
  for (double& v : t) v /= total;
  return t;
}

void MeshBuilder::band(const Ring& lo, const Ring& up, int seg) {
  band(lo, up, [seg](double) { return seg; });
}

void MeshBuilder::band(const Ring& lo, const Ring& up, const std::function<int(double)>& seg_at) {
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

dvec3 MeshBuilder::ring_normal(const Ring& r) const {
  dvec3 nrm(0);
  for (std::size_t i = 0; i < r.size(); ++i) nrm += glm::cross(pos[r[i]], pos[r[(i + 1) % r.size()]]);
  return nrm;
}

bool MeshBuilder::angular_params(const Ring& lo, const Ring& up, std::vector<double>& pa,
                                 std::vector<double>& pb) const {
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

void MeshBuilder::grid_band(const Ring& lo, const Ring& up, const std::function<int(std::size_t)>& seg_of) {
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

void MeshBuilder::cap_above(const Ring& lo, std::uint32_t pole, int seg) {
  for (std::size_t i = 0; i < lo.size(); ++i) tri(lo[i], pole, lo[(i + 1) % lo.size()], seg);
}

void MeshBuilder::cap_below(std::uint32_t pole, const Ring& up, int seg) {
  for (std::size_t j = 0; j < up.size(); ++j) tri(pole, up[j], up[(j + 1) % up.size()], seg);
}

std::pair<Ring, Ring> MeshBuilder::split(const Ring& r, std::size_t ia, std::size_t ib, const Ring& bridge) const {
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

void MeshBuilder::align(Ring& r, const dvec3& dir, const dvec3& d) const {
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

dvec3 MeshBuilder::centroid(const Ring& r) const {
  dvec3 c(0);
  for (std::uint32_t v : r) c += pos[v];
  return c / static_cast<double>(r.size());
}

std::size_t MeshBuilder::nearest(const Ring& r, const dvec3& p) const {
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

void MeshBuilder::mirror_appended(std::size_t v0, std::size_t t0, const std::map<int, int>& part_map) {
  std::map<std::array<double, 3>, std::uint32_t> old;
  for (std::size_t v = 0; v < v0; ++v)
    old.emplace(std::array<double, 3>{pos[v].x, pos[v].y, pos[v].z}, static_cast<std::uint32_t>(v));
  const std::size_t v1 = pos.size(), t1 = tris.size();
  std::vector<std::uint32_t> vmap(v1, 0);
  for (std::size_t v = v0; v < v1; ++v) vmap[v] = add(mirror_x(pos[v]));
  auto map_v = [&](std::uint32_t v) {
    if (v >= v0) return vmap[v];
    const dvec3 m = mirror_x(pos[v]);
    const auto it = old.find({m.x, m.y, m.z});
    if (it == old.end())
      throw std::logic_error("meshkit: mirror_appended: a seam vertex has no mirror image among the older vertices");
    return it->second;
  };
  for (std::size_t t = t0; t < t1; ++t) {
    const auto tr = tris[t];
    tri(map_v(tr[0]), map_v(tr[2]), map_v(tr[1]), part_map.at(tri_seg[t]));
  }
}

std::vector<dvec3> MeshBuilder::vertex_normals() const {
  std::vector<dvec3> vn(pos.size(), dvec3(0));
  for (const auto& t : tris) {
    const dvec3 n = glm::cross(pos[t[1]] - pos[t[0]], pos[t[2]] - pos[t[0]]);  // area-weighted
    for (std::uint32_t v : t) vn[v] += n;
  }
  for (dvec3& n : vn) {
    const double l = glm::length(n);
    n = l > 0 ? n / l : dvec3(0, 1, 0);
  }
  return vn;
}

}  // namespace simhuman::io::meshkit
