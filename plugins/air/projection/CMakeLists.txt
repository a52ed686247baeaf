# The air solver "projection" (section 2.2, Eq 18-19). The numerics are a static library
# that the plugin and the tests in tests/air both link; the plugin adds only the manifest.
add_library(grainflow_projection_solver STATIC projection_solver.cpp pressure_operator.cpp
            multigrid_pressure_solver.cpp hypre_pressure_solver.cpp)
target_link_libraries(grainflow_projection_solver PUBLIC grainflow_sdk PRIVATE fmt::fmt OpenMP::OpenMP_CXX)
target_include_directories(grainflow_projection_solver PUBLIC ${CMAKE_CURRENT_SOURCE_DIR})
target_compile_options(grainflow_projection_solver PRIVATE -Wall -Wextra)
# The pressure equation over many ranks (hypre_pressure_solver.hpp; issue 35, item 2):
# hypre's structured-grid multigrid, a library made for it, with every build that has MPI.
if(GRAINFLOW_MPI)
  find_package(HYPRE 2.20 REQUIRED)
  target_link_libraries(grainflow_projection_solver PRIVATE HYPRE::HYPRE MPI::MPI_CXX)
  target_compile_definitions(grainflow_projection_solver PRIVATE GRAINFLOW_HAVE_HYPRE=1)
endif()
# GCC 12 warns falsely inside Eigen's AVX-512 kernels that the Cholesky factorisation uses.
set_source_files_properties(multigrid_pressure_solver.cpp PROPERTIES COMPILE_OPTIONS -Wno-maybe-uninitialized)
set_target_properties(grainflow_projection_solver PROPERTIES
  CXX_VISIBILITY_PRESET hidden VISIBILITY_INLINES_HIDDEN ON POSITION_INDEPENDENT_CODE ON)

grainflow_add_plugin(projection SOURCES projection.cpp LIBRARIES grainflow_projection_solver INSTALL)
