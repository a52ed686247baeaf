grainflow_add_plugin(gidaspow SOURCES gidaspow.cpp INSTALL)
