# The grasp head against its committed weights and the fixture the training script writes.
add_executable(grasp_head_test grasp_head_test.cpp)
target_link_libraries(grasp_head_test PRIVATE grasp_head nlohmann_json::nlohmann_json GTest::gtest
                      GTest::gtest_main)
target_include_directories(grasp_head_test PRIVATE ${PROJECT_SOURCE_DIR}/tests/support)
target_compile_definitions(grasp_head_test PRIVATE
  GRASP_HEAD_MODEL="${PROJECT_SOURCE_DIR}/models/grasp_head/grasp_head.json"
  GRASP_HEAD_FIXTURE="${CMAKE_CURRENT_SOURCE_DIR}/fixture.json")
gtest_discover_tests(grasp_head_test DISCOVERY_TIMEOUT 60)
