# The plugins by kind, one folder per model (as LAMMPS groups styles in packages and
# OpenFOAM its models under their kind); common/ holds the helper libraries several plugins
# share, which are not plugins themselves. Each kind's folder lists its models.
add_subdirectory(common)
add_subdirectory(constitutive)
add_subdirectory(boundary)
add_subdirectory(drag)
add_subdirectory(air)
add_subdirectory(observers)
