# Drag laws between the air and the grains (plugin kind "drag", core/include/grainflow/drag.hpp).
add_subdirectory(schiller_naumann)
add_subdirectory(stokes)
add_subdirectory(gidaspow)
