#include "segment_labels.h"

#include <cmath>
#include <cstdio>

#include "error.h"

namespace grasp {

std::vector<Annotation> label_segment(const VideoRecognitionService& video,
                                      AnnotationService& annotations, const SegmentLabel& segment) {
  if (!(std::isfinite(segment.from) && std::isfinite(segment.to) && segment.from >= 0.0 &&
        segment.from <= segment.to)) {
    throw Error(ErrorCode::kInvalidInput, "from and to must be seconds, 0 <= from <= to");
  }
  // Each frame's object is the video's at its time; the first one's label is checked now.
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
  std::vector<FrameRecognition> frames;
  std::vector<std::string> objects;  // each frame's: the video's object at its time
  bool past = false;
  double last_time = -1.0;
  try {
    video.recognize(segment.video, [&](const FrameRecognition& frame) {
      if (frame.time > segment.to + kEdge) throw PastTheSegment{};
      last_time = frame.time;
      if (frame.time >= segment.from - kEdge) {
        frames.push_back(frame);
        objects.push_back(object_at(segment.video, frame.time));
      }
    });
  } catch (const PastTheSegment&) {
    past = true;
  }
  if (frames.empty()) {
    if (!past && last_time >= 0.0 && segment.from > last_time + kEdge) {
      throw after_the_end(last_time);
    }
    throw Error(ErrorCode::kInvalidInput, "no sampled frame lies between " + seconds(segment.from) +
                                              " and " + seconds(segment.to) + " s");
  }
  // Every frame, whatever its object, in one transaction: a failure stores none of them.
  return annotations.add_frames(segment.label, frames, objects, segment.video_sha256);
}

}  // namespace grasp
