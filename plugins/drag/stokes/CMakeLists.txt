grainflow_add_plugin(stokes SOURCES stokes.cpp INSTALL)
target_include_directories(stokes PRIVATE ${PROJECT_SOURCE_DIR}/plugins/common/drag_common)
