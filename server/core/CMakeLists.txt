# The recognition core: taxonomy, fusion, services and the interfaces adapters implement.
# It links no HTTP, SQLite or OpenCV library; the link graph keeps it that way. libcrypto (which
# cpp-httplib links anyway) hashes the annotated images.
add_library(grasp_core STATIC
  affordance.cpp
  affordance_csv.cpp
  annotation.cpp
  affordance_service.cpp
  annotation_evaluation.cpp
  annotation_service.cpp
  error.cpp
  evaluation.cpp
  fusion.cpp
  grasp_taxonomy.cpp
  inference_queue.cpp
  instruction_parser.cpp
  instruction_rules.cpp
  label_studio_service.cpp
  learned_head.cpp
  log.cpp
  name_key.cpp
  number_text.cpp
  object_lookup.cpp
  object_name_resolver.cpp
  prior_service.cpp
  grasp_classifier.cpp
  grasp_segments.cpp
  recognition_service.cpp
  roi.cpp
  serving_model.cpp
  sha256.cpp
  task_verb_resolver.cpp
  softmax_regression.cpp
  training_service.cpp
  model_follower.cpp
  utc_time.cpp
  video_recognition.cpp
  segment_labels.cpp
)
target_include_directories(grasp_core PUBLIC ${CMAKE_CURRENT_SOURCE_DIR})
target_link_libraries(grasp_core PUBLIC Threads::Threads PRIVATE OpenSSL::Crypto)
