# Installs grainflow into a temporary prefix, builds the example plugin of
# docs/plugin-guide.md against it with find_package(grainflow), and runs its case.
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

run_step(${CMAKE_COMMAND} --install "${BUILD_DIR}" --prefix "${prefix}")
file(COPY "${SOURCE_DIR}/docs/examples/linear_elastic/" DESTINATION "${WORK_DIR}/plugin")
run_step(${CMAKE_COMMAND} -S "${WORK_DIR}/plugin" -B "${WORK_DIR}/plugin/build" -G "${GENERATOR}"
         -DCMAKE_BUILD_TYPE=Release "-DCMAKE_PREFIX_PATH=${prefix}")
run_step(${CMAKE_COMMAND} --build "${WORK_DIR}/plugin/build")
run_step("${prefix}/bin/grainflow" plugins)
if(NOT step_output MATCHES "linear_elastic")
  # Found through the case's plugin_path only, not in the installation's folder.
  message(STATUS "the installed grainflow does not list linear_elastic by itself, as expected")
endif()
run_step("${prefix}/bin/grainflow" run "${WORK_DIR}/plugin/case.json" --out "${WORK_DIR}/output")
file(READ "${WORK_DIR}/output/run.json" run_json)
if(NOT run_json MATCHES "\"name\": \"linear_elastic\"")
  message(FATAL_ERROR "run.json does not record the linear_elastic plugin")
endif()
file(READ "${WORK_DIR}/output/summary.json" summary)
if(NOT summary MATCHES "\"status\": \"done\"")
  message(FATAL_ERROR "the run with the external plugin did not finish:\n${summary}")
endif()
message(STATUS "external plugin built against the installed SDK and ran a case")
