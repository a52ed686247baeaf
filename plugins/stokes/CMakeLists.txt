grainflow_add_plugin(stokes SOURCES stokes.cpp INSTALL)
target_include_directories(stokes PRIVATE ${CMAKE_CURRENT_SOURCE_DIR}/../drag_common)
