# Pure functions of the hand pipeline: always run.
add_executable(hands_unit_tests
  hand_crop_test.cpp
  hand_model_config_test.cpp
  hand_observation_test.cpp
  hand_plausibility_test.cpp
  hand_tracker_test.cpp
  landmark_pooling_test.cpp
  palm_decoding_test.cpp
)
target_link_libraries(hands_unit_tests PRIVATE grasp_hands GTest::gtest GTest::gtest_main)
target_include_directories(hands_unit_tests PRIVATE ${PROJECT_SOURCE_DIR}/tests/support)
gtest_discover_tests(hands_unit_tests DISCOVERY_TIMEOUT 60)

# The real networks on the shared photos. GRASP_MODELS_DIR (tests/CMakeLists.txt) is what
# tools/prepare_default_model.sh fills; each test skips, saying why, when the models or the photos
# are absent.
# gtest_discover_tests splits a semicolon-separated ENVIRONMENT into separate arguments (CMake
# 3.25), so the second variable goes through ENVIRONMENT_MODIFICATION instead.
add_executable(hands_model_tests hand_landmark_classifier_test.cpp hand_search_cost_test.cpp
  hand_video_test.cpp)
target_link_libraries(hands_model_tests PRIVATE grasp_models ZLIB::ZLIB GTest::gtest GTest::gtest_main)
target_include_directories(hands_model_tests PRIVATE ${PROJECT_SOURCE_DIR}/tests/support)
gtest_discover_tests(hands_model_tests DISCOVERY_TIMEOUT 60
  PROPERTIES
    ENVIRONMENT "GRASP_MODELS_DIR=${GRASP_MODELS_DIR}"
    ENVIRONMENT_MODIFICATION "GRASP_SHARED_DIR=set:${PROJECT_SOURCE_DIR}/../shared"
    TIMEOUT 300)
