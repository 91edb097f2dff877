// The crowd's plots, as PNG files a user reads at a glance (io/plot.hpp): people
// still inside against time, speed against density in the measuring areas (the
// fundamental diagram) with Weidmann's curve over it, and the plan's density map
// with its walls, doors and exits. `simhuman crowd --plots DIR` writes them.
#pragma once
#include <filesystem>
#include <string>
#include <vector>

#include "components/floor_plan.hpp"
#include "systems/crowd/crowd.hpp"

namespace simhuman::crowd {

/// Weidmann's fundamental diagram (docs/crowds.md §3.2): speed (m/s) at density
/// rho (persons/m²); 0 at and beyond the jam density 5.4 /m².
double weidmann_speed(double rho);

/// Writes people_inside.png, fundamental_diagram.png and density_map.png into
/// `dir` (created when missing); returns the paths written. `title` heads each
/// plot (the scene's name). Throws io::FileError naming a file it cannot write.
std::vector<std::filesystem::path> write_crowd_plots(const std::filesystem::path& dir, const FloorPlan& plan,
                                                     const CrowdStats& stats, const std::string& title);

}  // namespace simhuman::crowd
