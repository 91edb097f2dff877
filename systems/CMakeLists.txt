# simhuman::systems — the per-tick systems (functions over queries).
simhuman_library(NAME systems SOURCES integrate.cpp DEPS simhuman::components simhuman::ecs)
