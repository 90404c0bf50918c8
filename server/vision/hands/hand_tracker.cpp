#include "hand_tracker.h"

#include <algorithm>
#include <cmath>

#include "stopwatch.h"

namespace grasp {
namespace {

constexpr double kPi = 3.14159265358979323846;

// The detector's orientation first; 180 next because its mistake on apple_grasp.jpg (and its
// turned and mirrored copies) is to take the curled fingers for the heel of the palm.
constexpr double kTurnsDegrees[] = {0.0, 180.0, 90.0, 270.0};

// Drift per crop side at which the agreement factor falls to 1/e: real hands measured under
// 0.027 on the shared photos (and their turned and mirrored copies), wrong skeletons over 0.035.
constexpr double kDriftScale = 0.03;
// Anatomy scores of the right skeletons measured 0.46 and up; below this the factor falls.
constexpr double kTypicalAnatomy = 0.3;
// ... but never below this: anatomy breaks ties between looks, it does not veto a hand. On real
// photos of grasps seen from a few metres (hands of 40-100 px, fingers flexed round an object),
// the right skeleton's world landmarks often read as implausible (anatomy 0.00-0.05) while two
// looks agree within 0.01 of a crop side at hand_flag 0.99; with no floor, 147 of aist-hand's
// 896 photos had their only hand rejected that way. 0.3 keeps such a hand (quality ~0.25, over
// min_quality) and still ranks an implausible candidate far below a plausible one.
constexpr double kAnatomyFloor = 0.3;

// The thresholds below were measured by bench/hand_look_survey on the shared photos, hand crops
// cut from them at 1.2 to 2 times the hand's box, and the 8 turned and mirrored copies of each.
// A single look "was right" when it lay within 0.027 per hand crop side (the drift between two
// looks at a real hand) of the two-look answer.
//
// The crop look sees the region grown by this much: the landmark model expects a margin around
// the hand (MediaPipe frames 2x the palm and finger bases). Unmargined, its look at apple_grasp
// drew the curled fingers straight (0.034-0.043 from the answer); at 1.15 every accepted look was
// within 0.026.
constexpr double kCropLookMargin = 1.15;
// Accepted crop looks measured hand_flag 0.977 and up; upright, plausible looks at 0.955 and under
// were up to 0.053 off (the wrong looks above that were upside down or implausible), and the
// hand-free photos reached 0.26.
constexpr double kCropLookMinPresence = 0.97;
// The right looks filled the crop as MediaPipe's own crops do: the crop their landmarks frame
// measured 0.87-1.23 of the crop looked at, centred within 0.13 of its side. A hand far smaller
// (a frame with a small hand, or two hands side by side) is for the palm search.
constexpr double kCropLookMinFraming = 0.75;
constexpr double kCropLookMaxFraming = 1.5;
constexpr double kCropLookMaxOffset = 0.2;
// The landmark model is trained on crops turned so the fingers point up; the right unturned looks
// measured tilts under 28 degrees, while the upside-down ones (150+) were wrong when confident.
constexpr double kMaxTiltDegrees = 45.0;
// A palm's first look, through the detector's own orientation, is the answer when it is confident,
// upright and plausible (all 89 such looks in the survey were within 0.016 of the two-look
// answer; the wrong ones at that orientation had hand_flag under 0.89) and, a guard no survey
// case needed, when the two networks agree where the palm is: the winners' landmarks lay within
// 0.02-0.15 per crop side of the detector's 7 keypoints, and 0.1 keeps the tighter half.
constexpr double kFirstLookMinPresence = 0.95;
constexpr double kMaxKeypointDisagreement = 0.1;

// Tracking from frame to frame. MediaPipe keeps a tracked hand while hand_flag >= 0.5; here the
// same 0.5, and the frame-to-frame change of the crop bounded: between two frames of a
// demonstration (30 fps, a hand moving tens of pixels) the crop the new landmarks frame stays
// near the old one, while a skeleton drawn onto the background after the hand left drifts or
// collapses. Anatomy only vetoes the clearly impossible (the still-image search floors it, see
// kAnatomyFloor).
constexpr double kFollowMinPresence = 0.5;
constexpr double kFollowMinAnatomy = 0.05;
constexpr double kFollowMinFraming = 0.6;
constexpr double kFollowMaxFraming = 1.6;
constexpr double kFollowMaxOffset = 0.35;

// The landmarks at the palm detector's keypoints: wrist, index, middle, ring and pinky MCP, thumb
// CMC and thumb MCP.
constexpr int kPalmKeypointLandmarks[] = {0, 5, 9, 13, 17, 1, 2};

struct Look {
  CropLandmarks landmarks;
  std::vector<cv::Point3d> points;  // image pixels
  std::vector<cv::Point2d> flat;
};

// One landmark run on `crop`, its preprocessing and the run counted in `stats`.
Look look(const LandmarkModel& model, const cv::Mat& bgr, const HandCrop& crop,
          TrackResult& stats) {
  Stopwatch watch;
  const cv::Mat blob = to_rgb_unit_blob(warp_hand_crop(bgr, crop, LandmarkModel::kInputSize));
  stats.preprocess_ms += watch.elapsed_ms();
  Look out;
  out.landmarks = model.forward(blob);
  ++stats.landmark_forwards;
  const cv::Matx23d to_image = crop_to_image(crop, LandmarkModel::kInputSize);
  const double depth_scale = crop.side / LandmarkModel::kInputSize;
  for (const cv::Point3d& p : out.landmarks.points) {
    const cv::Point2d q = apply(to_image, {p.x, p.y});
    out.points.emplace_back(q.x, q.y, p.z * depth_scale);
    out.flat.push_back(q);
  }
  return out;
}

// Adds the time since `watch` started to landmarks_ms, less the preprocessing counted meanwhile
// (which was `preprocess_before` when it started).
void add_landmarks_time(const Stopwatch& watch, double preprocess_before, TrackResult& stats) {
  stats.landmarks_ms += watch.elapsed_ms() - (stats.preprocess_ms - preprocess_before);
}

bool same_hand(const HandCrop& a, const HandCrop& b) {
  return cv::norm(a.centre - b.centre) < 0.5 * std::max(a.side, b.side);
}

// The detector-shaped summary of a hand the crop look found: its landmarks' palm.
PalmDetection palm_of(const std::vector<cv::Point2d>& landmarks, double presence) {
  PalmDetection palm;
  palm.score = presence;
  cv::Point2d low(1e300, 1e300), high(-1e300, -1e300);
  for (std::size_t k = 0; k < palm.keypoints.size(); ++k) {
    const cv::Point2d p = landmarks[static_cast<std::size_t>(kPalmKeypointLandmarks[k])];
    palm.keypoints[k] = p;
    low = {std::min(low.x, p.x), std::min(low.y, p.y)};
    high = {std::max(high.x, p.x), std::max(high.y, p.y)};
  }
  palm.box = cv::Rect2d(low, high);
  return palm;
}

TrackedHand one_look_hand(Look&& look, const HandCrop& framed, const Anatomy& anatomy) {
  TrackedHand hand;
  hand.looks = 1;
  hand.anatomy = anatomy;
  // No second look to drift from: the agreement factor is 1, the rest as for two looks.
  hand.quality = candidate_quality(look.landmarks.presence, 0.0, anatomy);
  hand.crop = framed;
  hand.points = std::move(look.points);
  hand.landmarks = std::move(look.landmarks);
  return hand;
}

// The middle of the hand's landmarks.
cv::Point centre_of(const std::vector<cv::Point3d>& points) {
  cv::Point2d sum(0.0, 0.0);
  for (const cv::Point3d& p : points) sum += cv::Point2d(p.x, p.y);
  const double n = std::max<std::size_t>(points.size(), 1);
  return cv::Point(static_cast<int>(sum.x / n), static_cast<int>(sum.y / n));
}

}  // namespace

HandCrop crop_look_crop(const cv::Size& size) {
  HandCrop crop;
  crop.centre = cv::Point2d(size.width / 2.0, size.height / 2.0);
  crop.side = kCropLookMargin * std::max(size.width, size.height);
  return crop;
}

LookEvidence look_evidence(const HandCrop& looked, const std::vector<cv::Point2d>& landmarks,
                           double presence, const Anatomy& anatomy, const PalmDetection* palm) {
  LookEvidence e;
  e.framed = hand_crop_from_landmarks(landmarks);
  e.presence = presence;
  e.anatomy = anatomy.score;
  e.tilt_degrees =
      std::abs(std::remainder(e.framed.rotation - looked.rotation, 2 * kPi)) * 180 / kPi;
  e.framing = e.framed.side / looked.side;
  e.offset = cv::norm(e.framed.centre - looked.centre) / looked.side;
  if (palm != nullptr) {
    double sum = 0.0;
    for (std::size_t k = 0; k < palm->keypoints.size(); ++k) {
      sum += cv::norm(palm->keypoints[k] -
                      landmarks[static_cast<std::size_t>(kPalmKeypointLandmarks[k])]);
    }
    e.keypoint_disagreement = sum / (static_cast<double>(palm->keypoints.size()) * looked.side);
  }
  return e;
}

bool crop_look_suffices(const LookEvidence& e) {
  return e.presence >= kCropLookMinPresence && e.anatomy >= kTypicalAnatomy &&
         e.tilt_degrees <= kMaxTiltDegrees && e.framing >= kCropLookMinFraming &&
         e.framing <= kCropLookMaxFraming && e.offset <= kCropLookMaxOffset;
}

bool first_look_suffices(const LookEvidence& e) {
  return e.keypoint_disagreement && *e.keypoint_disagreement <= kMaxKeypointDisagreement &&
         e.presence >= kFirstLookMinPresence && e.anatomy >= kTypicalAnatomy &&
         e.tilt_degrees <= kMaxTiltDegrees;
}

bool follow_holds(const LookEvidence& e) {
  return e.presence >= kFollowMinPresence && e.anatomy >= kFollowMinAnatomy &&
         e.tilt_degrees <= kMaxTiltDegrees && e.framing >= kFollowMinFraming &&
         e.framing <= kFollowMaxFraming && e.offset <= kFollowMaxOffset;
}

double candidate_quality(double presence, double disagreement, const Anatomy& anatomy) {
  const double plausible = std::min(1.0, anatomy.score / kTypicalAnatomy);
  return presence * std::exp(-disagreement / kDriftScale) *
         (kAnatomyFloor + (1.0 - kAnatomyFloor) * plausible);
}

std::vector<std::pair<std::string, cv::Rect>> fallback_areas(const cv::Rect& area,
                                                             int detector_input) {
  std::vector<std::pair<std::string, cv::Rect>> areas;
  // An area already at or under the detector's input is not shrunk by letterboxing, so zooming
  // into it shows the detector nothing new.
  if (std::max(area.width, area.height) <= detector_input) return areas;
  // Nor is an area a pixel thin (a 1000x1 image): its half and its tiles would be empty.
  if (std::min(area.width, area.height) < 2) return areas;
  const int half = std::min(area.width, area.height) / 2;
  areas.emplace_back("centre", cv::Rect(area.x + (area.width - half) / 2,
                                        area.y + (area.height - half) / 2, half, half));
  const int width = static_cast<int>(area.width * 0.55);
  const int height = static_cast<int>(area.height * 0.55);
  int index = 1;
  for (int row = 0; row < 2; ++row) {
    for (int column = 0; column < 2; ++column) {
      areas.emplace_back("tile " + std::to_string(index++),
                         cv::Rect(area.x + column * (area.width - width),
                                  area.y + row * (area.height - height), width, height));
    }
  }
  return areas;
}

HandTracker::HandTracker(const PalmDetector& palms, const LandmarkModel& landmarks,
                         HandTrackerOptions options)
    : palms_(palms), landmarks_(landmarks), options_(options) {}

std::optional<TrackedHand> HandTracker::examine_palm(const cv::Mat& bgr, const PalmDetection& palm,
                                                     TrackResult& stats) const {
  Stopwatch watch;
  const double preprocess_before = stats.preprocess_ms;
  std::optional<TrackedHand> best;
  bool any_presence = false;
  for (double turn : kTurnsDegrees) {
    // The detector's keypoints were seen flipped, never a quarter turn off: the sideways turns
    // are tried only when one of the first two looks saw a hand, so a false palm costs two runs.
    if (turn == 90.0 && !any_presence) break;
    const HandCrop first_crop = hand_crop_from_palm(palm, turn * kPi / 180.0);
    Look first = look(landmarks_, bgr, first_crop, stats);
    // The right candidates measured hand_flag >= 0.71 on their first look; a lower one is spared
    // the second look, which is half the cost of rejecting a false palm.
    if (first.landmarks.presence < options_.min_presence) continue;
    any_presence = true;
    if (turn == 0.0 && options_.single_look) {
      const Anatomy anatomy = assess_anatomy(first.landmarks.world);
      const LookEvidence evidence =
          look_evidence(first_crop, first.flat, first.landmarks.presence, anatomy, &palm);
      if (first_look_suffices(evidence)) {
        TrackedHand hand = one_look_hand(std::move(first), evidence.framed, anatomy);
        hand.palm = palm;
        add_landmarks_time(watch, preprocess_before, stats);
        return hand;
      }
    }
    const HandCrop second_crop = hand_crop_from_landmarks(first.flat);
    Look second = look(landmarks_, bgr, second_crop, stats);
    TrackedHand hand;
    hand.palm = palm;
    hand.turn_degrees = turn;
    hand.disagreement = skeleton_disagreement(first.flat, second.flat, first_crop.side);
    hand.anatomy = assess_anatomy(second.landmarks.world);
    hand.quality = candidate_quality(first.landmarks.presence, hand.disagreement, hand.anatomy);
    hand.crop = second_crop;
    hand.points = std::move(second.points);
    hand.landmarks = std::move(second.landmarks);
    const bool good_enough = hand.quality >= options_.accept_quality;
    if (!best || hand.quality > best->quality) best = std::move(hand);
    if (good_enough) break;
  }
  add_landmarks_time(watch, preprocess_before, stats);
  if (best && best->quality >= options_.min_quality) return best;
  return std::nullopt;
}

void HandTracker::search(const cv::Mat& bgr, const cv::Rect& area, const std::string& name,
                         TrackResult& result) const {
  Stopwatch watch;
  const PalmDetector::Input input = PalmDetector::prepare(bgr(area));
  result.preprocess_ms += watch.lap_ms();
  std::vector<PalmDetection> palms = palms_.detect(input, options_.min_palm_score);
  ++result.palm_forwards;
  result.searched.push_back(name);
  const cv::Point2d origin(area.x, area.y);
  for (PalmDetection& palm : palms) {
    palm.box.x += origin.x;
    palm.box.y += origin.y;
    for (cv::Point2d& k : palm.keypoints) k += origin;
  }
  result.detect_ms += watch.elapsed_ms();
  // Each palm costs two to eight landmark runs, so look at few more palms than hands wanted.
  const std::size_t max_palms = static_cast<std::size_t>(options_.max_hands) + 1;
  for (std::size_t i = 0; i < palms.size() && i < max_palms; ++i) {
    if (result.hands.size() >= static_cast<std::size_t>(options_.max_hands)) break;
    // Overlapping search areas find the same palms again; a hand already found is not looked
    // at twice (one found wanting is: see search() in the header).
    const HandCrop guess = hand_crop_from_palm(palms[i]);
    const bool found = std::any_of(result.hands.begin(), result.hands.end(),
                                   [&](const TrackedHand& h) { return same_hand(h.crop, guess); });
    if (found) continue;
    std::optional<TrackedHand> hand = examine_palm(bgr, palms[i], result);
    if (!hand) continue;
    const bool duplicate =
        std::any_of(result.hands.begin(), result.hands.end(),
                    [&](const TrackedHand& h) { return same_hand(h.crop, hand->crop); });
    if (duplicate) continue;
    hand->found_by = name;
    result.hands.push_back(std::move(*hand));
  }
}

std::optional<TrackedHand> HandTracker::look_as_crop(const cv::Mat& bgr, const cv::Rect& area,
                                                     TrackResult& stats) const {
  Stopwatch watch;
  const double preprocess_before = stats.preprocess_ms;
  // The region is the image: outside it the crop repeats its border, as beyond a photo's edge.
  const cv::Mat image = bgr(area);
  const HandCrop crop = crop_look_crop(image.size());
  Look seen = look(landmarks_, image, crop, stats);
  const Anatomy anatomy = assess_anatomy(seen.landmarks.world);
  const LookEvidence evidence =
      look_evidence(crop, seen.flat, seen.landmarks.presence, anatomy, nullptr);
  std::optional<TrackedHand> hand;
  if (crop_look_suffices(evidence)) {
    const cv::Point2d origin(area.x, area.y);
    for (cv::Point2d& p : seen.flat) p += origin;
    for (cv::Point3d& p : seen.points) p += cv::Point3d(origin.x, origin.y, 0.0);
    HandCrop framed = evidence.framed;
    framed.centre += origin;
    const PalmDetection palm = palm_of(seen.flat, seen.landmarks.presence);
    hand = one_look_hand(std::move(seen), framed, anatomy);
    hand->palm = palm;
  }
  add_landmarks_time(watch, preprocess_before, stats);
  return hand;
}

namespace {

// A square twice the region's longer side about its centre, inside the image.
cv::Rect with_margin(const cv::Rect& region, const cv::Size& image) {
  const int side = 2 * std::max(region.width, region.height);
  const cv::Point centre(region.x + region.width / 2, region.y + region.height / 2);
  return cv::Rect(centre.x - side / 2, centre.y - side / 2, side, side) &
         cv::Rect(0, 0, image.width, image.height);
}

}  // namespace

void HandTracker::find_in(const cv::Mat& bgr, const cv::Rect& area, const std::string& prefix,
                          bool is_region, TrackResult& result) const {
  if (options_.crop_first) {
    result.crop_looked = true;
    if (std::optional<TrackedHand> hand = look_as_crop(bgr, area, result)) {
      hand->found_by = is_region ? prefix + " crop" : "crop";
      result.hands.push_back(std::move(*hand));
      return;
    }
  }
  search(bgr, area, prefix, result);
  if (result.hands.empty() && options_.fallback_search) {
    for (const auto& [name, part] : fallback_areas(area, PalmDetector::kInputSize)) {
      search(bgr, part, is_region ? prefix + " " + name : name, result);
      if (!result.hands.empty()) break;
    }
  }
}

TrackResult HandTracker::follow(const cv::Mat& bgr, const TrackedHand& previous) const {
  TrackResult result;
  Stopwatch watch;
  std::vector<cv::Point2d> before;
  for (const cv::Point3d& p : previous.points) before.emplace_back(p.x, p.y);
  const HandCrop crop = hand_crop_from_landmarks(before);
  Look seen = look(landmarks_, bgr, crop, result);
  const Anatomy anatomy = assess_anatomy(seen.landmarks.world);
  const LookEvidence evidence =
      look_evidence(crop, seen.flat, seen.landmarks.presence, anatomy, nullptr);
  if (follow_holds(evidence)) {
    const PalmDetection palm = palm_of(seen.flat, seen.landmarks.presence);
    TrackedHand hand = one_look_hand(std::move(seen), evidence.framed, anatomy);
    hand.palm = palm;
    hand.found_by = "tracked";
    result.hands.push_back(std::move(hand));
  }
  result.landmarks_ms = watch.elapsed_ms() - result.preprocess_ms;
  return result;
}

TrackResult HandTracker::track(const cv::Mat& bgr, std::optional<cv::Rect> region) const {
  TrackResult result;
  const cv::Rect area = region.value_or(cv::Rect(0, 0, bgr.cols, bgr.rows));
  find_in(bgr, area, region ? "roi" : "frame", region.has_value(), result);
  // A region drawn tightly around a hand leaves the networks no context (the hand's crop is about
  // twice its box): the region twice as large, about the same centre, is looked at next.
  // Only a hand centred in the region counts: one beside it was not asked for.
  if (region && result.hands.empty()) {
    const cv::Rect wider = with_margin(*region, bgr.size());
    if (wider != area) {
      find_in(bgr, wider, "roi with margin", true, result);
      result.hands.erase(std::remove_if(result.hands.begin(), result.hands.end(),
                                        [&](const TrackedHand& hand) {
                                          return !region->contains(centre_of(hand.points));
                                        }),
                         result.hands.end());
    }
  }
  std::stable_sort(
      result.hands.begin(), result.hands.end(),
      [](const TrackedHand& a, const TrackedHand& b) { return a.crop.side > b.crop.side; });
  return result;
}

}  // namespace grasp
