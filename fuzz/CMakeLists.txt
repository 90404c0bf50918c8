# libFuzzer targets (clang; -DGRASP_FUZZ=ON adds -fsanitize=fuzzer-no-link,address,undefined to
# everything). Each target's seeds are in corpus/<target>/; `make fuzz` runs each for a bounded time.
# Each is also a test, fuzz.<target>: a short run from its seeds that fails on any crash, leak,
# timeout or sanitizer report, so `make test` (and CI) fuzzes every change a little.
set(GRASP_FUZZ_TEST_SECONDS 20 CACHE STRING "How long each fuzz.* test fuzzes")

function(grasp_fuzzer name source)
  add_executable(${name} ${source})
  target_link_libraries(${name} PRIVATE ${ARGN})
  target_link_options(${name} PRIVATE -fsanitize=fuzzer)
  if(BUILD_TESTING)
    add_test(NAME fuzz.${name}
      COMMAND ${CMAKE_CURRENT_SOURCE_DIR}/run_fuzzer.sh $<TARGET_FILE:${name}>
              ${CMAKE_CURRENT_SOURCE_DIR}/corpus/${name} ${GRASP_FUZZ_TEST_SECONDS})
    # libFuzzer's own bound is the run's; the margin covers loading the seeds on a busy machine.
    math(EXPR timeout "${GRASP_FUZZ_TEST_SECONDS} + 120")
    set_tests_properties(fuzz.${name} PROPERTIES TIMEOUT ${timeout} LABELS fuzz)
  endif()
endfunction()

grasp_fuzzer(multipart_fuzz recognize_request_fuzz.cpp grasp_api)
grasp_fuzzer(json_fuzz json_body_fuzz.cpp grasp_api)
grasp_fuzzer(csv_fuzz affordance_csv_fuzz.cpp grasp_core)
grasp_fuzzer(image_fuzz image_decoder_fuzz.cpp grasp_vision)
grasp_fuzzer(framing_fuzz request_framing_fuzz.cpp grasp_api)
