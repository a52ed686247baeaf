# libFuzzer targets (GRAINFLOW_FUZZ=ON with clang; tools/fuzz.sh builds and runs them).
foreach(target fuzz_case_parser fuzz_checkpoint)
  add_executable(${target} ${target}.cpp)
  target_link_libraries(${target} PRIVATE grainflow_core)
  target_link_options(${target} PRIVATE -fsanitize=fuzzer)
endforeach()
