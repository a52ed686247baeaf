grainflow_add_plugin(schiller_naumann SOURCES schiller_naumann.cpp INSTALL)
target_include_directories(schiller_naumann PRIVATE ${PROJECT_SOURCE_DIR}/plugins/common/drag_common)
