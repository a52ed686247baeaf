grainflow_add_plugin(mirror_walls SOURCES mirror_walls.cpp LIBRARIES fmt::fmt INSTALL)
