grainflow_add_plugin(mass_flow SOURCES mass_flow.cpp LIBRARIES grainflow_observer_common fmt::fmt OpenMP::OpenMP_CXX INSTALL)
