# simhuman::ecs — the entity-component-system core: world, storages, queries,
# command buffers, hierarchies, resources, scheduler and thread pool.
simhuman_library(NAME ecs
  SOURCES world.cpp memory.cpp command_buffer.cpp scheduler.cpp thread_pool.cpp
  DEPS Threads::Threads)
