grainflow_add_plugin(probe SOURCES probe.cpp LIBRARIES fmt::fmt INSTALL)
