// Reading the walking postures of a body (see io/gait_file.hpp).
#include "io/gait_file.hpp"

#include "io/posture_file.hpp"

namespace simhuman::io {

GaitPostures read_gait_postures(const BodyModel& body, const std::filesystem::path& dir) {
  GaitPostures p;
  p.rest = read_posture(dir / "rest.pos", &body);
  p.walk1 = read_posture(dir / "walk1.pos", &body);
  p.walk2 = read_posture(dir / "walk2.pos", &body);
  p.side1 = read_posture(dir / "side1.pos", &body);
  p.side2 = read_posture(dir / "side2.pos", &body);
  return p;
}

}  // namespace simhuman::io
