# libFuzzer targets (clang only). The corpus is also replayed as a normal
# test under any compiler: tests/hardware/test_fuzz_corpus.cpp.
option(ROTAHRS_FUZZ "Build the libFuzzer targets (needs clang)" OFF)
if(ROTAHRS_FUZZ OR CMAKE_CXX_COMPILER_ID STREQUAL "Clang")
  if(NOT CMAKE_CXX_COMPILER_ID STREQUAL "Clang")
    message(FATAL_ERROR "ROTAHRS_FUZZ needs clang (CC=clang CXX=clang++)")
  endif()
  # The reader's own sources, compiled here so they carry the fuzzer's
  # coverage instrumentation (the library itself is built without it).
  get_target_property(record_sources rotahrs_record SOURCES)
  get_target_property(record_dir rotahrs_record SOURCE_DIR)
  list(TRANSFORM record_sources PREPEND "${record_dir}/")
  add_executable(fuzz_log_reader fuzz_log_reader.cpp ${record_sources})
  target_compile_options(fuzz_log_reader PRIVATE -fsanitize=fuzzer,address,undefined)
  target_link_options(fuzz_log_reader PRIVATE -fsanitize=fuzzer,address,undefined)
  # Whatever the record library links (the estimator, for replay), minus the
  # library itself, whose sources are compiled in above.
  get_target_property(record_libs rotahrs_record LINK_LIBRARIES)
  target_link_libraries(fuzz_log_reader PRIVATE ${record_libs})
endif()
