# Installs grainflow into a temporary prefix, builds the example plugins of
# docs/plugin-guide.md (a constitutive law and an observer) against it with
# find_package(grainflow), and runs their cases.
# Arguments: BUILD_DIR SOURCE_DIR WORK_DIR GENERATOR.
file(REMOVE_RECURSE "${WORK_DIR}")
file(MAKE_DIRECTORY "${WORK_DIR}")
set(prefix "${WORK_DIR}/install")

function(run_step)
  execute_process(COMMAND ${ARGN} RESULT_VARIABLE status OUTPUT_VARIABLE out ERROR_VARIABLE err)
  if(NOT status EQUAL 0)
    message(FATAL_ERROR "failed (${status}): ${ARGN}\n${out}\n${err}")
  endif()
  set(step_output "${out}${err}" PARENT_SCOPE)
endfunction()

# Copies an example project to WORK_DIR/<folder>, builds it against the installation as
# docs/plugin-guide.md says (no build type chosen: the SDK then builds the plugin optimised,
# which the compile commands must show) and runs its case into WORK_DIR/<folder>/output.
function(build_and_run example folder)
  file(COPY "${SOURCE_DIR}/docs/examples/${example}/" DESTINATION "${WORK_DIR}/${folder}")
  run_step(${CMAKE_COMMAND} -S "${WORK_DIR}/${folder}" -B "${WORK_DIR}/${folder}/build" -G "${GENERATOR}"
           "-DCMAKE_PREFIX_PATH=${prefix}" -DCMAKE_EXPORT_COMPILE_COMMANDS=ON)
  run_step(${CMAKE_COMMAND} --build "${WORK_DIR}/${folder}/build")
  file(READ "${WORK_DIR}/${folder}/build/compile_commands.json" compile_commands)
  if(NOT compile_commands MATCHES "-O3")
    message(FATAL_ERROR "${example} was built without optimisation where no build type was chosen:\n${compile_commands}")
  endif()
  run_step("${prefix}/bin/grainflow" run "${WORK_DIR}/${folder}/case.json" --out "${WORK_DIR}/${folder}/output")
endfunction()

run_step(${CMAKE_COMMAND} --install "${BUILD_DIR}" --prefix "${prefix}")
build_and_run(linear_elastic plugin)
run_step("${prefix}/bin/grainflow" plugins)
if(NOT step_output MATCHES "linear_elastic")
  # Found through the case's plugin_path only, not in the installation's folder.
  message(STATUS "the installed grainflow does not list linear_elastic by itself, as expected")
endif()
file(READ "${WORK_DIR}/plugin/output/run.json" run_json)
if(NOT run_json MATCHES "\"name\": \"linear_elastic\"")
  message(FATAL_ERROR "run.json does not record the linear_elastic plugin")
endif()
file(READ "${WORK_DIR}/plugin/output/summary.json" summary)
if(NOT summary MATCHES "\"status\": \"done\"")
  message(FATAL_ERROR "the run with the external plugin did not finish:\n${summary}")
endif()
message(STATUS "external plugin built against the installed SDK and ran a case")

# An observer out of tree: its column in series.csv, its entry in summary.json.
build_and_run(centre_of_mass observer)
file(STRINGS "${WORK_DIR}/observer/output/series.csv" header LIMIT_COUNT 1)
if(NOT header MATCHES "centre_of_mass_height_m")
  message(FATAL_ERROR "series.csv has no column of the external observer: ${header}")
endif()
file(READ "${WORK_DIR}/observer/output/summary.json" summary)
if(NOT summary MATCHES "\"centre_of_mass\": {[^}]*\"drop_m\"")
  message(FATAL_ERROR "summary.json has no entry of the external observer:\n${summary}")
endif()
message(STATUS "external observer built against the installed SDK, its column and summary written")
