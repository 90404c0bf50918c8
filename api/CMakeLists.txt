# The HTTP layer: the only code that sees cpp-httplib, sockets and request/response JSON.
add_library(grasp_api STATIC
  access_control.cpp
  annotation_filter.cpp
  annotation_handlers.cpp
  annotation_request.cpp
  base64.cpp
  chunked_body.cpp
  connection_loop.cpp
  health_probe.cpp
  http_errors.cpp
  http_server.cpp
  http_util.cpp
  info_handlers.cpp
  json_codec.cpp
  label_config.cpp
  label_studio_codec.cpp
  label_studio_fetcher.cpp
  label_studio_handlers.cpp
  metrics.cpp
  metrics_handlers.cpp
  model_handlers.cpp
  multipart_check.cpp
  object_handlers.cpp
  oip_codec.cpp
  oip_handlers.cpp
  openapi.cpp
  recognize_handlers.cpp
  recognize_request.cpp
  request_head.cpp
  static_files.cpp
  temp_file.cpp
  video_codec.cpp
  video_handlers.cpp
  video_request.cpp
)
target_include_directories(grasp_api PUBLIC ${CMAKE_CURRENT_SOURCE_DIR})
target_link_libraries(grasp_api PUBLIC grasp_core PkgConfig::HTTPLIB nlohmann_json::nlohmann_json
                                PRIVATE pugixml::pugixml)
# The version /openapi.json and GET /v2 report.
target_compile_definitions(grasp_api PRIVATE GRASP_SERVER_VERSION="${PROJECT_VERSION}")
