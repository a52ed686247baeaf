# Reference tests of the air solver "projection" (plugins/air/projection): each test names its
# reference and tolerance. The physics tests link the solver's library directly; one test
# loads the built plugin through the core's registry.
include(doctest)

add_executable(grainflow_air_tests
  test_main.cpp
  test_cavity.cpp
  test_implicit_drag.cpp
  test_implicit_viscosity.cpp
  test_compressible.cpp
  test_mass_conservation.cpp
  test_geometry.cpp
  test_packed_bed.cpp
  test_parameters.cpp
  test_poiseuille.cpp
  test_pressure_solver.cpp)
target_link_libraries(grainflow_air_tests PRIVATE grainflow_core grainflow_projection_solver doctest::doctest OpenMP::OpenMP_CXX)
target_compile_definitions(grainflow_air_tests PRIVATE
  GRAINFLOW_AIR_TEST_DATA_DIR="${CMAKE_CURRENT_SOURCE_DIR}"
  GRAINFLOW_AIR_PLUGIN_FILE="$<TARGET_FILE:projection>"
  GRAINFLOW_BOUNDARY_PLUGIN_FILE="$<TARGET_FILE:mirror_walls>")
add_dependencies(grainflow_air_tests projection mirror_walls)
doctest_discover_tests(grainflow_air_tests PROPERTIES TIMEOUT ${GRAINFLOW_TEST_TIMEOUT_S} ENVIRONMENT OMP_NUM_THREADS=1)

# Cost per air step on the paper's grid (80 x 4 x 200 cells): grainflow_air_benchmark [steps].
add_executable(grainflow_air_benchmark benchmark.cpp)
target_link_libraries(grainflow_air_benchmark PRIVATE grainflow_core grainflow_projection_solver)

# The pressure equation over ranks (hypre; issue 35, item 2) against the multigrid on the
# whole grid, under mpirun with 1, 2 and 3 ranks.
if(GRAINFLOW_MPI)
  add_executable(grainflow_air_mpi_tests test_mpi_pressure.cpp)
  target_link_libraries(grainflow_air_mpi_tests PRIVATE grainflow_core grainflow_projection_solver doctest::doctest)
  grainflow_add_mpi_tests(air_mpi_pressure grainflow_air_mpi_tests)
endif()
