#include "video_request.h"

#include <nlohmann/json.hpp>
#include <optional>

#include "error.h"
#include "http_util.h"
#include "json_codec.h"
#include "number_text.h"
#include "sha256.h"

namespace grasp::api {
namespace {

[[noreturn]] void bad(const std::string& message) {
  throw Error(ErrorCode::kInvalidInput, message);
}

double number_field(const std::string& text, const char* field) {
  const std::optional<double> value = finite_number(text);
  if (!value) bad(std::string(field) + " must be a number, not '" + text + "'");
  return *value;
}

// [{"from": s, "to": s, "object": "name"}, ...]: the object held over each time range.
std::vector<ObjectSpan> object_spans(const std::string& text) {
  const nlohmann::json value = parse_json_limited(text, "objects");
  const std::string shape =
      "objects must be a JSON list of {\"from\": seconds, \"to\": seconds, \"object\": name}";
  if (!value.is_array()) bad(shape);
  std::vector<ObjectSpan> spans;
  for (const auto& item : value) {
    if (!item.is_object() || !item.contains("from") || !item.contains("to") ||
        !item.contains("object") || !item["from"].is_number() || !item["to"].is_number() ||
        !item["object"].is_string()) {
      bad(shape);
    }
    spans.push_back(
        {item["from"].get<double>(), item["to"].get<double>(), item["object"].get<std::string>()});
  }
  if (spans.size() > 256) bad("at most 256 object ranges");
  return spans;
}

// The options every form shares; `get` returns a field's text, or nullopt when it is absent.
template <typename Get>
void read_options(const Get& get, VideoRecognitionRequest& out) {
  if (auto object = get("object")) out.object = *object;
  if (auto objects = get("objects")) out.objects = object_spans(*objects);
  if (auto roi = get("roi")) out.video.roi = parse_roi(*roi);
  if (auto kind = get("affordance")) {
    auto parsed = parse_affordance_kind(*kind);
    if (!parsed) bad("affordance must be \"varied\" or \"uniform\", not '" + *kind + "'");
    out.affordance_kind = *parsed;
  }
  if (auto smoothing = get("smoothing")) {
    out.smoothing = number_field(*smoothing, "smoothing");
    if (!(out.smoothing >= 0.0 && out.smoothing <= 1.0)) {
      bad("smoothing must be a number from 0 to 1");
    }
  }
  if (auto fps = get("fps")) {
    // "all" analyses every frame (sample_fps 0); a number must be over 0, as README says.
    out.video.sample_fps = *fps == "all" ? 0.0 : number_field(*fps, "fps");
    if (*fps != "all" && !(out.video.sample_fps > 0.0)) {
      bad("fps must be a positive number, or \"all\"");
    }
  }
  if (auto fps = get("frames_fps")) {
    out.video.frames_fps = number_field(*fps, "frames_fps");
    if (!(out.video.frames_fps > 0.0 && out.video.frames_fps <= 1000.0)) {
      bad("frames_fps must be a number over 0, at most 1000");
    }
  }
  if (auto cost = get("switch_cost")) {
    out.segments.switch_cost = number_field(*cost, "switch_cost");
    if (out.segments.switch_cost < 0.0) bad("switch_cost must be 0 or more");
  }
}

}  // namespace

SegmentLabel decode_segment_label(const httplib::Request& request, const DecodedVideo& decoded) {
  const auto get = [&](const char* key) { return form_field(request, key); };
  SegmentLabel segment;
  segment.video = decoded.request;
  const auto seconds = [&](const char* key) {
    const auto text = get(key);
    if (!text) bad(std::string("a segment needs \"") + key + "\" (seconds)");
    return number_field(*text, key);
  };
  segment.from = seconds("from");
  segment.to = seconds("to");
  const auto grasp = get("grasp");
  if (!grasp || grasp->empty()) bad("a segment's label needs \"grasp\"");
  segment.label.grasp = *grasp;
  segment.label.subject = get("subject").value_or("");
  const auto source = get("source");
  if (auto purpose = get("purpose"); purpose && !purpose->empty()) {
    const auto parsed = parse_annotation_purpose(*purpose);
    if (!parsed) {
      bad("purpose must be \"affordance\", \"training\" or \"evaluation\", not '" + *purpose + "'");
    }
    segment.label.purpose = *parsed;
  }
  std::string bytes;
  if (!request.is_multipart_form_data()) {
    bytes = request.body;
  } else if (request.has_file("video")) {
    bytes = request.get_file_value("video").content;
  } else {
    for (const std::string& frame : decoded.frames) bytes += sha256_hex(frame);
  }
  segment.video_sha256 = sha256_hex(bytes);
  // Without a source, the video's own: "video" alone made every video's frame 3 "video#3", so
  // labelling one video replaced another's labels.
  // Given empty it is absent too: "#3" alone would be every such video's frame 3.
  segment.label.source =
      source && !source->empty() ? *source : "video:" + segment.video_sha256.substr(0, 16);
  return segment;
}

void refuse_unknown_video_fields(const httplib::Request& request, bool segment) {
  std::vector<std::string_view> fields = {"video",      "frame",      "object",    "objects",
                                          "roi",        "affordance", "smoothing", "fps",
                                          "frames_fps", "switch_cost"};
  if (segment) fields.insert(fields.end(), {"from", "to", "grasp", "subject", "source", "purpose"});
  refuse_unknown_fields(request, fields);
}

bool wants_ndjson(const httplib::Request& request) {
  return request.get_header_value("Accept").find("application/x-ndjson") != std::string::npos;
}

std::unique_ptr<DecodedVideo> decode_video_request(const httplib::Request& request) {
  auto out = std::make_unique<DecodedVideo>();
  const std::string type = request.get_header_value("Content-Type");
  if (request.is_multipart_form_data()) {
    read_options([&](const char* key) { return form_field(request, key); }, out->request);
    if (request.files.count("video") > 1)
      bad("the form has more than one \"video\" part; send one");
    const bool has_video = request.has_file("video");
    const auto [first, last] = request.files.equal_range("frame");
    if (has_video && first != last) bad("send a \"video\" part or \"frame\" parts, not both");
    if (has_video) {
      const std::string& video = request.get_file_value("video").content;
      if (video.empty()) bad("the \"video\" part is empty");
      out->file = std::make_unique<TempFile>(video);
    } else {
      for (auto it = first; it != last; ++it) out->frames.push_back(it->second.content);
      if (out->frames.empty()) bad("the form has no \"video\" part and no \"frame\" parts");
    }
  } else if (type.rfind("video/", 0) == 0) {
    read_options([&](const char* key) { return query_param(request, key); }, out->request);
    if (request.body.empty()) bad("the body is empty: send the video file");
    out->file = std::make_unique<TempFile>(request.body);
  } else {
    throw Error(ErrorCode::kUnsupportedMedia,
                content_type_phrase(request) +
                    " is not accepted: send video/* (the file as the body) or multipart/form-data "
                    "with a \"video\" part or \"frame\" parts");
  }
  if (out->file) {
    out->request.video.path = out->file->path();
  } else {
    for (const std::string& frame : out->frames) out->request.video.frames.push_back(frame);
  }
  return out;
}

}  // namespace grasp::api
