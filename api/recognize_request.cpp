#include "recognize_request.h"

#include <algorithm>
#include <cstdint>
#include <nlohmann/json.hpp>

#include "base64.h"
#include "error.h"
#include "http_util.h"
#include "json_codec.h"
#include "number_text.h"

namespace grasp::api {
namespace {

[[noreturn]] void bad(const std::string& message) {
  throw Error(ErrorCode::kInvalidInput, message);
}

// The validators every form shares, each on a value already of its type.
void set_affordance(RecognitionRequest& out, const std::string& kind) {
  auto parsed = parse_affordance_kind(kind);
  if (!parsed) bad("affordance must be \"varied\" or \"uniform\", not '" + kind + "'");
  out.affordance_kind = *parsed;
}

void set_smoothing(RecognitionRequest& out, double smoothing) {
  if (!(smoothing >= 0.0 && smoothing <= 1.0)) bad("smoothing must be a number from 0 to 1");
  out.smoothing = smoothing;
}

double smoothing_from_text(const std::string& text) {
  const std::optional<double> value = finite_number(text);
  if (!value) bad("smoothing must be a number from 0 to 1");
  return *value;
}

// The options of the text forms (multipart fields, query parameters): `get` returns a field's
// text, or nullopt when it is absent.
template <typename Get>
RecognitionRequest options_from_text(const Get& get) {
  RecognitionRequest out;
  if (auto object = get("object")) out.object = *object;
  if (auto task = get("task")) out.task = *task;
  if (auto instruction = get("instruction")) out.instruction = *instruction;
  if (auto roi = get("roi")) out.roi = parse_roi(*roi);
  if (auto kind = get("affordance")) set_affordance(out, *kind);
  if (auto smoothing = get("smoothing")) set_smoothing(out, smoothing_from_text(*smoothing));
  return out;
}

[[noreturn]] void wrong_type(const char* key) {
  bad(std::string("\"") + key + "\" has the wrong type");
}

// {"x", "y", "width", "height"}, each an integer.
Roi roi_from_json(const nlohmann::json& value) {
  for (const auto& [key, unused] : value.items()) {
    if (key != "x" && key != "y" && key != "width" && key != "height") {
      bad("unknown field \"" + key + "\" in \"roi\" (known: x, y, width, height)");
    }
  }
  long long sides[4];
  int i = 0;
  for (const char* side : {"x", "y", "width", "height"}) {
    if (!value.contains(side) || !value[side].is_number_integer()) {
      bad("\"roi\" needs integer \"x\", \"y\", \"width\" and \"height\"");
    }
    sides[i++] = value[side].is_number_unsigned()
                     ? static_cast<long long>(std::min<std::uint64_t>(
                           value[side].get<std::uint64_t>(), std::uint64_t{1} << 62))
                     : value[side].get<std::int64_t>();
  }
  return make_roi(sides[0], sides[1], sides[2], sides[3]);
}

// The options of a JSON body, typed as JSON has them; a key the body lacks may come from the
// query string.
RecognitionRequest options_from_json(const nlohmann::json& body, const httplib::Request& request) {
  RecognitionRequest out = options_from_text([&](const char* key) -> std::optional<std::string> {
    return body.contains(key) ? std::nullopt : query_param(request, key);
  });
  if (body.contains("object")) {
    if (!body["object"].is_string()) wrong_type("object");
    out.object = body["object"].get<std::string>();
  }
  for (const char* key : {"task", "instruction"}) {
    if (!body.contains(key)) continue;
    if (!body[key].is_string()) wrong_type(key);
    (std::string(key) == "task" ? out.task : out.instruction) = body[key].get<std::string>();
  }
  if (body.contains("roi")) {
    const auto& roi = body["roi"];
    if (roi.is_string()) {
      out.roi = parse_roi(roi.get<std::string>());
    } else if (roi.is_object()) {
      out.roi = roi_from_json(roi);
    } else {
      wrong_type("roi");
    }
  }
  if (body.contains("affordance")) {
    if (!body["affordance"].is_string()) wrong_type("affordance");
    set_affordance(out, body["affordance"].get<std::string>());
  }
  if (body.contains("smoothing")) {
    const auto& smoothing = body["smoothing"];
    if (smoothing.is_number()) {
      set_smoothing(out, smoothing.get<double>());
    } else if (smoothing.is_string()) {
      set_smoothing(out, smoothing_from_text(smoothing.get<std::string>()));
    } else {
      wrong_type("smoothing");
    }
  }
  return out;
}

// The fields a recognition reads in every form, and `images`, the image fields of one form.
std::vector<std::string_view> recognize_fields(std::initializer_list<std::string_view> images) {
  std::vector<std::string_view> fields = {"object", "task",       "instruction",
                                          "roi",    "affordance", "smoothing"};
  fields.insert(fields.end(), images);
  return fields;
}

DecodedRecognize from_multipart(const httplib::Request& request) {
  DecodedRecognize out;
  refuse_unknown_fields(request, recognize_fields({"image"}));
  const RecognitionRequest shared =
      options_from_text([&](const char* key) { return form_field(request, key); });
  const auto [first, last] = request.files.equal_range("image");
  for (auto it = first; it != last; ++it) {
    RecognitionRequest one = shared;
    one.image = it->second.content;
    out.requests.push_back(one);
  }
  if (out.requests.empty()) bad("the form has no \"image\" file part");
  return out;
}

DecodedRecognize from_raw(const httplib::Request& request) {
  DecodedRecognize out;
  refuse_unknown_fields(request, recognize_fields({}));
  RecognitionRequest one =
      options_from_text([&](const char* key) { return query_param(request, key); });
  one.image = request.body;
  out.requests.push_back(one);
  return out;
}

DecodedRecognize from_json(const httplib::Request& request) {
  const nlohmann::json body = parse_json_object(request.body);
  refuse_unknown_fields(request, recognize_fields({"image", "images"}), &body);
  const RecognitionRequest shared = options_from_json(body, request);
  DecodedRecognize out;
  if (body.contains("image")) {
    if (!body["image"].is_string()) bad("\"image\" must be a base64 string");
    out.owned.push_back(decode_base64(body["image"].get<std::string>()));
  } else if (body.contains("images") && body["images"].is_array()) {
    for (const auto& image : body["images"]) {
      if (!image.is_string()) bad("\"images\" must be a list of base64 strings");
      out.owned.push_back(decode_base64(image.get<std::string>()));
    }
  } else {
    bad("the JSON body needs \"image\": a base64-encoded JPEG, PNG, BMP or WebP");
  }
  // An empty batch would be a 200 with no results; found by fuzz/multipart_fuzz.
  if (out.owned.empty()) bad("\"images\" is empty: send at least one base64 image");
  out.batch = body.contains("images");
  for (const auto& image : out.owned) {
    RecognitionRequest one = shared;
    one.image = image;
    out.requests.push_back(one);
  }
  return out;
}

}  // namespace

DecodedRecognize decode_recognize(const httplib::Request& request) {
  const std::string type = request.get_header_value("Content-Type");
  DecodedRecognize out;
  if (request.is_multipart_form_data()) {
    out = from_multipart(request);
    out.batch = out.requests.size() > 1;
  } else if (type.rfind("image/", 0) == 0 || type.rfind("application/octet-stream", 0) == 0) {
    out = from_raw(request);
  } else if (type.rfind("application/json", 0) == 0) {
    out = from_json(request);
  } else {
    throw Error(ErrorCode::kUnsupportedMedia,
                content_type_phrase(request) +
                    " is not accepted: send multipart/form-data, image/*, or application/json");
  }
  if (out.requests.size() > kMaxBatch) {
    bad("at most " + std::to_string(kMaxBatch) + " images per request");
  }
  return out;
}

}  // namespace grasp::api
