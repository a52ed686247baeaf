# The paper's empirical constitutive relations (Eq 1-14), shared by the strain-measure
# plugins "almansi" and "infinitesimal". Not a plugin itself.
add_library(grainflow_empirical_relations STATIC empirical_relations.cpp)
target_link_libraries(grainflow_empirical_relations PUBLIC grainflow_sdk)
target_include_directories(grainflow_empirical_relations PUBLIC ${CMAKE_CURRENT_SOURCE_DIR})
set_target_properties(grainflow_empirical_relations PROPERTIES
  CXX_VISIBILITY_PRESET hidden VISIBILITY_INLINES_HIDDEN ON POSITION_INDEPENDENT_CODE ON)
