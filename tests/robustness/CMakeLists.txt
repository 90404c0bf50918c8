# Observability (/metrics, request ids), graceful drain, and the crash test of the built binary.
grasp_test(robustness_tests
  SOURCES
    drain_test.cpp
    metrics_test.cpp
    overload_test.cpp
  LIBS grasp_app ZLIB::ZLIB)

# SIGKILL during a stream of acknowledged writes, then integrity_check and every write present.
add_test(NAME e2e.crash_recovery
  COMMAND ${PROJECT_SOURCE_DIR}/tests/e2e/crash_test.sh $<TARGET_FILE:grasp-server>
          ${GRASP_TEST_MODELS}/colour)
set_tests_properties(e2e.crash_recovery PROPERTIES TIMEOUT 180 SKIP_RETURN_CODE 77)
# The shared helpers (grasp_test adds only this folder's support/).
target_include_directories(robustness_tests PRIVATE ${PROJECT_SOURCE_DIR}/tests/support)
