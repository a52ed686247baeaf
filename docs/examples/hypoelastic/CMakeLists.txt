# An out-of-tree grainflow plugin, a law in rate form: build it against an installed grainflow
# (docs/plugin-guide.md, "Build and run it"):
#   cmake -S . -B build -DCMAKE_PREFIX_PATH=/path/to/grainflow/install
#   cmake --build build
cmake_minimum_required(VERSION 3.22)
project(hypoelastic_plugin LANGUAGES CXX)
find_package(grainflow REQUIRED)
grainflow_add_plugin(hypoelastic SOURCES hypoelastic.cpp)
