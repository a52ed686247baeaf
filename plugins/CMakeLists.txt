# One folder per model; each folder with a CMakeLists.txt is built.
add_subdirectory(empirical_relations)
add_subdirectory(almansi)
add_subdirectory(infinitesimal)
add_subdirectory(mirror_walls)
