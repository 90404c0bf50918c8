#include "segment_labels.h"

#include <cmath>
#include <cstdio>
#include <map>

#include "error.h"

namespace grasp {

std::vector<Annotation> label_segment(const VideoRecognitionService& video,
                                      AnnotationService& annotations, const SegmentLabel& segment) {
  if (!(std::isfinite(segment.from) && std::isfinite(segment.to) && segment.from >= 0.0 &&
        segment.from <= segment.to)) {
    throw Error(ErrorCode::kInvalidInput, "from and to must be seconds, 0 <= from <= to");
  }
  // Each frame's object is the video's at its time: frames are grouped by it, so each group is
  // one label's worth of the same object.
  AnnotationRequest first = segment.label;
  first.object = object_at(segment.video, segment.from);
  annotations.check_label(first);
  video.check(segment.video);
  // A frame's time is a float: one on the segment's edge, as the page shows it, is in it.
  constexpr double kEdge = 1e-6;
  std::map<std::string, std::vector<FrameRecognition>> by_object;
  video.recognize(segment.video, [&](const FrameRecognition& frame) {
    if (frame.time >= segment.from - kEdge && frame.time <= segment.to + kEdge) {
      by_object[object_at(segment.video, frame.time)].push_back(frame);
    }
  });
  if (by_object.empty()) {
    const auto seconds = [](double s) {
      char text[32];
      std::snprintf(text, sizeof text, "%.6g", s);
      return std::string(text);
    };
    throw Error(ErrorCode::kInvalidInput, "no sampled frame lies between " + seconds(segment.from) +
                                              " and " + seconds(segment.to) + " s");
  }
  std::vector<Annotation> stored;
  for (const auto& [object, frames] : by_object) {
    AnnotationRequest label = segment.label;
    label.object = object;
    for (Annotation& annotation : annotations.add_frames(label, frames, segment.video_sha256)) {
      stored.push_back(std::move(annotation));
    }
  }
  return stored;
}

}  // namespace grasp
