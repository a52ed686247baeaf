# Observers, the measurements (plugin kind "observer", core/include/grainflow/observer.hpp).
add_subdirectory(hopper)
add_subdirectory(mass_flow)
add_subdirectory(probe)
add_subdirectory(wall_forces)
add_subdirectory(angle_of_repose)
add_subdirectory(deposit)
add_subdirectory(layer_flow)
