#include "annotation_request.h"

#include <nlohmann/json.hpp>
#include <optional>

#include "base64.h"
#include "error.h"
#include "http_util.h"
#include "json_codec.h"

namespace grasp::api {
namespace {

[[noreturn]] void bad(const std::string& message) {
  throw Error(ErrorCode::kInvalidInput, message);
}

// The text fields, each from `get` (the body's form) or else the query.
template <typename Get>
void fields(const httplib::Request& request, const Get& get, AnnotationRequest& out) {
  const auto field = [&](const char* key) {
    if (auto value = get(key)) return *value;
    return query_param(request, key).value_or("");
  };
  out.object = field("object");
  out.grasp = field("grasp");
  out.subject = field("subject");
  out.source = field("source");
  out.task = field("task");
  if (out.grasp.empty()) bad("no \"grasp\": name the grasp type the image shows");
  const std::string replace = field("replace");
  if (!replace.empty() && replace != "true" && replace != "false") {
    bad("replace must be true or false, not '" + replace + "'");
  }
  out.replace = replace == "true";
  const std::string purpose = field("purpose");
  if (!purpose.empty()) {
    const auto parsed = parse_annotation_purpose(purpose);
    if (!parsed) {
      bad("purpose must be \"affordance\" (counts toward the object's affordance and trains), "
          "\"training\" (trains only) or \"evaluation\" (held out), not '" +
          purpose + "'");
    }
    out.purpose = *parsed;
  }
}

// The fields a label reads in every form, and its "image" when the form carries it as a field.
std::vector<std::string_view> label_fields(bool with_image) {
  std::vector<std::string_view> fields = {"object", "grasp",   "subject", "source",
                                          "task",   "replace", "purpose"};
  if (with_image) fields.emplace_back("image");
  return fields;
}

}  // namespace

AnnotationRequest decode_annotation(const httplib::Request& request, std::string& decoded) {
  AnnotationRequest out;
  const std::string type = request.get_header_value("Content-Type");
  if (request.is_multipart_form_data()) {
    // The part itself, not get_file_value()'s copy, which would be gone when this returns.
    const auto image = request.files.find("image");
    if (image == request.files.end()) bad("no \"image\" file part");
    if (request.files.count("image") > 1)
      bad("the form has more than one \"image\" part; a label is for one photo");
    refuse_unknown_fields(request, label_fields(true));
    out.image = image->second.content;
    fields(
        request, [&](const char* key) { return form_field(request, key); }, out);
  } else if (type.rfind("application/json", 0) == 0) {
    const nlohmann::json body = parse_json_object(request.body);
    refuse_unknown_fields(request, label_fields(true), &body);
    if (!body.contains("image") || !body["image"].is_string()) {
      bad("the JSON body needs \"image\": a base64-encoded JPEG, PNG, BMP or WebP");
    }
    decoded = decode_base64(body["image"].get<std::string>());
    out.image = decoded;
    fields(
        request,
        [&](const char* key) -> std::optional<std::string> {
          if (!body.contains(key)) return std::nullopt;
          if (body[key].is_boolean() && std::string(key) == "replace") {
            return body[key].get<bool>() ? "true" : "false";
          }
          if (!body[key].is_string()) bad(std::string("\"") + key + "\" must be a string");
          return body[key].get<std::string>();
        },
        out);
  } else if (type.rfind("image/", 0) == 0 || type.rfind("application/octet-stream", 0) == 0) {
    refuse_unknown_fields(request, label_fields(false));
    out.image = request.body;
    fields(
        request, [](const char*) -> std::optional<std::string> { return std::nullopt; }, out);
  } else {
    throw Error(ErrorCode::kUnsupportedMedia,
                content_type_phrase(request) +
                    " is not accepted: send multipart/form-data, application/json, or the "
                    "image (image/*) with object and grasp in the query");
  }
  if (out.image.empty()) bad("the image is empty");
  return out;
}

}  // namespace grasp::api
