# The grainflow core: SDK headers (installed, for plugins) and the core library and CLI.

configure_file(include/grainflow/version.hpp.in "${CMAKE_CURRENT_BINARY_DIR}/include/grainflow/version.hpp" @ONLY)

add_library(grainflow_sdk INTERFACE)
target_include_directories(grainflow_sdk INTERFACE
  $<BUILD_INTERFACE:${CMAKE_CURRENT_SOURCE_DIR}/include>
  $<BUILD_INTERFACE:${CMAKE_CURRENT_BINARY_DIR}/include>
  $<INSTALL_INTERFACE:${CMAKE_INSTALL_INCLUDEDIR}>)
target_link_libraries(grainflow_sdk INTERFACE Eigen3::Eigen nlohmann_json::nlohmann_json)
target_compile_features(grainflow_sdk INTERFACE cxx_std_20)
# This build compiles the core, its plugins and its tests for this machine's processor
# (GRAINFLOW_NATIVE_ARCH); the installed SDK target carries no instruction set: for a plugin
# built out of tree grainflow_add_plugin chooses it (GRAINFLOW_PLUGIN_NATIVE_ARCH,
# docs/plugin-guide.md).
if(GRAINFLOW_NATIVE_ARCH)
  target_compile_options(grainflow_sdk INTERFACE $<BUILD_INTERFACE:-march=native>)
endif()
set_target_properties(grainflow_sdk PROPERTIES EXPORT_NAME sdk)
add_library(grainflow::sdk ALIAS grainflow_sdk)
install(TARGETS grainflow_sdk EXPORT grainflowTargets)
install(DIRECTORY include/grainflow DESTINATION "${CMAKE_INSTALL_INCLUDEDIR}" FILES_MATCHING PATTERN "*.hpp")
install(FILES "${CMAKE_CURRENT_BINARY_DIR}/include/grainflow/version.hpp"
        DESTINATION "${CMAKE_INSTALL_INCLUDEDIR}/grainflow")

# The source revision, refreshed at every build (not only at configure time).
set(GIT_REVISION_FILE "${CMAKE_CURRENT_BINARY_DIR}/git_revision.cpp")
add_custom_target(grainflow_git_revision
  COMMAND ${CMAKE_COMMAND} -DSOURCE_DIR=${PROJECT_SOURCE_DIR} -DOUTPUT=${GIT_REVISION_FILE}
          -P ${PROJECT_SOURCE_DIR}/cmake/git_revision.cmake
  BYPRODUCTS ${GIT_REVISION_FILE}
  COMMENT "Recording the git revision")

# The core by job; a folder each (docs/plugin-guide.md, "The core").
add_library(grainflow_core STATIC
  src/case/case.cpp
  src/case/case_schema.cpp
  src/case/json_reader.cpp
  src/case/json_schema.cpp
  src/common/input_file.cpp
  src/common/output_file.cpp
  src/geometry/bed.cpp
  src/geometry/geometry_builder.cpp
  src/io/checkpoint.cpp
  src/io/output.cpp
  src/parallel/communicator.cpp
  src/parallel/grain_decomposition.cpp
  src/parallel/rcb_partition.cpp
  src/particles/neighbour_list.cpp
  src/particles/particle_store.cpp
  src/plugins/plugin_compatibility.cpp
  src/plugins/plugin_registry.cpp
  src/run/memory_estimate.cpp
  src/run/observer_set.cpp
  src/run/output_schedule.cpp
  src/run/progress.cpp
  src/run/replicate.cpp
  src/run/run.cpp
  src/run/simulation.cpp
  src/run/summary.cpp
  src/sph/grain_air_exchange.cpp
  src/sph/sampler.cpp
  src/sph/sph_settings.cpp
  src/sph/sph_solver.cpp
  src/sph/viscosity_estimate.cpp
  ${GIT_REVISION_FILE})
add_dependencies(grainflow_core grainflow_git_revision)
target_include_directories(grainflow_core PUBLIC
  src/case src/common src/geometry src/io src/parallel src/particles src/plugins src/run src/sph)
target_link_libraries(grainflow_core PUBLIC grainflow_sdk spdlog::spdlog fmt::fmt OpenMP::OpenMP_CXX ${CMAKE_DL_LIBS}
                      PRIVATE OpenSSL::Crypto)
target_compile_options(grainflow_core PRIVATE -Wall -Wextra)
if(GRAINFLOW_MPI)
  # Only communicator.cpp includes mpi.h: the rest of the core sees class Communicator.
  set_source_files_properties(src/parallel/communicator.cpp PROPERTIES COMPILE_DEFINITIONS GRAINFLOW_HAVE_MPI=1)
  target_link_libraries(grainflow_core PRIVATE MPI::MPI_CXX)
endif()

# The study runner (`grainflow study`, docs/studies.md): plans, local and Slurm executors,
# tables and figures. A library of its own on top of the core, linked by the program and the
# tests, not part of the core that runs one case.
add_library(grainflow_study STATIC
  src/study/study.cpp
  src/study/study_figures.cpp
  src/study/study_report.cpp
  src/study/study_runner.cpp)
target_include_directories(grainflow_study PUBLIC src/study)
target_link_libraries(grainflow_study PUBLIC grainflow_core)
target_compile_options(grainflow_study PRIVATE -Wall -Wextra)

add_executable(grainflow app/main.cpp)
target_link_libraries(grainflow PRIVATE grainflow_study CLI11::CLI11)
install(TARGETS grainflow RUNTIME DESTINATION "${CMAKE_INSTALL_BINDIR}")
