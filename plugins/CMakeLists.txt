# One folder per model; each folder with a CMakeLists.txt is built.
add_subdirectory(empirical_relations)
add_subdirectory(almansi)
add_subdirectory(infinitesimal)
add_subdirectory(mirror_walls)
add_subdirectory(projection)
add_subdirectory(schiller_naumann)
add_subdirectory(stokes)
add_subdirectory(gidaspow)
