# simhuman::crowd_mpi — a distributed crowd's processes talking over MPI (OpenMPI
# from Debian, libopenmpi-dev; scripts/deps.sh installs it). Built when CMake finds
# MPI; without it `simhuman crowd` runs in one process only.
# The C API called from C++ (the CXX component without the deprecated C++ bindings):
# the project enables no C compiler.
set(MPI_CXX_SKIP_MPICXX ON)
find_package(MPI COMPONENTS CXX QUIET)
if(MPI_CXX_FOUND)
  simhuman_library(NAME crowd_mpi SOURCES ${CMAKE_CURRENT_SOURCE_DIR}/mpi_comm.cpp DEPS simhuman::crowd)
  target_link_libraries(simhuman_crowd_mpi PRIVATE MPI::MPI_CXX)
  set(SIMHUMAN_WITH_MPI ON CACHE INTERNAL "simhuman::crowd_mpi is built")
else()
  message(STATUS "simhuman: MPI not found; the distributed crowd (simhuman::crowd_mpi) is not built")
  set(SIMHUMAN_WITH_MPI OFF CACHE INTERNAL "simhuman::crowd_mpi is built")
endif()
