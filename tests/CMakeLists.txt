find_package(GTest REQUIRED)
find_package(ZLIB REQUIRED)  # the image tests build PNG files by hand
include(GoogleTest)

# The tiny networks the vision, API and end-to-end tests run (tools/make_test_model.py), built
# with Debian's python3-onnx. Without it the tests that need them skip, and say why.
set(GRASP_TEST_MODELS ${CMAKE_BINARY_DIR}/test-models)
set(GRASP_SHARED_DIR ${PROJECT_SOURCE_DIR}/../shared)
# The MediaPipe models `make models` prepares; the sanitized build reads the normal build's
# rather than converting them again.
set(GRASP_MODELS_DIR ${PROJECT_BINARY_DIR}/models CACHE PATH
    "Where tools/prepare_default_model.sh wrote the models the hand and conversion tests run")
execute_process(COMMAND /usr/bin/python3 -c "import onnx, numpy"
                RESULT_VARIABLE GRASP_HAVE_PYTHON_ONNX OUTPUT_QUIET ERROR_QUIET)
if(GRASP_HAVE_PYTHON_ONNX EQUAL 0)
  set(make_model ${PROJECT_SOURCE_DIR}/tools/make_test_model.py)
  add_custom_command(
    OUTPUT ${GRASP_TEST_MODELS}/colour/model.onnx ${GRASP_TEST_MODELS}/colour/model.json
    COMMAND /usr/bin/python3 ${make_model} ${GRASP_TEST_MODELS}/colour
    DEPENDS ${make_model}
    COMMENT "Writing the colour test model")
  add_custom_command(
    OUTPUT ${GRASP_TEST_MODELS}/colour-softmax/model.onnx
           ${GRASP_TEST_MODELS}/colour-softmax/model.json
    COMMAND /usr/bin/python3 ${make_model} ${GRASP_TEST_MODELS}/colour-softmax --softmax
            --name colour-softmax-test-model
    DEPENDS ${make_model}
    COMMENT "Writing the colour-softmax test model")
  add_custom_target(grasp_test_models ALL
    DEPENDS ${GRASP_TEST_MODELS}/colour/model.onnx ${GRASP_TEST_MODELS}/colour-softmax/model.onnx)
else()
  message(WARNING "/usr/bin/python3 lacks onnx or numpy (apt-get install python3-onnx): "
                  "the tests that run the test model will skip")
  add_custom_target(grasp_test_models)
endif()

# One executable per layer; each links only what the layer under test needs.
function(grasp_test name)
  cmake_parse_arguments(ARG "" "" "SOURCES;LIBS" ${ARGN})
  add_executable(${name} ${ARG_SOURCES})
  target_include_directories(${name} PRIVATE ${CMAKE_CURRENT_SOURCE_DIR}/support)
  target_link_libraries(${name} PRIVATE ${ARG_LIBS} GTest::gtest GTest::gtest_main)
  target_compile_definitions(${name} PRIVATE
    GRASP_TEST_MODEL_DIR="${GRASP_TEST_MODELS}/colour"
    GRASP_TEST_SOFTMAX_MODEL_DIR="${GRASP_TEST_MODELS}/colour-softmax"
    GRASP_SHARED_DIR="${GRASP_SHARED_DIR}")
  add_dependencies(${name} grasp_test_models)
  gtest_discover_tests(${name} DISCOVERY_TIMEOUT 60)
endfunction()

grasp_test(core_tests
  SOURCES
    core/affordance_csv_test.cpp
    core/affordance_test.cpp
    core/config_test.cpp
    core/fusion_test.cpp
    core/grasp_taxonomy_test.cpp
    core/inference_queue_test.cpp
    core/log_test.cpp
    core/recognition_service_test.cpp
    core/roi_test.cpp
    core/serving_model_test.cpp
  LIBS grasp_core grasp_config)

grasp_test(storage_tests
  SOURCES
    storage/affordance_read_cache_test.cpp
    storage/affordance_service_test.cpp
    storage/reference_csv_test.cpp
    storage/sqlite_affordance_repository_test.cpp
    storage/sqlite_connection_test.cpp
    storage/sqlite_statement_test.cpp
  LIBS grasp_storage SQLite::SQLite3)

grasp_test(vision_tests
  SOURCES
    vision/dnn_image_classifier_test.cpp
    vision/image_decoder_test.cpp
    vision/opencv_errors_test.cpp
    vision/model_metadata_test.cpp
    vision/preprocessing_test.cpp
  LIBS grasp_vision grasp_models ZLIB::ZLIB JPEG::JPEG)

grasp_test(api_tests
  SOURCES
    api/api_auth_test.cpp
    api/api_errors_test.cpp
    api/api_objects_test.cpp
    api/api_recognize_test.cpp
    api/codec_test.cpp
    api/request_framing_test.cpp
  LIBS grasp_app)

# The MediaPipe conversions against the shared reference files; skips without them.
add_executable(converted_models_test converted_models_test.cpp)
target_link_libraries(converted_models_test PRIVATE ${OpenCV_LIBS} GTest::gtest GTest::gtest_main)
target_include_directories(converted_models_test SYSTEM PRIVATE ${OpenCV_INCLUDE_DIRS})
# One variable per property: gtest_discover_tests splits a ';' inside a property value.
gtest_discover_tests(converted_models_test DISCOVERY_TIMEOUT 60
  PROPERTIES
    ENVIRONMENT "GRASP_CONVERTED_DIR=${GRASP_MODELS_DIR}/mediapipe"
    ENVIRONMENT_MODIFICATION "GRASP_SHARED_DIR=set:${GRASP_SHARED_DIR}")

# The built binary, started as a user starts it.
add_test(NAME e2e.server_binary
  COMMAND ${CMAKE_CURRENT_SOURCE_DIR}/e2e/server_binary_test.sh $<TARGET_FILE:grasp-server>
          ${GRASP_TEST_MODELS}/colour)
set_tests_properties(e2e.server_binary PROPERTIES TIMEOUT 120 SKIP_RETURN_CODE 77)
add_test(NAME e2e.json_logs
  COMMAND ${CMAKE_CURRENT_SOURCE_DIR}/e2e/json_logs_test.sh $<TARGET_FILE:grasp-server>
          ${GRASP_TEST_MODELS}/colour)
set_tests_properties(e2e.json_logs PROPERTIES TIMEOUT 120 SKIP_RETURN_CODE 77)
add_test(NAME e2e.corrupt_db
  COMMAND ${CMAKE_CURRENT_SOURCE_DIR}/e2e/corrupt_db_test.sh $<TARGET_FILE:grasp-server>
          ${GRASP_TEST_MODELS}/colour)
set_tests_properties(e2e.corrupt_db PROPERTIES TIMEOUT 120 SKIP_RETURN_CODE 77)

if(EXISTS ${CMAKE_CURRENT_SOURCE_DIR}/hands/CMakeLists.txt)
  add_subdirectory(hands)
endif()
if(EXISTS ${CMAKE_CURRENT_SOURCE_DIR}/grasp_head/CMakeLists.txt)
  add_subdirectory(grasp_head)
endif()
if(EXISTS ${CMAKE_CURRENT_SOURCE_DIR}/lexicon/CMakeLists.txt)
  add_subdirectory(lexicon)
endif()
# Not in the sanitized build: these drive Node and Chromium (web) or train with torch (cnn) against
# a server the e2e, API and vision tests already run sanitized; under ASan they would add minutes
# of browser and training time and no code of ours that those tests do not reach.
if(EXISTS ${CMAKE_CURRENT_SOURCE_DIR}/web/CMakeLists.txt AND NOT (GRASP_SANITIZE OR GRASP_FUZZ))
  add_subdirectory(web)
endif()
if(EXISTS ${CMAKE_CURRENT_SOURCE_DIR}/cnn/CMakeLists.txt AND NOT (GRASP_SANITIZE OR GRASP_FUZZ))
  add_subdirectory(cnn)
endif()
if(EXISTS ${CMAKE_CURRENT_SOURCE_DIR}/protocols/CMakeLists.txt)
  add_subdirectory(protocols)
endif()
if(EXISTS ${CMAKE_CURRENT_SOURCE_DIR}/security/CMakeLists.txt)
  add_subdirectory(security)
endif()
if(EXISTS ${CMAKE_CURRENT_SOURCE_DIR}/robustness/CMakeLists.txt)
  add_subdirectory(robustness)
endif()
if(EXISTS ${CMAKE_CURRENT_SOURCE_DIR}/eval/CMakeLists.txt)
  add_subdirectory(eval)
endif()

# Learning from annotations: the pure pieces, the stores, and the loop over HTTP.
grasp_test(learning_tests
  SOURCES
    learning/annotation_store_test.cpp
    learning/evaluation_test.cpp
    learning/learning_api_test.cpp
    learning/softmax_regression_test.cpp
  LIBS grasp_app)

add_test(NAME e2e.evaluate_cli
  COMMAND ${CMAKE_CURRENT_SOURCE_DIR}/e2e/evaluate_cli_test.sh $<TARGET_FILE:grasp-server>
          ${GRASP_TEST_MODELS}/colour)
set_tests_properties(e2e.evaluate_cli PROPERTIES TIMEOUT 120 SKIP_RETURN_CODE 77)
