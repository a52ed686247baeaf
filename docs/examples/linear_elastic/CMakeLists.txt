# An out-of-tree grainflow plugin: build it against an installed grainflow
# (docs/plugin-guide.md, "Build and run it"):
#   cmake -S . -B build -DCMAKE_PREFIX_PATH=/path/to/grainflow/install
#   cmake --build build
cmake_minimum_required(VERSION 3.22)
project(linear_elastic_plugin LANGUAGES CXX)
find_package(grainflow REQUIRED)
grainflow_add_plugin(linear_elastic SOURCES linear_elastic.cpp)
