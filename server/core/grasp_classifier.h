#pragma once

#include <functional>
#include <optional>
#include <string>
#include <string_view>
#include <utility>
#include <vector>

#include "fusion.h"
#include "roi.h"
#include "video_input.h"

namespace grasp {

// Wall time per stage, in milliseconds, in the order the stages ran.
using StageTimings = std::vector<std::pair<std::string, double>>;
// Forward passes made per network (named as in model.json), so that a request's cost can be
// compared with its networks' own forward times.
using NetworkRuns = std::vector<std::pair<std::string, int>>;

struct Point3 {
  double x = 0.0;
  double y = 0.0;
  double z = 0.0;
};

// The hand a landmark-based classifier found and classified.
struct HandObservation {
  struct Box {
    double x = 0.0, y = 0.0, width = 0.0, height = 0.0;  // image pixels
  } box;
  double score = 0.0;  // detector confidence
  // How much the landmarks can be trusted, in [0, 1]: presence x agreement of two looks x
  // anatomy (hand_tracker.h); nullopt when the classifier does not measure it.
  std::optional<double> quality;
  std::string handedness;               // "left" or "right", as seen by the model
  double handedness_score = 0.0;        // probability of `handedness`
  std::vector<Point3> landmarks;        // 21 points, x and y in image pixels, z relative depth
  std::vector<Point3> world_landmarks;  // 21 points in metres, hand-centred
  int hands_found = 0;
  std::string selection;  // why this hand was the one classified
};

// A hand found besides the one the answer is about, classified the same way.
struct OtherHand {
  HandObservation hand;
  Probabilities probabilities;  // p(g|i) from this hand alone
  std::vector<float> features;
};

struct ClassifierOutput {
  Probabilities probabilities;  // p(g|i), one per label of the model
  std::optional<HandObservation> hand;
  std::vector<OtherHand> other_hands;  // the other hands found, likeliest first
  // Set when the classifier could not look at a hand and answered with its prior instead.
  std::optional<std::string> note;
  // Set when the image decoded despite damaged data: the answer rests on wrong pixels.
  std::optional<std::string> image_note;
  StageTimings timings;
  NetworkRuns network_runs;
  std::vector<float> features;  // what a learned head could train on; may be empty
};

// The size an encoded image declares in its header.
struct ImageSize {
  long long width = 0;
  long long height = 0;
};

// What a loaded model is, for GET /v1/models and for the fusion.
struct ModelInfo {
  std::string name;
  std::string kind;  // "image_cnn", "mediapipe_hands", ...
  std::string version;
  std::string description;
  std::string licence;
  std::vector<std::string> labels;  // grasp ids, in output order
  Probabilities prior;              // p(g) the model was trained under, one per label, > 0
  std::vector<std::pair<std::string, std::string>> details;  // files, input size, ...
  // Entries of ClassifierOutput::features when a hand is found; 0 when not fixed in advance.
  std::size_t feature_dimensions = 0;
};

// An image classifier giving p(g|i). Implementations are safe to call from many threads at once.
class GraspClassifier {
 public:
  virtual ~GraspClassifier() = default;
  virtual const ModelInfo& info() const = 0;
  // `encoded` is the file as uploaded (JPEG, PNG, ...). Throws invalid_input, unsupported_media
  // or too_large for images it cannot or will not decode.
  virtual ClassifierOutput classify(std::string_view encoded,
                                    const std::optional<Roi>& roi) const = 0;
  // The features classify() gives for the image mirrored left to right: a grasp and its mirror
  // image are one grasp type, so a learned head can train on both. Empty when the classifier
  // gives no features, or finds no hand in the mirror image. Throws as classify() does.
  virtual std::vector<float> mirrored_features(std::string_view) const { return {}; }

  // The size `encoded` declares, read from its header without decoding it; throws as classify()
  // would for a file it cannot read. nullopt when the classifier cannot tell.
  virtual std::optional<ImageSize> declared_size(std::string_view) const { return std::nullopt; }
  // The most pixels it decodes for one request, over all its images (--max-image-pixels); 0 for
  // no limit.
  virtual std::size_t max_pixels() const { return 0; }

  // One sampled frame of a video, classified.
  struct Frame {
    std::size_t index = 0;  // in the video (or the sequence of images)
    double time = 0.0;      // seconds
    ClassifierOutput output;
  };
  // What `video` is, checked against `limits` without classifying it: unsupported_media when it
  // is not a video it reads, too_large past a limit. Classifiers that take no video throw
  // unsupported_media.
  virtual VideoInfo probe_video(const VideoInput& video, const VideoLimits& limits) const;
  // Classifies the sampled frames in order, each handed to `each` as soon as it is done; a
  // classifier that tracks carries the hand from one frame into the next. Throws as probe_video
  // does, and too_large when the frames decoded pass a limit the container understated.
  virtual void classify_video(const VideoInput& video, const VideoLimits& limits,
                              const std::function<void(Frame)>& each) const;
};

}  // namespace grasp
