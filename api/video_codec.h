#pragma once

#include "json_codec.h"
#include "video_recognition.h"

namespace grasp::api {

// The video answer's parts, in compact form: distributions are arrays in the order of the
// header's "labels", landmarks [x, y] in image pixels rounded to 0.1.
Json encode_video_header(const ModelInfo& model, const VideoInfo& info);
Json encode_video_frame(const FrameRecognition& frame);
Json encode_video_segments(const VideoRecognition& result);

// The whole answer: the header's fields, "frames" and the segments' fields.
Json encode_video(const ModelInfo& model, const VideoInfo& info, Json frames,
                  const VideoRecognition& result);

}  // namespace grasp::api
