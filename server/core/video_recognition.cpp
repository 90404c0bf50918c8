#include "video_recognition.h"

#include <cmath>

#include "error.h"
#include "name_key.h"

namespace grasp {
namespace {

void check_options(const VideoRecognitionRequest& request) {
  if (!(request.smoothing >= 0.0 && request.smoothing <= 1.0)) {
    throw Error(ErrorCode::kInvalidInput, "smoothing must be a number from 0 to 1");
  }
  if (!(request.segments.switch_cost >= 0.0) || !std::isfinite(request.segments.switch_cost)) {
    throw Error(ErrorCode::kInvalidInput, "switch_cost must be a number of 0 or more");
  }
  check_name(request.object, "object");
  for (const ObjectSpan& span : request.objects) {
    check_name(span.object, "object");
    if (!(span.from >= 0.0 && span.to >= span.from) || !std::isfinite(span.to)) {
      throw Error(ErrorCode::kInvalidInput,
                  "an object's time range needs 0 <= from <= to, in seconds");
    }
  }
}

void add_runs(NetworkRuns& total, const NetworkRuns& frame) {
  for (const auto& [network, runs] : frame) {
    bool found = false;
    for (auto& [name, sum] : total) {
      if (name == network) {
        sum += runs;
        found = true;
      }
    }
    if (!found) total.emplace_back(network, runs);
  }
}

}  // namespace

const std::string& object_at(const VideoRecognitionRequest& request, double time) {
  for (auto it = request.objects.rbegin(); it != request.objects.rend(); ++it) {
    if (time >= it->from && time <= it->to) return it->object;
  }
  return request.object;
}

VideoInfo VideoRecognitionService::check(const VideoRecognitionRequest& request) const {
  check_options(request);
  const std::shared_ptr<const ServingModel> model = serving_.require();
  VideoLimits limits = limits_;
  limits.max_frame_pixels = model->classifier->max_pixels();
  return model->classifier->probe_video(request.video, limits);
}

VideoRecognitionService::Turn VideoRecognitionService::take_turn() const {
  const std::size_t others = running_.fetch_add(1);
  Turn turn(&running_);
  if (max_running_ != 0 && others >= max_running_) {
    constexpr int kRetrySeconds = 5;  // a video takes seconds to minutes; no pace is known
    throw Error(ErrorCode::kUnavailable,
                std::to_string(others) + (others == 1 ? " video is" : " videos are") +
                    " being recognized, as many as this server runs at once (each holds an "
                    "inference worker while it lasts); retry later",
                kRetrySeconds);
  }
  return turn;
}

VideoRecognition VideoRecognitionService::recognize(
    const Turn& /*turn*/, const VideoRecognitionRequest& request,
    const std::function<void(const FrameRecognition&)>& each) const {
  check_options(request);
  VideoRecognition result;
  result.model = serving_.require();
  VideoLimits limits = limits_;
  limits.max_frame_pixels = result.model->classifier->max_pixels();
  std::vector<FrameEvidence> evidence;
  // The frames unsampled between two sampled ones are decoded too: they are asked as well.
  VideoInput video = request.video;
  video.abandoned = request.abandoned;
  const auto job = [&] {
    stop_if_abandoned(request.abandoned);  // it may have waited in the queue while its client left
    result.info = result.model->classifier->probe_video(video, limits);
    result.model->classifier->classify_video(video, limits, [&](GraspClassifier::Frame frame) {
      RecognitionRequest one;
      one.object = object_at(request, frame.time);
      one.affordance_kind = request.affordance_kind;
      one.smoothing = request.smoothing;
      FrameRecognition recognized{frame.index, frame.time,
                                  recognition_.fuse(result.model, std::move(frame.output), one)};
      add_runs(result.network_runs, recognized.recognition.network_runs);
      const Recognition& r = recognized.recognition;
      evidence.push_back({frame.time, r.hand.has_value(), r.fused, one.object});
      ++result.frames;
      result.frame_indices.push_back(frame.index);
      each(recognized);
      stop_if_abandoned(request.abandoned);
    });
  };
  recognition_.run_on_workers(job, /*long_job=*/true);
  if (result.frames < result.info.sampled_frames) {
    result.notes.push_back("only " + std::to_string(result.frames) + " of the " +
                           std::to_string(result.info.sampled_frames) +
                           " frames sampled decoded: the file may be truncated or damaged");
  }
  result.segments = decode_segments(evidence, result.model->info().labels.size(), request.segments);
  return result;
}

}  // namespace grasp
