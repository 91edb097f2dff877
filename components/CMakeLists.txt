# simhuman::components — plain data: per-entity components (units in their docs)
# and the shared immutable assets (BodyModel, BodyAsset, Posture) that many humans
# refer to, with the one-time derivations that build them.
simhuman_library(NAME components SOURCES body_asset.cpp DEPS simhuman::ecs glm::glm)
