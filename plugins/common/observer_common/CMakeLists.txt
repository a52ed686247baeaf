# Code shared by the observer plugins (free-surface profiles, flow rates over a window).
# Not a plugin itself.
add_library(grainflow_observer_common STATIC surface.cpp)
target_link_libraries(grainflow_observer_common PUBLIC grainflow_sdk)
target_include_directories(grainflow_observer_common PUBLIC ${CMAKE_CURRENT_SOURCE_DIR})
set_target_properties(grainflow_observer_common PROPERTIES
  CXX_VISIBILITY_PRESET hidden VISIBILITY_INLINES_HIDDEN ON POSITION_INDEPENDENT_CODE ON)
