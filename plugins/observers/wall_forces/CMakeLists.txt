grainflow_add_plugin(wall_forces SOURCES wall_forces.cpp LIBRARIES fmt::fmt INSTALL)
