# libFuzzer targets (-DJAMDEM_FUZZ=ON with clang): each reads what a user or
# a crashed run may hand jamdem, and must refuse it with jamdem's own error.
# Run one with its committed corpus as .ci/run does:
#   build-fuzz/tests/fuzz/fuzz_profile -max_total_time=60 NEW_DIR tests/fuzz/corpus/profile
foreach(target profile checkpoint)
  add_executable(fuzz_${target} fuzz_${target}.cpp)
  target_link_libraries(fuzz_${target} PRIVATE jamdem_core)
  target_link_options(fuzz_${target} PRIVATE -fsanitize=fuzzer)
endforeach()
