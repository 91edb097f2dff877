# simhuman::components — plain data: per-entity components (units in their docs)
# and the shared immutable assets (BodyModel, Posture) that many humans refer to.
simhuman_library(NAME components DEPS simhuman::ecs glm::glm)
