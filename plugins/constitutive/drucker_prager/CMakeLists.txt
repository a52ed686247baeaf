grainflow_add_plugin(drucker_prager SOURCES drucker_prager.cpp LIBRARIES grainflow_elastoplastic fmt::fmt INSTALL)
