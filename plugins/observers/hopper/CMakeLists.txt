grainflow_add_plugin(hopper SOURCES hopper.cpp LIBRARIES grainflow_observer_common fmt::fmt OpenMP::OpenMP_CXX INSTALL)
