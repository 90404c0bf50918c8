#pragma once

#include <httplib.h>

#include <memory>
#include <string>
#include <vector>

#include "segment_labels.h"
#include "temp_file.h"
#include "video_recognition.h"

namespace grasp::api {

// A video recognition decoded from its two forms: multipart (a "video" part, or "frame" parts
// of images, with the options as fields) or the video itself as the body (video/*, options in the
// query). Owns what the request's views point into, so it may outlive the httplib request.
struct DecodedVideo {
  VideoRecognitionRequest request;
  std::unique_ptr<TempFile> file;   // the video, when one was sent
  std::vector<std::string> frames;  // the images, when frames were sent
};

// invalid_input for missing or malformed fields, unsupported_media for other content types.
std::unique_ptr<DecodedVideo> decode_video_request(const httplib::Request& request);

// POST /v1/annotations/video: the video as decode_video_request() takes it, and the segment's
// label: `grasp` (required), `from` and `to` (seconds, required), `subject`, `source` (default
// "video"), `purpose`, as form fields or in the query. invalid_input as decode_video_request(),
// and for a missing or malformed field.
SegmentLabel decode_segment_label(const httplib::Request& request, const DecodedVideo& decoded);

// Refuses (invalid_input) a form part or query parameter a video request does not read; a
// segment's label (`segment`) reads its own fields besides the video's.
void refuse_unknown_video_fields(const httplib::Request& request, bool segment);

// Whether the client asked for NDJSON (Accept: application/x-ndjson).
bool wants_ndjson(const httplib::Request& request);

}  // namespace grasp::api
