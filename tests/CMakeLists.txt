find_package(GTest REQUIRED)
find_package(ZLIB REQUIRED)  # test_images.h builds PNG files by hand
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

# A C++ test sits at its source file's path under tests/ (tests/server/core/fusion_test.cpp tests
# server/core/fusion.cpp); api/api_*_test.cpp run the HTTP API in-process. One executable per layer;
# each links only what the layer under test needs.
function(grasp_test name)
  cmake_parse_arguments(ARG "POSTGRES" "" "SOURCES;LIBS" ${ARGN})
  add_executable(${name} ${ARG_SOURCES})
  target_include_directories(${name} PRIVATE ${PROJECT_SOURCE_DIR}/tests/support)
  # ZLIB: test_images.h checksums the PNG chunks it builds by hand.
  target_link_libraries(${name} PRIVATE ${ARG_LIBS} ZLIB::ZLIB GTest::gtest GTest::gtest_main)
  target_compile_definitions(${name} PRIVATE
    GRASP_TEST_MODEL_DIR="${GRASP_TEST_MODELS}/colour"
    GRASP_TEST_SOFTMAX_MODEL_DIR="${GRASP_TEST_MODELS}/colour-softmax"
    GRASP_SHARED_DIR="${GRASP_SHARED_DIR}"
    GRASP_SOURCE_DIR="${PROJECT_SOURCE_DIR}")
  add_dependencies(${name} grasp_test_models)
  if(ARG_POSTGRES)
    # Its PostgreSQL cases run on the cluster the `postgres` fixture starts, and skip without it.
    # NO_PRETTY_VALUES: the back end is in the test's name (/sqlite, /postgres) already.
    gtest_discover_tests(${name} DISCOVERY_TIMEOUT 60 NO_PRETTY_VALUES
      PROPERTIES FIXTURES_REQUIRED postgres ENVIRONMENT GRASP_TEST_POSTGRES=${GRASP_TEST_POSTGRES})
  else()
    gtest_discover_tests(${name} DISCOVERY_TIMEOUT 60)
  endif()
endfunction()

# A throwaway PostgreSQL cluster for the tests that run the store on both back ends: started once
# before them, stopped after (tests/support/postgres_cluster.sh). Without PostgreSQL's server the
# start writes why, and those tests skip with it.
set(GRASP_TEST_POSTGRES ${CMAKE_BINARY_DIR}/postgres)
add_test(NAME postgres_cluster_start
  COMMAND ${PROJECT_SOURCE_DIR}/tests/support/postgres_cluster.sh start ${GRASP_TEST_POSTGRES})
add_test(NAME postgres_cluster_stop
  COMMAND ${PROJECT_SOURCE_DIR}/tests/support/postgres_cluster.sh stop ${GRASP_TEST_POSTGRES})
set_tests_properties(postgres_cluster_start PROPERTIES FIXTURES_SETUP postgres)
set_tests_properties(postgres_cluster_stop PROPERTIES FIXTURES_CLEANUP postgres)

grasp_test(core_tests
  SOURCES
    server/core/affordance_csv_test.cpp
    server/core/affordance_test.cpp
    server/core/evaluation_test.cpp
    server/core/fusion_test.cpp
    server/core/grasp_segments_test.cpp
    server/core/grasp_taxonomy_test.cpp
    server/core/inference_queue_test.cpp
    server/core/learned_head_test.cpp
    server/core/number_text_test.cpp
    server/core/log_test.cpp
    server/core/recognition_service_test.cpp
    server/core/roi_test.cpp
    server/core/serving_model_test.cpp
    server/core/model_follower_test.cpp
    server/core/sha256_test.cpp
    server/core/softmax_regression_test.cpp
    server/core/utc_time_test.cpp
    server/core/video_recognition_test.cpp
    server/config_test.cpp
    server/config_label_studio_test.cpp
  LIBS grasp_core grasp_config nlohmann_json::nlohmann_json)
# The grasp types the training scripts read, which grasp_taxonomy_test holds to the C++ table.
target_compile_definitions(core_tests PRIVATE
  GRASP_TYPES_JSON="${PROJECT_SOURCE_DIR}/tools/grasp_types.json")

# The services that are tested against the real SQLite repositories.
grasp_test(core_storage_tests
  SOURCES
    server/core/affordance_service_test.cpp
    server/core/label_studio_service_test.cpp
    server/core/training_service_test.cpp
  LIBS grasp_core grasp_storage)

# The name resolver with a fake lexicon, and the WordNet adapter on a database the test writes and
# on Debian's wordnet-base when it is installed (those tests skip, and say why, when it is not).
grasp_test(lexicon_tests
  SOURCES
    server/core/object_name_resolver_test.cpp
    server/lexicon/wordnet_lexicon_test.cpp
  LIBS grasp_lexicon grasp_storage)

# The instruction parser with a fake lexicon, and on the written instruction set with the seed
# database and Debian's WordNet (that test skips, and says why, when WordNet is not installed);
# the task-conditioned fusion on a generated demonstration set.
grasp_test(instruction_tests
  SOURCES
    server/core/instruction_parser_test.cpp
    server/core/instruction_set_test.cpp
    server/core/task_fusion_test.cpp
    server/core/task_verb_resolver_test.cpp
  LIBS grasp_lexicon grasp_storage)

grasp_test(storage_tests
  SOURCES
    storage/affordance_read_cache_test.cpp
    storage/reference_csv_test.cpp
    storage/sql_affordance_repository_test.cpp
    storage/sql_annotation_repository_test.cpp
    storage/sqlite_connection_test.cpp
    storage/sqlite_statement_test.cpp
  LIBS grasp_storage SQLite::SQLite3 PkgConfig::LIBPQ nlohmann_json::nlohmann_json
  POSTGRES)

grasp_test(vision_tests
  SOURCES
    server/vision/dnn_image_classifier_test.cpp
    server/vision/image_decoder_test.cpp
    server/vision/opencv_errors_test.cpp
    server/vision/model_metadata_test.cpp
    server/vision/preprocessing_test.cpp
    server/vision/video_frames_test.cpp
  LIBS grasp_vision grasp_models JPEG::JPEG)
add_subdirectory(server/vision/hands)
add_subdirectory(server/vision/grasp_head)

grasp_test(api_tests
  SOURCES
    api/access_control_test.cpp
    api/api_auth_test.cpp
    api/api_drain_test.cpp
    api/api_errors_test.cpp
    api/api_label_studio_test.cpp
    api/api_learning_test.cpp
    api/api_metrics_test.cpp
    api/api_objects_test.cpp
    api/api_oip_test.cpp
    api/api_overload_test.cpp
    api/api_recognize_test.cpp
    api/api_security_test.cpp
    api/api_tasks_test.cpp
    api/codec_test.cpp
    api/label_config_test.cpp
    api/label_studio_fetcher_test.cpp
    api/oip_codec_test.cpp
    api/openapi_conformance_test.cpp
    api/openapi_test.cpp
    api/request_framing_test.cpp
    api/static_files_test.cpp
  LIBS grasp_app)
# Label Studio's requests as its clients send them (protocols/fixtures/README.md).
target_compile_definitions(api_tests PRIVATE
  GRASP_PROTOCOL_FIXTURES="${CMAKE_CURRENT_SOURCE_DIR}/protocols/fixtures")

# POST /v1/recognize/video on the default model and the shared photos; skips without them.
grasp_test(api_video_tests SOURCES api/api_video_test.cpp LIBS grasp_app)
target_include_directories(api_video_tests PRIVATE ${CMAKE_CURRENT_SOURCE_DIR}/server/vision/hands)
# Where the test looks when GRASP_MODELS_DIR is unset (as hands_model_tests are given it).
target_compile_definitions(api_video_tests PRIVATE GRASP_BUILD_MODELS_DIR="${GRASP_MODELS_DIR}")

# The MediaPipe conversions against the shared reference files; skips without them.
add_executable(converted_models_test converted_models_test.cpp)
target_link_libraries(converted_models_test PRIVATE ${OpenCV_LIBS} GTest::gtest GTest::gtest_main)
target_include_directories(converted_models_test SYSTEM PRIVATE ${OpenCV_INCLUDE_DIRS})
target_include_directories(converted_models_test PRIVATE ${PROJECT_SOURCE_DIR}/tests/support)
# One variable per property: gtest_discover_tests splits a ';' inside a property value.
gtest_discover_tests(converted_models_test DISCOVERY_TIMEOUT 60
  PROPERTIES
    ENVIRONMENT "GRASP_CONVERTED_DIR=${GRASP_MODELS_DIR}/mediapipe"
    ENVIRONMENT_MODIFICATION "GRASP_SHARED_DIR=set:${GRASP_SHARED_DIR}")

# A script that starts the built binary as a user starts it, with the test model (and ARGN);
# it exits 77, ctest's skip, when the model or curl is missing.
function(grasp_binary_test name script timeout)
  add_test(NAME ${name}
    COMMAND ${CMAKE_CURRENT_SOURCE_DIR}/${script} $<TARGET_FILE:grasp-server>
            ${GRASP_TEST_MODELS}/colour ${ARGN})
  set_tests_properties(${name} PROPERTIES TIMEOUT ${timeout} SKIP_RETURN_CODE 77)
endfunction()

grasp_binary_test(e2e.server_binary e2e/server_binary_test.sh 120)
grasp_binary_test(e2e.json_logs e2e/json_logs_test.sh 120)
grasp_binary_test(e2e.corrupt_db e2e/corrupt_db_test.sh 120)
# SIGKILL during a stream of acknowledged writes, then integrity_check and every write present.
grasp_binary_test(e2e.crash_recovery e2e/crash_test.sh 180)
grasp_binary_test(e2e.evaluate_cli e2e/evaluate_cli_test.sh 120)
# docker/compose.yaml, deploy/kubernetes/ and deploy/nginx/replicas.conf against the built server's
# flags and nginx -t (no container engine or cluster runs here).
add_test(NAME deploy.deployment_files
  COMMAND /usr/bin/python3 ${CMAKE_CURRENT_SOURCE_DIR}/deploy/deployment_files_test.py
          $<TARGET_FILE:grasp-server> ${PROJECT_SOURCE_DIR})
# Three replicas on the fixture's PostgreSQL behind nginx: edits seen across them, one SIGKILLed
# during a stream of writes through the balancer, no acknowledged write lost.
grasp_binary_test(e2e.replicas e2e/replicas_test.sh 240)
set_tests_properties(e2e.replicas PROPERTIES FIXTURES_REQUIRED postgres
  ENVIRONMENT GRASP_TEST_POSTGRES=${GRASP_TEST_POSTGRES})
# A video through the one-shot command and the server, with the default model (skips without it
# or the shared photos); make_test_video writes the clips it sends.
add_executable(make_test_video e2e/make_test_video.cpp)
target_link_libraries(make_test_video PRIVATE ${OpenCV_LIBS})
target_include_directories(make_test_video PRIVATE ${PROJECT_SOURCE_DIR}/tests/support)
target_include_directories(make_test_video SYSTEM PRIVATE ${OpenCV_INCLUDE_DIRS})
add_test(NAME e2e.video
  COMMAND ${CMAKE_CURRENT_SOURCE_DIR}/e2e/video_test.sh $<TARGET_FILE:grasp-server>
          $<TARGET_FILE:make_test_video> ${GRASP_MODELS_DIR} ${GRASP_SHARED_DIR})
set_tests_properties(e2e.video PROPERTIES TIMEOUT 180 SKIP_RETURN_CODE 77)

# Not in the sanitized build: these drive Node and Chromium (web) or train with torch (cnn) against
# a server the e2e, API and vision tests already run sanitized; under ASan they would add minutes
# of browser and training time and no code of ours that those tests do not reach.
if(NOT (GRASP_SANITIZE OR GRASP_FUZZ))
  add_subdirectory(web)
  add_subdirectory(cnn)
endif()
add_subdirectory(protocols)
add_subdirectory(security)
add_subdirectory(eval)
