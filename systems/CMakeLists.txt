# simhuman::systems — the per-tick systems (functions over queries).
simhuman_library(NAME systems SOURCES integrate.cpp physics.cpp skeleton.cpp spawn.cpp DEPS simhuman::components simhuman::ecs)
