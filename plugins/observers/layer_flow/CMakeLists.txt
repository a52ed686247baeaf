grainflow_add_plugin(layer_flow SOURCES layer_flow.cpp LIBRARIES fmt::fmt INSTALL)
