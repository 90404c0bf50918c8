#pragma once

#include <opencv2/core.hpp>
#include <optional>
#include <string>
#include <vector>

#include "hand_crop.h"
#include "hand_plausibility.h"
#include "landmark_model.h"
#include "palm_decoding.h"
#include "palm_detector.h"

namespace grasp {

struct HandTrackerOptions {
  double min_palm_score = 0.5;  // detector threshold; hand-free photos reach 0.6, so not the gate
  // A candidate this good ends the search for its palm; below min_quality it is not a hand.
  double accept_quality = 0.35;
  double min_quality = 0.15;
  double min_presence = 0.5;  // hand_flag a first look needs before it is looked at again
  int max_hands = 2;
  bool fallback_search = true;  // zoom in (centre, then tiles) when the region shows no hand
  // The two shortcuts of HandTracker: the crop look before detecting palms, and a palm's single
  // look when it agrees with the detector. Off, the search is the two-look one alone.
  bool crop_first = true;
  bool single_look = true;
};

// One hand, after the candidate crops were compared.
struct TrackedHand {
  // Image pixels. For a hand the crop look found, no detector ran: the score is its hand_flag and
  // the box and keypoints are its landmarks' (wrist, the four MCPs, the thumb's CMC and MCP).
  PalmDetection palm;
  std::vector<cv::Point3d> points;  // 21, x, y image pixels, z in the same scale
  CropLandmarks landmarks;          // of the final crop
  HandCrop crop;                    // the final crop, framed on the landmarks
  double turn_degrees = 0.0;        // the winning turn of the detector's orientation
  double quality = 0.0;             // see HandTracker: presence x agreement x anatomy
  double disagreement = 0.0;        // first look vs re-framed look, per crop side; 0 for one look
  Anatomy anatomy;
  int looks = 2;         // landmark runs behind the answer: 1 when its first look sufficed
  std::string found_by;  // "crop", "roi crop", "roi", "frame", "centre", "tile 1".. "tile 4"
};

struct TrackResult {
  std::vector<TrackedHand> hands;     // distinct hands, largest first
  std::vector<std::string> searched;  // the areas the detector ran on, in order
  bool crop_looked = false;           // whether the crop look ran first
  int palm_forwards = 0;
  int landmark_forwards = 0;
  double preprocess_ms = 0.0;  // letterboxing, hand crops and their blobs, for both networks
  double detect_ms = 0.0;      // palm detector and the decoding of its palms
  double landmarks_ms = 0.0;   // landmark model and the comparison of candidates
};

// Finds hands and their landmarks in a still image. The palm detector's orientation is wrong on
// some grasps (on apple_grasp.jpg its wrist -> middle MCP points down the back of the hand: the
// curled fingers read as a palm's heel), and the landmark model then still draws a confident
// hand, so each palm is looked at through candidate crops: the detector's orientation, turned by
// 180 degrees, and only when one of those two saw a hand, by 90 and 270. A candidate is looked
// at twice, the second time through the crop its own landmarks frame (as MediaPipe tracks from
// frame to frame); a real hand gives the same skeleton both times, a skeleton forced onto the
// wrong part of the image drifts. quality = hand_flag of the first look x exp(-drift / 0.03) x
// an anatomy factor in [0.3, 1] (a tie-breaker, never a veto); the first candidate reaching
// accept_quality wins, otherwise the best one reaching min_quality, and its second look is the
// answer.
//
// Two shortcuts spare network runs where the measured evidence makes them redundant. The crop
// look: before any palm detection, the whole region (grown by 15%, unturned) is shown to the
// landmark model as a hand crop; when it sees a hand confidently, upright, anatomically
// plausible and filling the crop as MediaPipe's crops do, that one run is the answer. Otherwise
// the palm search runs as above, and the failed crop look has cost one landmark run. The single
// look: a palm's first look through the detector's own orientation is the answer, without a
// second look, when the landmark model agrees with the detector's seven palm keypoints and the
// skeleton is confident, upright and plausible: two networks agreeing where the hand is. Safe to
// call from many threads.
class HandTracker {
 public:
  HandTracker(const PalmDetector& palms, const LandmarkModel& landmarks,
              HandTrackerOptions options);

  // Searches `region` of `bgr` (the whole image when empty): the crop look when enabled, then
  // palms, and when no hand is there and the region is larger than the detector's input, a
  // centred half and four overlapping tiles of it.
  TrackResult track(const cv::Mat& bgr, std::optional<cv::Rect> region) const;
  // The next frame of a video, as MediaPipe tracks: one landmark run through the crop the
  // previous frame's landmarks frame (hand_crop_from_landmarks), no palm detection. Its hand,
  // found_by "tracked", when the look still sees a hand there (follow_holds); otherwise no hand,
  // and the caller searches with track(). Either way one landmark forward is counted.
  TrackResult follow(const cv::Mat& bgr, const TrackedHand& previous) const;

  const HandTrackerOptions& options() const { return options_; }

 private:
  // The hand the crop look sees in `area`, when it needs no palm search.
  std::optional<TrackedHand> look_as_crop(const cv::Mat& bgr, const cv::Rect& area,
                                          TrackResult& stats) const;
  std::optional<TrackedHand> examine_palm(const cv::Mat& bgr, const PalmDetection& palm,
                                          TrackResult& stats) const;
  // Adds the hands in `area` to `result`. A palm found wanting in an earlier area is looked at
  // again: zoomed in or framed otherwise, the detector places a small hand's box and keypoints
  // differently, and the crop they give can show the hand the first one missed (on aist-hand's
  // frames, 22 of the 35 photos that gave no hand when each palm was looked at once).
  void search(const cv::Mat& bgr, const cv::Rect& area, const std::string& name,
              TrackResult& result) const;
  // The crop look, then the palm searches of `area` and its fallback areas, named by `prefix`.
  void find_in(const cv::Mat& bgr, const cv::Rect& area, const std::string& prefix, bool is_region,
               TrackResult& result) const;

  const PalmDetector& palms_;
  const LandmarkModel& landmarks_;
  HandTrackerOptions options_;
};

// Quality of one candidate from its pieces; see HandTracker.
double candidate_quality(double presence, double disagreement, const Anatomy& anatomy);

// The crop look's square for an image of `size`: centred, its longer side grown by 15%, unturned.
HandCrop crop_look_crop(const cv::Size& size);

// What one look at a crop says about the skeleton it drew, for deciding whether it suffices.
struct LookEvidence {
  HandCrop framed;            // the crop its landmarks frame (hand_crop_from_landmarks)
  double presence = 0.0;      // hand_flag
  double anatomy = 0.0;       // Anatomy::score of its world landmarks
  double tilt_degrees = 0.0;  // wrist -> middle MCP against the crop's up, 0..180
  double framing = 0.0;       // side of the crop its landmarks frame, over the crop's side
  double offset = 0.0;        // that crop's centre from this one's, over this one's side
  // Mean distance between the palm detector's 7 keypoints and the landmarks at the same joints,
  // over the crop's side; absent for the crop look, where no detector ran.
  std::optional<double> keypoint_disagreement;
};

// `landmarks` in the pixels `looked` and `palm` are in; `palm` null when no detector ran.
LookEvidence look_evidence(const HandCrop& looked, const std::vector<cv::Point2d>& landmarks,
                           double presence, const Anatomy& anatomy, const PalmDetection* palm);

// Whether the crop look's single run is the answer; see HandTracker.
bool crop_look_suffices(const LookEvidence& e);
// Whether a palm's first look, through the detector's own orientation, is the answer.
bool first_look_suffices(const LookEvidence& e);
// Whether a tracking look (follow()) still holds the hand: confident, plausible, upright in the
// crop it was turned for, and neither shrunk, grown nor moved away from it by much.
bool follow_holds(const LookEvidence& e);

// The overlapping search areas tried when `area` shows no hand: its centred half, then its four
// quadrants grown to 55% of each side. Empty when `area` is already near the detector's input or
// is a pixel thin; never an empty rectangle.
std::vector<std::pair<std::string, cv::Rect>> fallback_areas(const cv::Rect& area,
                                                             int detector_input);

}  // namespace grasp
