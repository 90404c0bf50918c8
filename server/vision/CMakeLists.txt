# The OpenCV adapter: image decoding, preprocessing and the classifiers behind GraspClassifier.
add_library(grasp_vision STATIC
  jpeg_frames.cpp
  dnn_image_classifier.cpp
  image_decoder.cpp
  jpeg_decoder.cpp
  model_metadata.cpp
  net_pool.cpp
  opencv_errors.cpp
  preprocessing.cpp
  video_frames.cpp
  warm_up_image.cpp
)
target_include_directories(grasp_vision PUBLIC ${CMAKE_CURRENT_SOURCE_DIR})
target_link_libraries(grasp_vision PUBLIC grasp_core ${OpenCV_LIBS}
                                   PRIVATE nlohmann_json::nlohmann_json JPEG::JPEG)
target_include_directories(grasp_vision SYSTEM PUBLIC ${OpenCV_INCLUDE_DIRS})

add_subdirectory(grasp_head)
add_subdirectory(hands)

# Picks the classifier a model directory's model.json names: above both kinds, so neither
# library depends on the other.
add_library(grasp_models STATIC model_loader.cpp)
target_include_directories(grasp_models PUBLIC ${CMAKE_CURRENT_SOURCE_DIR})
target_link_libraries(grasp_models PUBLIC grasp_vision grasp_hands PRIVATE nlohmann_json::nlohmann_json)
