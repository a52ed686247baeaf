cmake_minimum_required(VERSION 3.22)
project(grainflow VERSION 0.2.0 DESCRIPTION "SPH granular flow coupled with air" LANGUAGES CXX)

if(NOT CMAKE_BUILD_TYPE AND NOT CMAKE_CONFIGURATION_TYPES)
  set(CMAKE_BUILD_TYPE Release CACHE STRING "Build type" FORCE)
endif()
set(CMAKE_CXX_STANDARD 20)
set(CMAKE_CXX_STANDARD_REQUIRED ON)
set(CMAKE_CXX_EXTENSIONS OFF)
set(CMAKE_CXX_FLAGS_RELEASE "-O3 -DNDEBUG -fno-math-errno")
set(CMAKE_POSITION_INDEPENDENT_CODE ON)
set(CMAKE_EXPORT_COMPILE_COMMANDS ON)
option(GRAINFLOW_NATIVE_ARCH "Compile for this machine's processor (-march=native), so that neighbour loops vectorise" ON)
# One case on many ranks (issue 35; core/src/parallel): OpenMPI from Debian. OFF builds the
# one-rank program only, which refuses to run under a launcher with more than one rank.
option(GRAINFLOW_MPI "Build with MPI, so that one case runs on many ranks" ON)
# The fuzz targets of tests/fuzz (tools/fuzz.sh): everything instrumented for libFuzzer, with
# AddressSanitizer and UndefinedBehaviorSanitizer; needs clang.
option(GRAINFLOW_FUZZ "Build the libFuzzer targets (clang only)" OFF)
if(GRAINFLOW_FUZZ)
  add_compile_options(-fsanitize=fuzzer-no-link,address,undefined -fno-sanitize-recover=undefined -fno-omit-frame-pointer)
  add_link_options(-fsanitize=address,undefined)
endif()

# Everything comes from Debian's packages through find_package; nothing is fetched.
find_package(Eigen3 3.4 REQUIRED NO_MODULE)
find_package(nlohmann_json 3.10 REQUIRED)
find_package(fmt REQUIRED)
find_package(spdlog REQUIRED)
find_package(OpenMP REQUIRED)
find_package(doctest REQUIRED)
find_package(CLI11 2.1 REQUIRED)  # header-only; the command lines of grainflow and grainflow-bench
find_package(OpenSSL 3 REQUIRED)  # libcrypto's SHA-256 of every plugin library opened (run.json)
if(GRAINFLOW_MPI)
  # The message passing of one case over many ranks (issue 35): the standard a cluster's
  # launchers (mpirun, srun) and interconnects speak; Debian's libopenmpi-dev.
  find_package(MPI 3.1 REQUIRED COMPONENTS CXX)
endif()

include(GNUInstallDirs)
set(GRAINFLOW_PLUGIN_INSTALL_DIR "${CMAKE_INSTALL_LIBDIR}/grainflow/plugins")
# Build tree mirrors the install tree: bin/grainflow finds ../lib/grainflow/plugins.
set(CMAKE_RUNTIME_OUTPUT_DIRECTORY "${CMAKE_BINARY_DIR}/bin")
set(CMAKE_LIBRARY_OUTPUT_DIRECTORY "${CMAKE_BINARY_DIR}/lib")
set(CMAKE_ARCHIVE_OUTPUT_DIRECTORY "${CMAKE_BINARY_DIR}/lib")
set(GRAINFLOW_PLUGIN_BUILD_DIR "${CMAKE_BINARY_DIR}/lib/grainflow/plugins")

list(APPEND CMAKE_MODULE_PATH "${CMAKE_CURRENT_SOURCE_DIR}/cmake")
include(GrainflowPlugin)

add_subdirectory(core)
add_subdirectory(plugins)
add_subdirectory(tools)

include(CTest)
if(BUILD_TESTING)
  add_subdirectory(tests)
endif()
# The fuzz targets (GRAINFLOW_FUZZ) and, in the test suite, the replay of their saved corpus.
if(GRAINFLOW_FUZZ OR BUILD_TESTING)
  add_subdirectory(tests/fuzz)
endif()

# Package for out-of-tree plugins: find_package(grainflow) in an installation gives
# grainflow::sdk and grainflow_add_plugin(). Its files are made in package/, where CMake does
# not look for packages, so that CMAKE_PREFIX_PATH set to the build folder finds instead the
# build tree's grainflowConfig.cmake, which says to install first (docs/plugin-guide.md,
# "Build and run it"; issue 37, item 2): plugins build against an installation only.
include(CMakePackageConfigHelpers)
configure_package_config_file(cmake/grainflowConfig.cmake.in
  "${CMAKE_BINARY_DIR}/package/grainflowConfig.cmake"
  INSTALL_DESTINATION "${CMAKE_INSTALL_LIBDIR}/cmake/grainflow"
  PATH_VARS GRAINFLOW_PLUGIN_INSTALL_DIR)
write_basic_package_version_file("${CMAKE_BINARY_DIR}/package/grainflowConfigVersion.cmake"
  COMPATIBILITY ExactVersion)
install(FILES "${CMAKE_BINARY_DIR}/package/grainflowConfig.cmake"
              "${CMAKE_BINARY_DIR}/package/grainflowConfigVersion.cmake"
              cmake/GrainflowPlugin.cmake
        DESTINATION "${CMAKE_INSTALL_LIBDIR}/cmake/grainflow")
install(EXPORT grainflowTargets NAMESPACE grainflow::
        DESTINATION "${CMAKE_INSTALL_LIBDIR}/cmake/grainflow")
file(CONFIGURE OUTPUT "${CMAKE_BINARY_DIR}/grainflowConfig.cmake" @ONLY CONTENT [=[
# grainflow's build folder is not an SDK: a plugin builds against an installed grainflow.
set(grainflow_FOUND FALSE)
set(grainflow_NOT_FOUND_MESSAGE "@CMAKE_BINARY_DIR@ is grainflow's build folder, not an installation. \
Install grainflow first, `cmake --install @CMAKE_BINARY_DIR@ --prefix <prefix>`, then give this project \
-DCMAKE_PREFIX_PATH=<prefix> (docs/plugin-guide.md: Build and run it).")
]=])
