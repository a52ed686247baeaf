grainflow_add_plugin(mu_i SOURCES mu_i.cpp LIBRARIES grainflow_elastoplastic fmt::fmt INSTALL)
