#pragma once

#include <string>
#include <vector>

#include "annotation_service.h"
#include "video_recognition.h"

namespace grasp {

// A segment of a demonstration, labelled: the frames of `video` sampled from `from` to `to`
// seconds (both inclusive) take `label`'s grasp, subject, source and purpose.
struct SegmentLabel {
  VideoRecognitionRequest video;  // the video, its sampling and its object(s)
  double from = 0.0;
  double to = 0.0;
  AnnotationRequest label;   // grasp, subject, source, purpose; its object is the video's
  std::string video_sha256;  // the file's hash, every frame's image hash
};

// Recognizes the video as POST /v1/recognize/video does (the hand tracked from its first
// frame, so each frame sees what it would there) and stores the frames of the segment as
// annotations (AnnotationService::add_frames), each with the object the video names at its
// time. invalid_input for a bad label or range, or when no sampled frame falls in it; otherwise
// as VideoRecognitionService::recognize.
std::vector<Annotation> label_segment(const VideoRecognitionService& video,
                                      AnnotationService& annotations, const SegmentLabel& segment);

}  // namespace grasp
