// The crowd's plots (see plots.hpp).
#include "systems/crowd/plots.hpp"

#include <algorithm>
#include <cmath>
#include <limits>

#include "io/plot.hpp"

namespace simhuman::crowd {

double weidmann_speed(double rho) {
  if (rho <= 0) return 1.34;
  if (rho >= 5.4) return 0;
  return 1.34 * (1.0 - std::exp(-1.913 * (1.0 / rho - 1.0 / 5.4)));
}

std::vector<std::filesystem::path> write_crowd_plots(const std::filesystem::path& dir, const FloorPlan& plan,
                                                     const CrowdStats& st, const std::string& title) {
  std::filesystem::create_directories(dir);
  std::vector<std::filesystem::path> out;

  // People still inside against time.
  {
    io::Chart c;
    c.title = title + ": people still inside";
    c.x_label = "time (s)";
    c.y_label = "people inside";
    std::vector<double> t{0.0}, n{static_cast<double>(st.people)};
    for (const auto& [time, inside] : st.inside) {
      t.push_back(time);
      n.push_back(inside);
    }
    if (t.size() < 2) {
      t.push_back(1.0);
      n.push_back(st.people);
    }
    c.y_min = 0;
    c.x_min = 0;
    c.step(t, n, io::plot_palette(0), "people inside");
    out.push_back(dir / "people_inside.png");
    c.write_png(out.back());
  }

  // Speed against density in the measuring areas, with Weidmann's curve.
  {
    io::Chart c;
    c.title = title + ": speed against density";
    c.x_label = "density (persons/m^2)";
    c.y_label = "mean speed (m/s)";
    c.x_min = 0;
    c.y_min = 0;
    c.y_max = 1.8;
    double rho_max = 1.0;
    for (std::size_t a = 0; a < st.areas.size() && a < plan.areas.size(); ++a) {
      std::vector<double> rho, v;
      for (const AreaSample& s : st.areas[a])
        if (s.people > 0) {
          rho.push_back(s.density);
          v.push_back(s.speed);
          rho_max = std::max(rho_max, static_cast<double>(s.density));
        }
      if (!rho.empty()) c.points(rho, v, io::plot_palette(1 + a % 5), "area " + plan.areas[a].name, 6);
    }
    rho_max = std::min(5.4, std::ceil(rho_max + 0.5));
    c.x_max = rho_max;
    std::vector<double> rho, v;
    for (int i = 1; i <= 200; ++i) {
      const double r = rho_max * i / 200.0;
      rho.push_back(r);
      v.push_back(weidmann_speed(r));
    }
    c.line(rho, v, io::colours::black, "Weidmann (1993)", 3);
    out.push_back(dir / "fundamental_diagram.png");
    c.write_png(out.back());
  }

  // The density map: mean persons per m² over the run, walls on top.
  {
    const DensityMap& m = st.density;
    const int w = std::max(1, m.width), h = std::max(1, m.height);
    io::HeatMap map(w, h, m.cell, m.origin);
    map.title = title + ": mean density";
    map.value_label = "density (persons/m^2)";
    const double area = static_cast<double>(m.cell) * m.cell;
    for (int z = 0; z < h; ++z)
      for (int x = 0; x < w; ++x) {
        const std::size_t i = static_cast<std::size_t>(z) * static_cast<std::size_t>(w) + static_cast<std::size_t>(x);
        const glm::vec2 centre = m.origin + glm::vec2((static_cast<float>(x) + 0.5f) * m.cell,
                                                      (static_cast<float>(z) + 0.5f) * m.cell);
        bool on_floor = false;
        for (const PlanPolygon& f : plan.floor) on_floor = on_floor || contains(f, centre);
        map.at(x, z) = !on_floor                                        ? std::numeric_limits<double>::quiet_NaN()
                       : (i < m.person_seconds.size() && m.seconds > 0) ? m.person_seconds[i] / (area * m.seconds)
                                                                        : 0.0;
      }
    map.value_min = 0;
    bool first = true;
    for (const PlanPolygon& p : solid_polygons(plan)) {
      map.overlay(p, io::colours::dark_grey, first ? "walls" : "", 2, true);
      first = false;
    }
    first = true;
    for (const PlanDoor& d : plan.doors) {
      const glm::vec2 seg[2] = {d.a, d.b};
      map.overlay(seg, io::colours::sky_blue, first ? "doors" : "", 3);
      first = false;
    }
    first = true;
    for (const PlanExit& e : plan.exits) {
      const glm::vec2 seg[2] = {e.a, e.b};
      map.overlay(seg, io::colours::red, first ? "exits" : "", 5);
      map.label(0.5f * (e.a + e.b), e.name, io::colours::red);
      first = false;
    }
    out.push_back(dir / "density_map.png");
    map.write_png(out.back());
  }
  return out;
}

}  // namespace simhuman::crowd
