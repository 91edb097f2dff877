# simhuman::ecs — the entity-component-system core: world, storages, queries,
# command buffers, hierarchies, resources, events, hooks, scheduler (systems, sets,
# run conditions), thread pool, and the App that assembles plugins.
simhuman_library(NAME ecs
  SOURCES world.cpp memory.cpp command_buffer.cpp scheduler.cpp thread_pool.cpp app.cpp
  DEPS Threads::Threads)
