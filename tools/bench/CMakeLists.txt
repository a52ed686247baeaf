# grainflow-bench: milliseconds per time step and the share of each stage.
add_executable(grainflow-bench bench_step.cpp)
target_link_libraries(grainflow-bench PRIVATE grainflow_core CLI11::CLI11)

# grainflow-memory-streams: separate arrays against interleaved rows, in and out of the caches.
add_executable(grainflow-memory-streams memory_streams.cpp)
