# libFuzzer harnesses (STIFFMAP_FUZZ=ON, clang only; run them with scripts/fuzz).
foreach(harness fuzz_config fuzz_set fuzz_map_csv)
  add_executable(${harness} ${harness}.cpp)
  target_link_libraries(${harness} PRIVATE io stiffmap_warnings)
  target_compile_options(${harness} PRIVATE ${STIFFMAP_FUZZ_FLAGS})
  target_link_options(${harness} PRIVATE -fsanitize=fuzzer)
endforeach()
