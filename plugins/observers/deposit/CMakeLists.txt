grainflow_add_plugin(deposit SOURCES deposit.cpp LIBRARIES grainflow_observer_common fmt::fmt INSTALL)
