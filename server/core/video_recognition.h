#pragma once

#include <atomic>
#include <cstddef>
#include <functional>
#include <memory>
#include <string>
#include <vector>

#include "grasp_segments.h"
#include "recognition_service.h"
#include "video_input.h"

namespace grasp {

// The object held from `from` to `to` seconds (both inclusive).
struct ObjectSpan {
  double from = 0.0;
  double to = 0.0;
  std::string object;
};

struct VideoRecognitionRequest {
  VideoInput video;
  std::string object;               // outside every span; may be empty
  std::vector<ObjectSpan> objects;  // where they overlap, the later one
  AffordanceKind affordance_kind = AffordanceKind::kVaried;
  double smoothing = 0.0;
  SegmentOptions segments;
  // Asked when the video's turn on a worker comes and after each frame: true stops it with
  // unavailable (its client went away, or the server's drain stopped waiting). May be empty.
  std::function<bool()> abandoned;
};

// One sampled frame, recognized.
struct FrameRecognition {
  std::size_t index = 0;
  double time = 0.0;
  Recognition recognition;
};

struct VideoRecognition {
  std::shared_ptr<const ServingModel> model;
  VideoInfo info;
  std::size_t frames = 0;                  // sampled frames recognized
  NetworkRuns network_runs;                // summed over the frames
  std::vector<std::size_t> frame_indices;  // the video's index of each frame recognized
  std::vector<GraspSegment> segments;
  std::vector<std::string> notes;  // about the video as a whole: fewer frames than it declared
};

// The object `request` names at `time`.
const std::string& object_at(const VideoRecognitionRequest& request, double time);

// A demonstration on video: each sampled frame classified (the classifier tracking the hand
// from one frame to the next) and fused with the object's affordance, then the temporal model's
// segments over the frames.
class VideoRecognitionService {
 public:
  // A video's place among the ones recognized at once; given back when it is destroyed.
  class Turn {
   public:
    Turn(Turn&& other) noexcept : running_(other.running_) { other.running_ = nullptr; }
    Turn& operator=(Turn&&) = delete;
    Turn(const Turn&) = delete;
    Turn& operator=(const Turn&) = delete;
    ~Turn() {
      if (running_ != nullptr) running_->fetch_sub(1);
    }

   private:
    friend class VideoRecognitionService;
    explicit Turn(std::atomic<std::size_t>* running) : running_(running) {}
    std::atomic<std::size_t>* running_;
  };

  // At most `max_running` videos are recognized at once (0: no limit), so that videos, each of
  // which holds an inference worker for as long as it lasts, leave workers for images.
  VideoRecognitionService(const ServingModelSlot& serving, const RecognitionService& recognition,
                          VideoLimits limits, std::size_t max_running = 0)
      : serving_(serving), recognition_(recognition), limits_(limits), max_running_(max_running) {}

  // A turn to recognize a video: unavailable (with a retry hint) while `max_running` others hold
  // one. recognize() takes its own; a caller that must be refused before it answers anything
  // (the NDJSON stream, whose 200 leaves first) takes it before and passes it on.
  Turn take_turn() const;

  // The video's info, with every check that can be made before a network runs: invalid_input
  // for bad options or object names, unsupported_media when it is not a video, too_large past
  // a limit, unavailable while no model is served.
  VideoInfo check(const VideoRecognitionRequest& request) const;
  // Recognizes every sampled frame, handing each to `each` as it is done, then decodes the
  // segments. The whole video is one job of the inference workers (when set), so a video holds
  // one worker, never all of them. Throws as check() does.
  VideoRecognition recognize(const VideoRecognitionRequest& request,
                             const std::function<void(const FrameRecognition&)>& each) const {
    return recognize(take_turn(), request, each);
  }
  // The same, on a turn taken before.
  VideoRecognition recognize(const Turn& turn, const VideoRecognitionRequest& request,
                             const std::function<void(const FrameRecognition&)>& each) const;

  const VideoLimits& limits() const { return limits_; }

 private:
  const ServingModelSlot& serving_;
  const RecognitionService& recognition_;
  VideoLimits limits_;
  std::size_t max_running_;
  mutable std::atomic<std::size_t> running_{0};
};

}  // namespace grasp
