# docs/plugin-guide.md's steps as a newcomer follows them (issue 37, item 2): every example
# under docs/examples/ is built and run by the guide's own commands, the code block after its
# marker "<!-- external_plugin: NAME -->", read from the guide here so that what the guide says
# and what is tested cannot drift apart. The blocks run in the guide's order, each in one shell
# (sh -e: a failing command fails it), from a folder laid out as a clone after its build
# (build/ is BUILD_DIR, docs/ the sources'), with HOME in WORK_DIR/home: the first installs
# grainflow into $HOME/opt/grainflow. The commands choose no build type and no generator, as a
# newcomer's would; CMAKE_EXPORT_COMPILE_COMMANDS in the environment, not in the commands,
# shows how each plugin was compiled (the SDK must build it optimised).
# Arguments: BUILD_DIR SOURCE_DIR WORK_DIR.
cmake_minimum_required(VERSION 3.22)  # a script's policies: IN_LIST
file(REMOVE_RECURSE "${WORK_DIR}")
set(home "${WORK_DIR}/home")
set(clone "${WORK_DIR}/clone")
file(MAKE_DIRECTORY "${home}" "${clone}")
file(CREATE_LINK "${BUILD_DIR}" "${clone}/build" SYMBOLIC)
file(CREATE_LINK "${SOURCE_DIR}/docs" "${clone}/docs" SYMBOLIC)

file(READ "${SOURCE_DIR}/docs/plugin-guide.md" guide)
string(REGEX MATCHALL "<!-- external_plugin: [a-z_]+ -->" markers "${guide}")
set(guided "")
foreach(marker IN LISTS markers)
  string(REGEX REPLACE "<!-- external_plugin: ([a-z_]+) -->" "\\1" example "${marker}")
  list(APPEND guided "${example}")
endforeach()
file(GLOB examples LIST_DIRECTORIES true RELATIVE "${SOURCE_DIR}/docs/examples" "${SOURCE_DIR}/docs/examples/*")
foreach(example IN LISTS examples)
  if(IS_DIRECTORY "${SOURCE_DIR}/docs/examples/${example}" AND NOT example IN_LIST guided)
    message(FATAL_ERROR "docs/examples/${example}: docs/plugin-guide.md has no block of commands marked "
                        "<!-- external_plugin: ${example} --> that builds and runs it")
  endif()
endforeach()

# Runs the guide's block for `example`; its output (stdout and stderr) in `block_output`.
function(run_guide_block example)
  string(REGEX MATCH "<!-- external_plugin: ${example} -->\n```sh\n([^`]*)```" block "${guide}")
  if(NOT block)
    message(FATAL_ERROR "docs/plugin-guide.md: the marker of ${example} is not followed by a ```sh block")
  endif()
  file(WRITE "${WORK_DIR}/${example}.sh" "${CMAKE_MATCH_1}")
  string(TIMESTAMP start_s "%s")
  execute_process(
    COMMAND ${CMAKE_COMMAND} -E env --unset=GRAINFLOW_PLUGIN_PATH "HOME=${home}" CMAKE_EXPORT_COMPILE_COMMANDS=ON
            sh -e -x "${WORK_DIR}/${example}.sh"
    WORKING_DIRECTORY "${clone}" RESULT_VARIABLE status OUTPUT_VARIABLE out ERROR_VARIABLE out)
  string(TIMESTAMP end_s "%s")
  math(EXPR took_s "${end_s} - ${start_s}")
  if(NOT status EQUAL 0)
    message(FATAL_ERROR "docs/plugin-guide.md's commands for ${example} failed (${status}):\n${CMAKE_MATCH_1}\n${out}")
  endif()
  message(STATUS "${example}: the guide's commands ran in ${took_s} s")
  file(READ "${home}/${example}/build/compile_commands.json" compile_commands)
  if(NOT compile_commands MATCHES "-O3")
    message(FATAL_ERROR "${example} was built without optimisation where no build type was chosen:\n${compile_commands}")
  endif()
  file(READ "${clone}/output/${example}/run.json" run_json)
  if(NOT run_json MATCHES "\"name\": \"${example}\"")
    message(FATAL_ERROR "${example}: run.json does not record the plugin:\n${run_json}")
  endif()
  file(READ "${clone}/output/${example}/summary.json" summary)
  if(NOT summary MATCHES "\"status\": \"done\"")
    message(FATAL_ERROR "${example}: the run did not finish:\n${summary}")
  endif()
  set(block_output "${out}" PARENT_SCOPE)
  set(summary "${summary}" PARENT_SCOPE)
endfunction()

foreach(example IN LISTS guided)
  run_guide_block(${example})
  if(example STREQUAL "linear_elastic" AND NOT block_output MATCHES "\n  linear_elastic 1.0.0 \\(")
    message(FATAL_ERROR "grainflow plugins with GRAINFLOW_PLUGIN_PATH does not list linear_elastic:\n${block_output}")
  endif()
  if(example STREQUAL "centre_of_mass")
    file(STRINGS "${clone}/output/centre_of_mass/series.csv" header LIMIT_COUNT 1)
    if(NOT header MATCHES "centre_of_mass_height_m")
      message(FATAL_ERROR "series.csv has no column of the external observer: ${header}")
    endif()
    if(NOT summary MATCHES "\"centre_of_mass\": {[^}]*\"drop_m\"")
      message(FATAL_ERROR "summary.json has no entry of the external observer:\n${summary}")
    endif()
  endif()
endforeach()
message(STATUS "the guide's examples (${guided}) built against the installed SDK and ran their cases")
