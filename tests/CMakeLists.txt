# grainflow's test suite: doctest cases (each a ctest test) and a few scripted tests.
include(doctest)

# Deliberately incompatible plugins, each in a folder of its own, for the refusal tests.
foreach(stale stale_abi wrong_fingerprint)
  grainflow_add_plugin(test_${stale} SOURCES plugins/${stale}.cpp
                       OUTPUT_DIRECTORY "${CMAKE_CURRENT_BINARY_DIR}/stale_plugins/${stale}")
endforeach()
# Plugins that break the guide's rules for parameters (issue 37, item 4), a folder each too.
foreach(bad schema_without_default reads_undeclared_parameter)
  grainflow_add_plugin(test_${bad} SOURCES plugins/${bad}.cpp
                       OUTPUT_DIRECTORY "${CMAKE_CURRENT_BINARY_DIR}/stale_plugins/${bad}")
endforeach()

# The law of plugins/tiny_law.cpp built as a plugin named `target`, in a folder of its own.
function(add_test_law target)
  grainflow_add_plugin(${target} SOURCES plugins/tiny_law.cpp
                       OUTPUT_DIRECTORY "${CMAKE_CURRENT_BINARY_DIR}/stale_plugins/${target}")
  target_compile_definitions(${target} PRIVATE GRAINFLOW_TEST_LAW_NAME="${target}")
endfunction()

# Against a copy of the SDK headers in which MaterialResponse has a member more, as a plugin's
# author who edited an installed header would build it: the core must refuse it, naming the struct.
set(edited_sdk "${CMAKE_CURRENT_BINARY_DIR}/edited_sdk")
file(GLOB sdk_headers "${PROJECT_SOURCE_DIR}/core/include/grainflow/*.hpp")
set_property(DIRECTORY APPEND PROPERTY CMAKE_CONFIGURE_DEPENDS ${sdk_headers})
file(COPY ${sdk_headers} DESTINATION "${edited_sdk}/grainflow")
file(READ "${PROJECT_SOURCE_DIR}/core/include/grainflow/constitutive.hpp" header)
string(REPLACE "  double wave_speed_m_per_s = 0;\n" "  double wave_speed_m_per_s = 0;\n  double added_by_the_plugin = 0;\n"
       edited "${header}")
if(edited STREQUAL header)
  message(FATAL_ERROR "tests/CMakeLists.txt: expected MaterialResponse::wave_speed_m_per_s in constitutive.hpp, to edit")
endif()
file(WRITE "${edited_sdk}/grainflow/constitutive.hpp" "${edited}")
add_test_law(test_edited_sdk)
target_include_directories(test_edited_sdk BEFORE PRIVATE "${edited_sdk}")
# With libstdc++'s debug containers: refused, naming the macro.
add_test_law(test_debug_stdlib)
target_compile_definitions(test_debug_stdlib PRIVATE _GLIBCXX_DEBUG)
# Without optimisation: loaded, and a run warns.
add_test_law(test_unoptimised)
target_compile_options(test_unoptimised PRIVATE -O0)
# For the baseline x86-64 processor, against a core compiled for this machine's: where their
# Eigen alignments differ, refused, naming the instruction sets. Built without grainflow_sdk,
# whose -march=native a later flag would have to undo.
set(other_cpu_tests "")
if(CMAKE_SYSTEM_PROCESSOR MATCHES "x86_64|AMD64")
  add_library(test_other_cpu MODULE plugins/tiny_law.cpp)
  target_include_directories(test_other_cpu PRIVATE "${PROJECT_SOURCE_DIR}/core/include" "${PROJECT_BINARY_DIR}/core/include")
  target_link_libraries(test_other_cpu PRIVATE Eigen3::Eigen nlohmann_json::nlohmann_json)
  target_compile_options(test_other_cpu PRIVATE -march=x86-64)
  target_compile_definitions(test_other_cpu PRIVATE GRAINFLOW_TEST_LAW_NAME="test_other_cpu")
  set_target_properties(test_other_cpu PROPERTIES PREFIX "" CXX_VISIBILITY_PRESET hidden VISIBILITY_INLINES_HIDDEN ON
                        LIBRARY_OUTPUT_DIRECTORY "${CMAKE_CURRENT_BINARY_DIR}/stale_plugins/test_other_cpu")
  set(other_cpu_tests test_other_cpu)
endif()

add_executable(grainflow_tests
  test_main.cpp
  test_air_coupling.cpp
  test_case_errors.cpp
  test_cli.cpp
  test_decomposition.cpp
  test_docs.cpp
  test_drag.cpp
  test_collapse.cpp
  test_column.cpp
  test_constitutive.cpp
  test_granular_laws.cpp
  test_half_sphere.cpp
  test_json_schema.cpp
  test_kernel.cpp
  test_mirror_walls.cpp
  test_neighbours.cpp
  test_observers.cpp
  test_particle_store.cpp
  test_plane.cpp
  test_plugin_guide.cpp
  test_plugin_compatibility.cpp
  test_plugins.cpp
  test_bed.cpp
  test_replicates.cpp
  test_settings.cpp
  test_stabilisation.cpp
  test_study.cpp
  test_hopper.cpp
  test_hopper_regression.cpp
  test_incline.cpp
  test_surface.cpp)
target_link_libraries(grainflow_tests PRIVATE grainflow_study grainflow_observer_common grainflow_elastoplastic doctest::doctest)
target_compile_definitions(grainflow_tests PRIVATE
  GRAINFLOW_TEST_PLUGIN_DIR="${GRAINFLOW_PLUGIN_BUILD_DIR}"
  GRAINFLOW_TEST_STALE_DIR="${CMAKE_CURRENT_BINARY_DIR}/stale_plugins"
  GRAINFLOW_TEST_CLI="$<TARGET_FILE:grainflow>"
  GRAINFLOW_TEST_BENCH="$<TARGET_FILE:grainflow-bench>"
  GRAINFLOW_SOURCE_DIR="${PROJECT_SOURCE_DIR}")
if(other_cpu_tests)
  target_compile_definitions(grainflow_tests PRIVATE GRAINFLOW_TEST_OTHER_CPU)
endif()
add_dependencies(grainflow_tests grainflow grainflow-bench almansi infinitesimal mu_i drucker_prager mirror_walls projection schiller_naumann
                 stokes gidaspow hopper mass_flow probe wall_forces angle_of_repose deposit layer_flow test_stale_abi test_wrong_fingerprint
                 test_edited_sdk test_debug_stdlib test_unoptimised ${other_cpu_tests})
add_dependencies(grainflow_tests test_schema_without_default test_reads_undeclared_parameter)
# The rate-form example of docs/plugin-guide.md built in the tree too, from the same source,
# for its test against Hooke's law (test_plugin_guide.cpp); external_plugin builds it as the
# guide says.
grainflow_add_plugin(example_hypoelastic SOURCES ${PROJECT_SOURCE_DIR}/docs/examples/hypoelastic/hypoelastic.cpp
                     OUTPUT_DIRECTORY "${CMAKE_CURRENT_BINARY_DIR}/example_plugins")
target_compile_definitions(grainflow_tests PRIVATE GRAINFLOW_TEST_EXAMPLE_DIR="${CMAKE_CURRENT_BINARY_DIR}/example_plugins")
add_dependencies(grainflow_tests example_hypoelastic)
# tools/sanitize.sh raises it: the sanitized build runs 6 to 10 times slower.
set(GRAINFLOW_TEST_TIMEOUT_S 1200 CACHE STRING "Timeout of each doctest case [s]")
doctest_discover_tests(grainflow_tests PROPERTIES TIMEOUT ${GRAINFLOW_TEST_TIMEOUT_S} ENVIRONMENT OMP_NUM_THREADS=1)

# A doctest program under mpirun with 1, 2 and 3 ranks, tests NAME_1_ranks and so on (3 on 2
# cores oversubscribed; as root in CI, which OpenMPI refuses unless told).
function(grainflow_add_mpi_tests name target)
  foreach(ranks 1 2 3)
    add_test(NAME ${name}_${ranks}_ranks
             COMMAND ${MPIEXEC_EXECUTABLE} ${MPIEXEC_NUMPROC_FLAG} ${ranks} ${MPIEXEC_PREFLAGS}
                     $<TARGET_FILE:${target}> ${MPIEXEC_POSTFLAGS})
    set_tests_properties(${name}_${ranks}_ranks PROPERTIES TIMEOUT ${GRAINFLOW_TEST_TIMEOUT_S} PROCESSORS 2
                         ENVIRONMENT "OMP_NUM_THREADS=1;OMPI_ALLOW_RUN_AS_ROOT=1;OMPI_ALLOW_RUN_AS_ROOT_CONFIRM=1;OMPI_MCA_rmaps_base_oversubscribe=1")
  endforeach()
endfunction()

# The grains on many ranks against one rank (issue 35).
if(GRAINFLOW_MPI)
  add_executable(grainflow_mpi_tests test_mpi_grains.cpp)
  target_link_libraries(grainflow_mpi_tests PRIVATE grainflow_core doctest::doctest)
  target_compile_definitions(grainflow_mpi_tests PRIVATE
    GRAINFLOW_TEST_PLUGIN_DIR="${GRAINFLOW_PLUGIN_BUILD_DIR}"
    GRAINFLOW_TEST_STALE_DIR="${CMAKE_CURRENT_BINARY_DIR}/stale_plugins"
    GRAINFLOW_TEST_CLI="$<TARGET_FILE:grainflow>"
    GRAINFLOW_SOURCE_DIR="${PROJECT_SOURCE_DIR}")
  add_dependencies(grainflow_mpi_tests mu_i almansi mirror_walls layer_flow)
  grainflow_add_mpi_tests(mpi_grains grainflow_mpi_tests)
  # `grainflow run` on 2 and 3 ranks against one rank, and a checkpoint of 2 ranks continued
  # on 3 (test_mpi_run.py says what it compares and why within 1e-7).
  add_test(NAME mpi_run COMMAND /usr/bin/python3 ${CMAKE_CURRENT_SOURCE_DIR}/test_mpi_run.py $<TARGET_FILE:grainflow>
                                ${MPIEXEC_EXECUTABLE} ${PROJECT_SOURCE_DIR})
  set_tests_properties(mpi_run PROPERTIES TIMEOUT ${GRAINFLOW_TEST_TIMEOUT_S} PROCESSORS 2)
  # The benchmark of ranks against threads (tools/bench/ranks_vs_threads.sh), one short round:
  # a header and three rows.
  add_test(NAME ranks_vs_threads_benchmark
    COMMAND bash -c "rm -f ${CMAKE_CURRENT_BINARY_DIR}/ranks_vs_threads.csv && GRAINFLOW_RANKS_SMOKE=1 \
                     GRAINFLOW_BIN=$<TARGET_FILE_DIR:grainflow> ${PROJECT_SOURCE_DIR}/tools/bench/ranks_vs_threads.sh 1 0 \
                     ${CMAKE_CURRENT_BINARY_DIR}/ranks_vs_threads.csv && \
                     test $(wc -l < ${CMAKE_CURRENT_BINARY_DIR}/ranks_vs_threads.csv) -eq 4")
  set_tests_properties(ranks_vs_threads_benchmark PROPERTIES TIMEOUT 120 PROCESSORS 2)
  # One case on two ranks under Slurm (tools/slurm/mpi_run.sbatch); skipped without Slurm.
  add_test(NAME mpi_slurm COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/mpi_slurm.sh $<TARGET_FILE:grainflow> ${PROJECT_SOURCE_DIR})
  set_tests_properties(mpi_slurm PROPERTIES SKIP_RETURN_CODE 77 TIMEOUT 600 PROCESSORS 2)
  # Every command but run (and study, whose runs start their own ranks) is refused on many ranks.
  add_test(NAME mpi_check_refused
           COMMAND ${MPIEXEC_EXECUTABLE} ${MPIEXEC_NUMPROC_FLAG} 2 ${MPIEXEC_PREFLAGS} $<TARGET_FILE:grainflow>
                   check ${PROJECT_SOURCE_DIR}/cases/column.json)
  set_tests_properties(mpi_check_refused PROPERTIES
                       PASS_REGULAR_EXPRESSION "check: started on 2 ranks; only `grainflow run` divides a case among ranks"
                       ENVIRONMENT "OMPI_ALLOW_RUN_AS_ROOT=1;OMPI_ALLOW_RUN_AS_ROOT_CONFIRM=1")
endif()

# A third party installs grainflow and builds each example plugin of docs/plugin-guide.md
# against it with find_package(grainflow), by the guide's own commands, and runs its case.
add_test(NAME external_plugin
  COMMAND ${CMAKE_COMMAND} -DBUILD_DIR=${PROJECT_BINARY_DIR} -DSOURCE_DIR=${PROJECT_SOURCE_DIR}
          -DWORK_DIR=${CMAKE_CURRENT_BINARY_DIR}/external_plugin
          -P ${CMAKE_CURRENT_SOURCE_DIR}/external_plugin.cmake)
set_tests_properties(external_plugin PROPERTIES TIMEOUT 600 ENVIRONMENT OMP_NUM_THREADS=1)

# The air solver's reference tests (plugins/air/projection).
add_subdirectory(air)

# The Python package python/grainflow: its unittest suite reads the outputs of a short run.
add_test(NAME python_fixture_run
  COMMAND ${CMAKE_COMMAND} -DCLI=$<TARGET_FILE:grainflow> -DCASE=${PROJECT_SOURCE_DIR}/cases/column.json
          -DOUT=${CMAKE_CURRENT_BINARY_DIR}/python_fixture_run -P ${CMAKE_CURRENT_SOURCE_DIR}/python_fixture.cmake)
set_tests_properties(python_fixture_run PROPERTIES FIXTURES_SETUP python_run TIMEOUT 300 ENVIRONMENT OMP_NUM_THREADS=1)
add_test(NAME python_tests
  COMMAND /usr/bin/python3 -m unittest discover --verbose --start-directory ${PROJECT_SOURCE_DIR}/python/tests)
set_tests_properties(python_tests PROPERTIES FIXTURES_REQUIRED python_run TIMEOUT 300
  ENVIRONMENT "PYTHONPATH=${PROJECT_SOURCE_DIR}/python;PYTHONDONTWRITEBYTECODE=1;GRAINFLOW_TEST_RUN=${CMAKE_CURRENT_BINARY_DIR}/python_fixture_run"
  FAIL_REGULAR_EXPRESSION "skipped=")

# tools/study_table.py, the report's table of a study, on a synthetic study.csv.
add_test(NAME study_table COMMAND /usr/bin/python3 ${CMAKE_CURRENT_SOURCE_DIR}/test_study_table.py)
set_tests_properties(study_table PROPERTIES TIMEOUT 60 ENVIRONMENT PYTHONDONTWRITEBYTECODE=1)
# tools/migrate_case.py: what it cannot migrate is refused with its JSON pointer (issue 36).
add_test(NAME migrate_case COMMAND /usr/bin/python3 ${CMAKE_CURRENT_SOURCE_DIR}/test_migrate_case.py)

# tools/include_cycles.py: no folder of core/src includes, through others, itself (issue 33).
add_test(NAME include_cycles COMMAND /usr/bin/python3 ${PROJECT_SOURCE_DIR}/tools/include_cycles.py)
set_tests_properties(include_cycles PROPERTIES TIMEOUT 60 ENVIRONMENT PYTHONDONTWRITEBYTECODE=1)

# Every command README.md, docs/*.md and grainflow --help show still runs, or is checked with
# check / study --dry-run (issue 33, item 7; tests/doc_commands.py says what each kind gets).
add_test(NAME doc_commands
  COMMAND /usr/bin/python3 ${CMAKE_CURRENT_SOURCE_DIR}/doc_commands.py ${PROJECT_SOURCE_DIR} $<TARGET_FILE_DIR:grainflow>)
set_tests_properties(doc_commands PROPERTIES TIMEOUT 300 ENVIRONMENT PYTHONDONTWRITEBYTECODE=1)
# The scaling benchmark (tools/bench/scaling.sh) runs: its smallest size, one step.
add_test(NAME scaling_benchmark
  COMMAND bash -c "rm -f ${CMAKE_CURRENT_BINARY_DIR}/scaling.csv && GRAINFLOW_SCALING_SMOKE=1 GRAINFLOW_BIN=$<TARGET_FILE_DIR:grainflow> \
                   ${PROJECT_SOURCE_DIR}/tools/bench/scaling.sh ${CMAKE_CURRENT_BINARY_DIR}/scaling.csv && \
                   test $(wc -l < ${CMAKE_CURRENT_BINARY_DIR}/scaling.csv) -eq 2")
set_tests_properties(scaling_benchmark PROPERTIES TIMEOUT 120 ENVIRONMENT OMP_NUM_THREADS=1)
# The hopper's phases as named states (tools/bench/hopper_phases.sh), made and timed for one
# step each on the coarse hopper: two rows in the CSV.
add_test(NAME hopper_phases_benchmark
  COMMAND bash -c "rm -rf ${CMAKE_CURRENT_BINARY_DIR}/phases && GRAINFLOW_PHASES_SMOKE=1 GRAINFLOW_BIN=$<TARGET_FILE_DIR:grainflow> \
                   GRAINFLOW_BENCH_STATES=${CMAKE_CURRENT_BINARY_DIR}/phases/states \
                   ${PROJECT_SOURCE_DIR}/tools/bench/hopper_phases.sh air ${CMAKE_CURRENT_BINARY_DIR}/phases/phases.csv && \
                   test $(wc -l < ${CMAKE_CURRENT_BINARY_DIR}/phases/phases.csv) -eq 3")
set_tests_properties(hopper_phases_benchmark PROPERTIES TIMEOUT 180 ENVIRONMENT OMP_NUM_THREADS=1)

# grainflow study --executor slurm against a real Slurm; skipped where none answers.
add_test(NAME study_slurm
  COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/study_slurm.sh $<TARGET_FILE:grainflow> ${PROJECT_SOURCE_DIR})
set_tests_properties(study_slurm PROPERTIES SKIP_RETURN_CODE 77 TIMEOUT 900 ENVIRONMENT OMP_NUM_THREADS=1)

# The corpus of bad inputs (issue 18): each refused with its exit code and message, nothing written.
add_test(NAME bad_input_corpus
  COMMAND /usr/bin/python3 ${CMAKE_CURRENT_SOURCE_DIR}/bad_inputs/run_corpus.py $<TARGET_FILE:grainflow>
          --test-plugins ${CMAKE_CURRENT_BINARY_DIR}/stale_plugins)
set_tests_properties(bad_input_corpus PROPERTIES TIMEOUT 600 ENVIRONMENT OMP_NUM_THREADS=1)

# Runs killed at random moments (SIGKILL, SIGTERM, SIGINT) leave files that parse, and their
# continuations equal the straight run byte for byte (issue 18; tools/kill_and_resume.py).
add_test(NAME kill_and_resume
  COMMAND /usr/bin/python3 ${PROJECT_SOURCE_DIR}/tools/kill_and_resume.py $<TARGET_FILE:grainflow> --rounds 8 --seed 1)
set_tests_properties(kill_and_resume PROPERTIES TIMEOUT 600 ENVIRONMENT OMP_NUM_THREADS=1)

# Runs into a tmpfs too small for their outputs stop with exit 3, naming the file and
# ENOSPC, leave no partial file and continue from their last good checkpoint to the
# straight run's outputs (issue 18; tools/disk_full.py). Skipped where no tmpfs can be
# mounted (neither root nor unprivileged user namespaces).
add_test(NAME disk_full
  COMMAND /usr/bin/python3 ${PROJECT_SOURCE_DIR}/tools/disk_full.py $<TARGET_FILE:grainflow> --rounds 6 --seed 1)
set_tests_properties(disk_full PROPERTIES TIMEOUT 300 SKIP_RETURN_CODE 77 ENVIRONMENT OMP_NUM_THREADS=1)
