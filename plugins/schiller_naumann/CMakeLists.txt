grainflow_add_plugin(schiller_naumann SOURCES schiller_naumann.cpp INSTALL)
target_include_directories(schiller_naumann PRIVATE ${CMAKE_CURRENT_SOURCE_DIR}/../drag_common)
