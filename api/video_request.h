#pragma once

#include <httplib.h>

#include <memory>
#include <string>
#include <vector>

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

// Whether the client asked for NDJSON (Accept: application/x-ndjson).
bool wants_ndjson(const httplib::Request& request);

}  // namespace grasp::api
