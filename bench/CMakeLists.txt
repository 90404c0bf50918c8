# Latency of the hand pipeline on the shared photo; needs the models that
# tools/prepare_default_model.sh writes into ${PROJECT_BINARY_DIR}/models.
add_executable(hand_pipeline_bench hand_pipeline_bench.cpp)
target_link_libraries(hand_pipeline_bench PRIVATE grasp_hands benchmark::benchmark)
# benchmark_frames.h: the inputs, made as the tests of their costs make them.
target_include_directories(hand_pipeline_bench PRIVATE ${PROJECT_SOURCE_DIR}/tests/support)
target_compile_definitions(hand_pipeline_bench PRIVATE
  GRASP_DEFAULT_MODELS_DIR="${PROJECT_BINARY_DIR}/models"
  GRASP_DEFAULT_SHARED_DIR="${PROJECT_SOURCE_DIR}/../shared")

# The measurements behind the hand tracker's shortcuts (not a benchmark: counts and distances).
add_executable(hand_look_survey hand_look_survey.cpp)
target_link_libraries(hand_look_survey PRIVATE grasp_hands)
target_include_directories(hand_look_survey PRIVATE ${PROJECT_SOURCE_DIR}/tests/support)
target_compile_definitions(hand_look_survey PRIVATE
  GRASP_DEFAULT_MODELS_DIR="${PROJECT_BINARY_DIR}/models"
  GRASP_DEFAULT_SHARED_DIR="${PROJECT_SOURCE_DIR}/../shared")

# The HTTP benchmark's load generator (bench/run_http_bench.sh): one epoll thread on raw sockets.
add_executable(http_load http_load.cpp load_driver.cpp canned_server.cpp)
target_link_libraries(http_load PRIVATE Threads::Threads nlohmann_json::nlohmann_json)

# POST /v1/recognize/video on a 640x480 30 fps clip: frames/s against real time, a tracked
# frame's cost against one landmark forward, and palm forwards on tracked frames.
add_executable(video_bench video_bench.cpp)
target_link_libraries(video_bench PRIVATE grasp_app)
target_include_directories(video_bench PRIVATE ${PROJECT_SOURCE_DIR}/tests/support)
target_compile_definitions(video_bench PRIVATE
  GRASP_DEFAULT_MODELS_DIR="${PROJECT_BINARY_DIR}/models"
  GRASP_DEFAULT_SHARED_DIR="${PROJECT_SOURCE_DIR}/../shared")
