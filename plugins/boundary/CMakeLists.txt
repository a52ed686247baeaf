# Boundary treatments (plugin kind "boundary", core/include/grainflow/boundary.hpp).
add_subdirectory(mirror_walls)
