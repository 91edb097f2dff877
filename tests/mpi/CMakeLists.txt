# The crowd over MPI processes (systems/crowd/distributed.hpp): `mpirun -np N
# simhuman crowd` on 1, 2 and 4 processes ends with the same people as one process.
# Needs the MPI build (SIMHUMAN_WITH_MPI) and mpirun; label "mpi".
find_program(SIMHUMAN_MPIRUN mpirun)
if(SIMHUMAN_WITH_MPI AND SIMHUMAN_MPIRUN)
  add_test(NAME Mpi.EvacuationWalkersOn1And2And4ProcessesEndAsOne
           COMMAND ${CMAKE_CURRENT_SOURCE_DIR}/same_crowd_on_ranks.sh $<TARGET_FILE:simhuman>
                   ${PROJECT_SOURCE_DIR}/data/scenes/evacuation.json 40 -- 1 2 4)
  add_test(NAME Mpi.EvacuationPointsOn2ProcessesToTheEndEndAsOne
           COMMAND ${CMAKE_CURRENT_SOURCE_DIR}/same_crowd_on_ranks.sh $<TARGET_FILE:simhuman>
                   ${PROJECT_SOURCE_DIR}/data/scenes/evacuation.json 120 --points -- 2)
  add_test(NAME Mpi.HallwayPointsOn3ProcessesEndAsOne
           COMMAND ${CMAKE_CURRENT_SOURCE_DIR}/same_crowd_on_ranks.sh $<TARGET_FILE:simhuman>
                   ${PROJECT_SOURCE_DIR}/data/scenes/crowd/hallway_200.json 30 --points -- 3)
  add_test(NAME Mpi.CheckpointOn2ProcessesResumedOn4EndsAsOne
           COMMAND ${CMAKE_CURRENT_SOURCE_DIR}/checkpoint_across_ranks.sh $<TARGET_FILE:simhuman>
                   ${PROJECT_SOURCE_DIR}/data/scenes/evacuation.json 40 2 4)
  add_test(NAME Mpi.AProcessThatHangsOrDiesStopsTheRunNamingIt
           COMMAND ${CMAKE_CURRENT_SOURCE_DIR}/faults.sh $<TARGET_FILE:simhuman>
                   ${PROJECT_SOURCE_DIR}/data/scenes/crowd/crossing_90.json)
  add_test(NAME Mpi.TheFirstProcessFilmsEveryProcesssPeople
           COMMAND ${CMAKE_CURRENT_SOURCE_DIR}/video_from_ranks.sh $<TARGET_FILE:simhuman>
                   ${PROJECT_SOURCE_DIR}/data/scenes/evacuation.json)
  set_tests_properties(Mpi.TheFirstProcessFilmsEveryProcesssPeople PROPERTIES LABELS mpi TIMEOUT 600)
  set_tests_properties(Mpi.EvacuationWalkersOn1And2And4ProcessesEndAsOne Mpi.HallwayPointsOn3ProcessesEndAsOne
                       Mpi.EvacuationPointsOn2ProcessesToTheEndEndAsOne
                       Mpi.CheckpointOn2ProcessesResumedOn4EndsAsOne Mpi.AProcessThatHangsOrDiesStopsTheRunNamingIt
                       PROPERTIES LABELS mpi TIMEOUT 600)
endif()
