# grainflow_add_plugin(<target> SOURCES <files...> [LIBRARIES <libs...>]
#                      [OUTPUT_DIRECTORY <dir>] [INSTALL])
#
# INSTALL installs the library into <prefix>/lib/grainflow/plugins, where an installed
# grainflow finds it; otherwise name its folder in GRAINFLOW_PLUGIN_PATH or a case's
# "plugin_path".
#
# Builds one model as a shared library that the grainflow core loads with dlopen.
# Symbols are hidden except the four that GRAINFLOW_PLUGIN() exports (the ABI version, the
# build fingerprint, the build record and the manifest's entry point), so two plugins never
# clash and a missing symbol fails at load time (RTLD_NOW).
#
# Out of tree, the plugin is compiled for this machine's processor (-march=native) where the
# grainflow it builds against was (GRAINFLOW_PLUGIN_NATIVE_ARCH, default: as grainflow was
# built): Eigen's alignment follows the instruction set and must agree with the core's. In
# grainflow's own build the SDK target gives its plugins grainflow's choice.
function(grainflow_add_plugin target)
  cmake_parse_arguments(ARG "INSTALL" "OUTPUT_DIRECTORY" "SOURCES;LIBRARIES" ${ARGN})
  add_library(${target} MODULE ${ARG_SOURCES})
  if(TARGET grainflow::sdk)
    target_link_libraries(${target} PRIVATE grainflow::sdk ${ARG_LIBRARIES})
  else()
    target_link_libraries(${target} PRIVATE grainflow_sdk ${ARG_LIBRARIES})
  endif()
  set_target_properties(${target} PROPERTIES
    PREFIX "" OUTPUT_NAME "${target}"
    CXX_VISIBILITY_PRESET hidden VISIBILITY_INLINES_HIDDEN ON)
  # A project that chooses no build type would build the model without optimisation (a law
  # 75 times slower, issue 37): then this target is built as Release would build it.
  get_property(multi_config GLOBAL PROPERTY GENERATOR_IS_MULTI_CONFIG)
  if(NOT multi_config AND NOT CMAKE_BUILD_TYPE)
    target_compile_options(${target} PRIVATE -O3)
    target_compile_definitions(${target} PRIVATE NDEBUG)
    message(STATUS "${target}: no CMAKE_BUILD_TYPE chosen, built optimised (-O3 -DNDEBUG) as Release would")
  endif()
  if(NOT TARGET grainflow_sdk AND GRAINFLOW_PLUGIN_NATIVE_ARCH)  # out of tree
    target_compile_options(${target} PRIVATE -march=native)
  endif()
  if(ARG_OUTPUT_DIRECTORY)
    set_target_properties(${target} PROPERTIES LIBRARY_OUTPUT_DIRECTORY "${ARG_OUTPUT_DIRECTORY}")
  elseif(DEFINED GRAINFLOW_PLUGIN_BUILD_DIR)
    set_target_properties(${target} PROPERTIES LIBRARY_OUTPUT_DIRECTORY "${GRAINFLOW_PLUGIN_BUILD_DIR}")
  endif()
  if(ARG_INSTALL)
    install(TARGETS ${target} LIBRARY DESTINATION "${GRAINFLOW_PLUGIN_INSTALL_DIR}")
  endif()
endfunction()
