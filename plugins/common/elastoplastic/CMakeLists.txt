# Finite-strain elasto-plasticity shared by the conventional granular laws "mu_i" and
# "drucker_prager": Hencky elasticity on the elastic left Cauchy-Green tensor, the return in
# (p, sqrt J2), and the separation below a critical packing. Not a plugin itself.
add_library(grainflow_elastoplastic STATIC elastoplastic.cpp)
target_link_libraries(grainflow_elastoplastic PUBLIC grainflow_sdk)
target_include_directories(grainflow_elastoplastic PUBLIC ${CMAKE_CURRENT_SOURCE_DIR})
set_target_properties(grainflow_elastoplastic PROPERTIES
  CXX_VISIBILITY_PRESET hidden VISIBILITY_INLINES_HIDDEN ON POSITION_INDEPENDENT_CODE ON)
