# An out-of-tree grainflow observer: build it against an installed grainflow
# (docs/plugin-guide.md, "Build and run it"):
#   cmake -S . -B build -DCMAKE_PREFIX_PATH=/path/to/grainflow/install
#   cmake --build build
cmake_minimum_required(VERSION 3.22)
project(centre_of_mass_observer LANGUAGES CXX)
find_package(grainflow REQUIRED)
grainflow_add_plugin(centre_of_mass SOURCES centre_of_mass.cpp)
