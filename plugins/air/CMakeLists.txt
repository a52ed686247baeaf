# Air solvers (plugin kind "air", core/include/grainflow/air.hpp).
add_subdirectory(projection)
