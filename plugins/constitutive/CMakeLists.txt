# Constitutive laws (plugin kind "constitutive", core/include/grainflow/constitutive.hpp).
add_subdirectory(almansi)
add_subdirectory(infinitesimal)
add_subdirectory(mu_i)
add_subdirectory(drucker_prager)
