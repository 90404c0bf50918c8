#include "learned_head.h"

#include <cstdio>

#include "error.h"
#include "stopwatch.h"

namespace grasp {
namespace {

std::string percent(double fraction) {
  char buffer[16];
  std::snprintf(buffer, sizeof buffer, "%.1f%%", 100.0 * fraction);
  return buffer;
}

}  // namespace

LearnedHeadClassifier::LearnedHeadClassifier(std::shared_ptr<const GraspClassifier> base,
                                             LearnedHead head)
    : base_(std::move(base)), head_(std::move(head)) {
  const ModelInfo& base_info = base_->info();
  info_.name = base_info.name + "+learned-v" + std::to_string(head_.version);
  info_.kind = "learned_head";
  info_.version = std::to_string(head_.version);
  info_.description = "softmax regression trained on " + std::to_string(head_.examples) +
                      " annotations over the features of " + base_info.name +
                      "; fitted without the held-out ones, it scored " +
                      percent(head_.held_out_accuracy) + " on them against the previous head's " +
                      percent(head_.baseline_accuracy);
  info_.licence = base_info.licence;
  info_.labels = head_.labels;
  info_.prior = head_.prior;
  info_.details = {{"base_model", base_info.name},
                   {"created_at", head_.created_at},
                   {"l2", std::to_string(head_.l2)},
                   {"cv_accuracy", percent(head_.cv_accuracy)}};
}

ClassifierOutput LearnedHeadClassifier::classify(std::string_view encoded,
                                                 const std::optional<Roi>& roi) const {
  return with_head(base_->classify(encoded, roi));
}

VideoInfo LearnedHeadClassifier::probe_video(const VideoInput& video,
                                             const VideoLimits& limits) const {
  return base_->probe_video(video, limits);
}

void LearnedHeadClassifier::classify_video(const VideoInput& video, const VideoLimits& limits,
                                           const std::function<void(Frame)>& each) const {
  base_->classify_video(video, limits, [&](Frame frame) {
    frame.output = with_head(std::move(frame.output));
    each(std::move(frame));
  });
}

ClassifierOutput LearnedHeadClassifier::with_head(ClassifierOutput out) const {
  Stopwatch watch;
  if (out.features.size() == head_.model.dimensions) {
    out.probabilities = head_.model.predict(out.features);
  } else if (out.features.empty()) {
    // No features (no hand found): the honest answer is the head's prior.
    out.probabilities = head_.prior;
    if (!out.note) out.note = "the base model gave no features: p(g|i) is the learned head's prior";
  } else {
    out.probabilities = head_.prior;
    out.note = "the learned head reads " + std::to_string(head_.model.dimensions) +
               " features and the base model gives " + std::to_string(out.features.size()) +
               ": p(g|i) is the head's prior until a head is trained on the new features";
  }
  for (OtherHand& other : out.other_hands) {
    other.probabilities = other.features.size() == head_.model.dimensions
                              ? head_.model.predict(other.features)
                              : head_.prior;
  }
  out.timings.emplace_back("learned_head", watch.lap_ms());
  return out;
}

}  // namespace grasp
