# Observability (/metrics, request ids), graceful drain, and the crash test of the built binary.
grasp_test(robustness_tests
  SOURCES
    drain_test.cpp
    metrics_test.cpp
    overload_test.cpp
  LIBS grasp_api grasp_models grasp_storage ZLIB::ZLIB)

# SIGKILL during a stream of acknowledged writes, then integrity_check and every write present.
add_test(NAME e2e.crash_recovery
  COMMAND ${PROJECT_SOURCE_DIR}/tests/e2e/crash_test.sh $<TARGET_FILE:grasp-server>
          ${GRASP_TEST_MODELS}/colour)
set_tests_properties(e2e.crash_recovery PROPERTIES TIMEOUT 180 SKIP_RETURN_CODE 77)

# When a fuzz build exists (make fuzz-build, or cmake -DGRASP_FUZZ=ON in build-fuzz), each
# target also runs for a few seconds from its committed corpus.
set(GRASP_FUZZ_BUILD ${PROJECT_SOURCE_DIR}/build-fuzz/fuzz CACHE PATH
    "Directory with the libFuzzer binaries the short fuzz tests run")
foreach(target multipart_fuzz json_fuzz csv_fuzz image_fuzz)
  if(EXISTS ${GRASP_FUZZ_BUILD}/${target})
    add_test(NAME fuzz.${target}
      COMMAND ${PROJECT_SOURCE_DIR}/fuzz/run_fuzzer.sh ${GRASP_FUZZ_BUILD}/${target}
              ${PROJECT_SOURCE_DIR}/fuzz/corpus/${target} 10)
    set_tests_properties(fuzz.${target} PROPERTIES TIMEOUT 120)
  endif()
endforeach()
# The shared helpers (grasp_test adds only this folder's support/).
target_include_directories(robustness_tests PRIVATE ${PROJECT_SOURCE_DIR}/tests/support)
