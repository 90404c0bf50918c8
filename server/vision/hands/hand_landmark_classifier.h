#pragma once

#include <cstddef>
#include <memory>
#include <optional>
#include <vector>

#include "grasp_classifier.h"
#include "grasp_head.h"
#include "hand_model_config.h"
#include "hand_tracker.h"
#include "landmark_model.h"
#include "palm_detector.h"

namespace grasp {

// p(g|i) from the hand in the image: MediaPipe's palm detector and landmark model find the hand
// and its 21 landmarks, the grasp head maps them to grasp types. An image without a hand is a
// defined answer, not an error: the head's prior, with a note saying no hand was found.
class HandLandmarkClassifier : public GraspClassifier {
 public:
  // Loads `instances` copies of each network; invalid_input naming the file when one does not
  // load or the head's labels are not usable.
  HandLandmarkClassifier(HandModelConfig config, std::size_t instances, std::size_t max_pixels);

  const ModelInfo& info() const override { return info_; }
  ClassifierOutput classify(std::string_view encoded, const std::optional<Roi>& roi) const override;
  std::optional<ImageSize> declared_size(std::string_view encoded) const override;
  std::size_t max_pixels() const override { return max_pixels_; }
  // The whole search again on the mirror image: the features of the hand it ranks first there.
  std::vector<float> mirrored_features(std::string_view encoded) const override;
  VideoInfo probe_video(const VideoInput& video, const VideoLimits& limits) const override;
  // Tracks the hand from frame to frame (HandTracker::follow), searching only when it is lost.
  void classify_video(const VideoInput& video, const VideoLimits& limits,
                      const std::function<void(Frame)>& each) const override;

  // The search alone, on a decoded image, for measuring it.
  TrackResult track(const cv::Mat& bgr, const std::optional<Roi>& roi) const;

 private:
  // classify() before its cv::Exceptions are translated.
  ClassifierOutput run(std::string_view encoded, const std::optional<Roi>& roi) const;
  // p(g|i) and the hands from what the search found.
  ClassifierOutput output_of(const TrackResult& found, bool in_roi) const;

  HandModelConfig config_;
  GraspHead head_;
  PalmDetector palms_;
  LandmarkModel landmarks_;
  HandTracker tracker_;
  ModelInfo info_;
  std::size_t max_pixels_;
};

// The hand as the service reports it: landmarks in image pixels, why it was the one chosen.
HandObservation observe(const TrackedHand& hand, std::size_t hands_found);

// What a learned head trains on and reads, ClassifierOutput::features: the grasp head's features,
// the 21 world landmarks (x, y, z in metres, hand-centred) and the landmark model's embedding of
// the final crop (CropLandmarks::embedding: its pooled features, then its last block's map pooled
// whole and by quadrant). On the real photos of aist-hand, with subjects and neighbouring frames
// kept on one side of the split, a softmax regression over the first three parts reached 0.78
// against 0.73 over the grasp head's features alone; with the block's map, make eval's learned
// head rose from 0.763 to 0.791 (README, "Right on real photos").
std::vector<float> learned_head_features(const GraspHead& head, const HandObservation& observed,
                                         const TrackedHand& hand);

// The order in which hands are taken for the one a grasp is about: by the tracker's quality times
// the crop's side, so the hand seen surest and nearest comes first.
std::vector<std::size_t> rank_hands(const std::vector<TrackedHand>& hands);

// Loads the "mediapipe_hands" model in `directory`.
std::shared_ptr<const GraspClassifier> load_hand_landmark_classifier(const std::string& directory,
                                                                     std::size_t instances,
                                                                     std::size_t max_pixels);

}  // namespace grasp
