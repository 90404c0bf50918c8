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
  const auto seconds = [](double s) {
    char text[32];
    std::snprintf(text, sizeof text, "%.6g", s);
    return std::string(text);
  };
  // A frame's time is a float: one on the segment's edge, as the page shows it, is in it.
  constexpr double kEdge = 1e-6;
  const auto after_the_end = [&](double end) {
    return Error(ErrorCode::kInvalidInput, "the segment starts at " + seconds(segment.from) +
                                               " s, after the video's last frame at " +
                                               seconds(end) + " s");
  };
  // Frames sent as images are a video of known length: refused before any frame is recognized.
  // A container's declared length may understate (frames are read until none is left), so a
  // file's segment is judged by the frames it gave.
  if (!segment.video.video.frames.empty()) {
    const double last =
        static_cast<double>(segment.video.video.frames.size() - 1) / segment.video.video.frames_fps;
    if (segment.from > last + kEdge) throw after_the_end(last);
  }
  // Frames come in time order: past the segment's end there is nothing more to label.
  struct PastTheSegment {};
  std::map<std::string, std::vector<FrameRecognition>> by_object;
  bool past = false;
  double last_time = -1.0;
  try {
    video.recognize(segment.video, [&](const FrameRecognition& frame) {
      if (frame.time > segment.to + kEdge) throw PastTheSegment{};
      last_time = frame.time;
      if (frame.time >= segment.from - kEdge) {
        by_object[object_at(segment.video, frame.time)].push_back(frame);
      }
    });
  } catch (const PastTheSegment&) {
    past = true;
  }
  if (by_object.empty()) {
    if (!past && last_time >= 0.0 && segment.from > last_time + kEdge) {
      throw after_the_end(last_time);
    }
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
