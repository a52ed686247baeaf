# The fuzz targets of the readers. Each target's LLVMFuzzerTestOneInput is built twice:
# - GRAINFLOW_FUZZ=ON (clang): linked with libFuzzer, to fuzz (tools/fuzz.sh);
# - BUILD_TESTING (the normal build, any compiler): linked with replay_main.cpp as
#   <target>_replay, and the ctest fuzz_corpus_<reader> (case_parser, checkpoint) runs every
#   input of the saved corpus tests/fuzz/corpus/<target>/ through it, so that a reader that
#   regresses on an input the fuzzer once found interesting fails the suite (issue 36, item 6).
#   No sanitizer there: a crash or an exception the target does not catch is what fails.
foreach(target fuzz_case_parser fuzz_checkpoint)
  if(GRAINFLOW_FUZZ)
    add_executable(${target} ${target}.cpp)
    target_link_libraries(${target} PRIVATE grainflow_core)
    target_link_options(${target} PRIVATE -fsanitize=fuzzer)
  endif()
  if(BUILD_TESTING)
    add_executable(${target}_replay ${target}.cpp replay_main.cpp)
    target_link_libraries(${target}_replay PRIVATE grainflow_core)
    target_compile_options(${target}_replay PRIVATE -Wall -Wextra)
    string(REPLACE "fuzz_" "fuzz_corpus_" test_name ${target})
    add_test(NAME ${test_name} COMMAND ${target}_replay ${CMAKE_CURRENT_SOURCE_DIR}/corpus/${target})
    set_tests_properties(${test_name} PROPERTIES TIMEOUT 120 ENVIRONMENT OMP_NUM_THREADS=1)
  endif()
endforeach()
