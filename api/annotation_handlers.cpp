#include <charconv>

#include "annotation_filter.h"
#include "annotation_request.h"
#include "error.h"
#include "handlers.h"
#include "http_util.h"

namespace grasp::api {
namespace {

// The route's pattern admits digits only, but any number of them: an id past std::int64_t names
// no annotation (ids are SQLite rowids), so it is not_found rather than a parse failure.
std::int64_t annotation_id(const httplib::Request& request) {
  const std::string text = request.matches[1].str();
  std::int64_t id = 0;
  const auto [end, error] = std::from_chars(text.data(), text.data() + text.size(), id);
  if (error != std::errc() || end != text.data() + text.size()) {
    throw Error(ErrorCode::kNotFound, "no annotation " + text);
  }
  return id;
}

}  // namespace

void post_annotation(Context& context, const httplib::Request& request,
                     httplib::Response& response) {
  std::string decoded;
  AnnotationRequest annotation = decode_annotation(request, decoded);
  annotation.keep_image = context.options.keep_images;
  const AnnotationResult result = context.annotations.add(annotation);
  Json body = encode_annotation(result.annotation);
  body["recognition"] = encode_recognition(result.recognition);
  response.set_header("Location", "/v1/annotations/" + std::to_string(result.annotation.id));
  send_json(response, 201, body);
}

void list_annotations(Context& context, const httplib::Request& request,
                      httplib::Response& response) {
  const AnnotationFilter filter = filter_from_query(request);
  Json items = Json::array();
  for (const auto& annotation : context.annotations.list(filter)) {
    items.push_back(encode_annotation(annotation));
  }
  AnnotationFilter unpaged = filter;
  unpaged.limit = 0;
  unpaged.offset = 0;
  send_json(response, 200,
            {{"count", context.annotations.count(unpaged)},
             {"limit", filter.limit},
             {"offset", filter.offset},
             {"annotations", items}});
}

void get_annotation(Context& context, const httplib::Request& request,
                    httplib::Response& response) {
  send_json(response, 200, encode_annotation(context.annotations.get(annotation_id(request))));
}

void delete_annotation(Context& context, const httplib::Request& request,
                       httplib::Response& response) {
  context.annotations.remove(annotation_id(request));
  response.status = 204;
}

void post_rebuild(Context& context, const httplib::Request& request, httplib::Response& response) {
  const nlohmann::json body =
      request.body.empty() ? nlohmann::json::object() : parse_json_object(request.body);
  if (body.contains("object")) {
    throw Error(ErrorCode::kInvalidInput,
                "a rebuild's object is the one its path names; \"object\" is not read here");
  }
  AnnotationFilter filter = filter_from_json(body, {}, FilterObject::kFromPath);
  const ObjectAffordance object =
      context.annotations.rebuild(request.matches[1].str(), filter, precondition_of(request));
  response.set_header("ETag", etag(object.revision));
  send_json(response, 200, encode_object(object));
}

}  // namespace grasp::api
