#include "hand_landmark_classifier.h"

#include <algorithm>
#include <cstdio>
#include <limits>

#include "error.h"
#include "image_decoder.h"
#include "opencv_errors.h"
#include "preprocessing.h"
#include "stopwatch.h"
#include "video_frames.h"

namespace grasp {
namespace {

std::string format(const char* pattern, double value) {
  char text[32];
  std::snprintf(text, sizeof text, pattern, value);
  return text;
}

ModelInfo describe(const HandModelConfig& c, const GraspHead& head, const LandmarkModel& landmarks,
                   std::size_t instances) {
  ModelInfo info;
  info.name = c.name;
  info.kind = "mediapipe_hands";
  info.version = c.version;
  info.description =
      c.description.empty() ? head.description() : c.description + " Head: " + head.description();
  info.licence = "Apache-2.0 (MediaPipe Hands models)";
  info.labels = head.labels();
  info.prior = head.prior();
  info.feature_dimensions =
      head.feature_count() + 3 * LandmarkModel::kLandmarks + landmarks.embedding_size();
  const HandTrackerOptions& t = c.tracker;
  info.details = {
      {"directory", c.directory},
      {"palm_detector", c.palm_detector},
      {"landmark_model", c.landmark_model},
      {"grasp_head", c.grasp_head},
      {"instances", std::to_string(instances)},
      {"min_palm_score", format("%.2f", t.min_palm_score)},
      {"min_presence", format("%.2f", t.min_presence)},
      {"accept_quality", format("%.2f", t.accept_quality)},
      {"min_quality", format("%.2f", t.min_quality)},
      {"max_hands", std::to_string(t.max_hands)},
      {"fallback_search", t.fallback_search ? "centre, then 4 tiles" : "off"},
      {"crop_first", t.crop_first ? "on" : "off"},
      {"single_look", t.single_look ? "on" : "off"},
  };
  return info;
}

GraspHead load_head(const HandModelConfig& c) {
  GraspHead head = GraspHead::load(c.directory + "/" + c.grasp_head);
  if (head.labels().size() < 2 || head.prior().size() != head.labels().size()) {
    throw Error(ErrorCode::kInvalidInput, c.directory + "/" + c.grasp_head +
                                              ": the head needs 2+ labels and a prior for each");
  }
  return head;
}

std::string no_hand_note(const TrackResult& found, bool in_roi) {
  std::string areas;
  for (const std::string& name : found.searched) areas += (areas.empty() ? "" : ", ") + name;
  const std::string crop = found.crop_looked ? std::string("the landmark model saw none in the ") +
                                                   (in_roi ? "roi" : "image") + " as a whole; "
                                             : "";
  return "no hand found (" + crop + "searched: " + areas + "); p(g|i) is the grasp head's prior";
}

}  // namespace

std::vector<float> learned_head_features(const GraspHead& head, const HandObservation& observed,
                                         const TrackedHand& hand) {
  std::vector<float> out = head.features(observed);
  for (const Point3& p : observed.world_landmarks) {
    out.insert(out.end(),
               {static_cast<float>(p.x), static_cast<float>(p.y), static_cast<float>(p.z)});
  }
  const std::vector<float>& embedding = hand.landmarks.embedding;
  out.insert(out.end(), embedding.begin(), embedding.end());
  return out;
}

HandObservation observe(const TrackedHand& hand, std::size_t hands_found) {
  HandObservation o;
  double left = std::numeric_limits<double>::max(), top = left;
  double right = std::numeric_limits<double>::lowest(), bottom = right;
  for (const cv::Point3d& p : hand.points) {
    o.landmarks.push_back({p.x, p.y, p.z});
    left = std::min(left, p.x);
    right = std::max(right, p.x);
    top = std::min(top, p.y);
    bottom = std::max(bottom, p.y);
  }
  o.box = {left, top, right - left, bottom - top};
  o.score = hand.palm.score;
  o.quality = hand.quality;
  // The model's output read as p(right) matched the hands in the shared photos (two left, two
  // right, none mirrored), not the selfie convention MediaPipe's labels assume.
  const double right_score = hand.landmarks.right_score;
  o.handedness = right_score >= 0.5 ? "right" : "left";
  o.handedness_score = std::max(right_score, 1.0 - right_score);
  o.world_landmarks = hand.landmarks.world;
  o.hands_found = static_cast<int>(hands_found);
  // "crop", "roi crop", "roi with margin crop": a crop look; anything else a palm search.
  const std::string kCrop = "crop";
  const bool crop_look =
      hand.found_by.size() >= kCrop.size() &&
      hand.found_by.compare(hand.found_by.size() - kCrop.size(), kCrop.size(), kCrop) == 0;
  const std::string seen = hand.found_by == kCrop ? std::string("image")
                           : crop_look ? hand.found_by.substr(0, hand.found_by.size() - 5)
                                       : std::string();
  std::string how =
      hand.found_by == "tracked"
          ? "tracked from the previous frame's landmarks, without palm detection"
      : crop_look ? "found by the " + seen + " seen whole as a hand crop, without palm detection"
                  : "found by the " + hand.found_by + " search";
  if (hand.turn_degrees != 0.0) {
    how += ", the detector's orientation turned " + format("%.0f", hand.turn_degrees) + " degrees";
  }
  if (!crop_look && hand.looks == 1) how += ", one look agreeing with the detector's keypoints";
  how += ", quality " + format("%.2f", hand.quality) + ", " + format("%.0f", hand.crop.side) +
         " px crop";
  o.selection = hands_found <= 1 ? "the only hand (" + how + ")"
                                 : "the likeliest of " + std::to_string(hands_found) +
                                       " hands: the one the search is surest of, weighted by its "
                                       "size (" +
                                       how + ")";
  return o;
}

std::vector<std::size_t> rank_hands(const std::vector<TrackedHand>& hands) {
  std::vector<std::size_t> order(hands.size());
  for (std::size_t i = 0; i < order.size(); ++i) order[i] = i;
  // The grasping hand is the one the search sees best and nearest: a second person further
  // back, or a hand resting out of the action, is smaller, and partly hidden or blurred.
  const auto weight = [&hands](std::size_t i) { return hands[i].quality * hands[i].crop.side; };
  std::stable_sort(order.begin(), order.end(),
                   [&weight](std::size_t a, std::size_t b) { return weight(a) > weight(b); });
  return order;
}

HandLandmarkClassifier::HandLandmarkClassifier(HandModelConfig config, std::size_t instances,
                                               std::size_t max_pixels)
    : config_(std::move(config)),
      head_(load_head(config_)),
      palms_(config_.directory + "/" + config_.palm_detector, instances),
      landmarks_(config_.directory + "/" + config_.landmark_model, instances),
      tracker_(palms_, landmarks_, config_.tracker),
      info_(describe(config_, head_, landmarks_, std::max<std::size_t>(1, instances))),
      max_pixels_(max_pixels) {}

TrackResult HandLandmarkClassifier::track(const cv::Mat& bgr, const std::optional<Roi>& roi) const {
  std::optional<cv::Rect> region;
  if (roi) region = clamp_roi(*roi, bgr.size());
  return tracker_.track(bgr, region);
}

ClassifierOutput HandLandmarkClassifier::classify(std::string_view encoded,
                                                  const std::optional<Roi>& roi) const {
  return translate_opencv_errors("recognizing the image", [&] { return run(encoded, roi); });
}

std::optional<ImageSize> HandLandmarkClassifier::declared_size(std::string_view encoded) const {
  const ImageHeader header = read_image_header(encoded);
  return ImageSize{header.width, header.height};
}

std::vector<float> HandLandmarkClassifier::mirrored_features(std::string_view encoded) const {
  return translate_opencv_errors("mirroring the image", [&] {
    cv::Mat image = decode_image(encoded, max_pixels_);
    cv::flip(image, image, 1);
    return output_of(track(image, std::nullopt), false).features;
  });
}

ClassifierOutput HandLandmarkClassifier::run(std::string_view encoded,
                                             const std::optional<Roi>& roi) const {
  Stopwatch watch;
  std::optional<std::string> image_note;
  const cv::Mat image = decode_image(encoded, max_pixels_, &image_note);
  const double decode_ms = watch.lap_ms();
  ClassifierOutput out = output_of(track(image, roi), roi.has_value());
  out.image_note = std::move(image_note);
  out.timings.insert(out.timings.begin(), {"decode", decode_ms});
  return out;
}

ClassifierOutput HandLandmarkClassifier::output_of(const TrackResult& found, bool in_roi) const {
  ClassifierOutput out;
  Stopwatch watch;
  out.timings.emplace_back("preprocess", found.preprocess_ms);
  out.timings.emplace_back("detect", found.detect_ms);
  out.timings.emplace_back("landmarks", found.landmarks_ms);
  out.network_runs = {{"palm_detector", found.palm_forwards},
                      {"landmark_model", found.landmark_forwards}};
  if (found.hands.empty()) {
    out.probabilities = head_.prior();
    out.note = no_hand_note(found, in_roi);
    out.timings.emplace_back("head", 0.0);
    return out;
  }
  const std::vector<std::size_t> order = rank_hands(found.hands);
  out.hand = observe(found.hands[order.front()], found.hands.size());
  out.features = learned_head_features(head_, *out.hand, found.hands[order.front()]);
  out.probabilities = head_.predict(*out.hand);
  for (std::size_t k = 1; k < order.size(); ++k) {
    OtherHand other;
    other.hand = observe(found.hands[order[k]], found.hands.size());
    other.hand.selection = "not chosen: ranked " + std::to_string(k + 1) + " of " +
                           std::to_string(found.hands.size()) + " (" + other.hand.selection + ")";
    other.features = learned_head_features(head_, other.hand, found.hands[order[k]]);
    other.probabilities = head_.predict(other.hand);
    out.other_hands.push_back(std::move(other));
  }
  out.timings.emplace_back("head", watch.lap_ms());
  return out;
}

VideoInfo HandLandmarkClassifier::probe_video(const VideoInput& video,
                                              const VideoLimits& limits) const {
  return translate_opencv_errors("reading the video",
                                 [&] { return VideoFrames(video, limits).info(); });
}

void HandLandmarkClassifier::classify_video(const VideoInput& video, const VideoLimits& limits,
                                            const std::function<void(Frame)>& each) const {
  translate_opencv_errors("recognizing the video", [&] {
    VideoFrames frames(video, limits);
    // The hand the answer of the previous frame was about, which frames the next one's crop.
    std::optional<TrackedHand> previous;
    while (true) {
      Stopwatch watch;
      std::optional<VideoFrames::Frame> frame = frames.next();
      if (!frame) break;
      const double decode_ms = watch.lap_ms();
      TrackResult found;
      if (previous) found = tracker_.follow(frame->bgr, *previous);
      if (found.hands.empty()) {
        // Lost (or the first frame): the still-image search, its runs added to the failed look's.
        TrackResult searched = track(frame->bgr, video.roi);
        searched.landmark_forwards += found.landmark_forwards;
        searched.preprocess_ms += found.preprocess_ms;
        searched.landmarks_ms += found.landmarks_ms;
        found = std::move(searched);
      }
      previous.reset();
      if (!found.hands.empty()) previous = found.hands[rank_hands(found.hands).front()];
      Frame out;
      out.index = frame->index;
      out.time = frame->time;
      out.output = output_of(found, video.roi.has_value());
      out.output.image_note = std::move(frame->note);
      out.output.timings.insert(out.output.timings.begin(), {"decode", decode_ms});
      each(std::move(out));
    }
  });
}

std::shared_ptr<const GraspClassifier> load_hand_landmark_classifier(const std::string& directory,
                                                                     std::size_t instances,
                                                                     std::size_t max_pixels) {
  return std::make_shared<HandLandmarkClassifier>(read_hand_model_config(directory), instances,
                                                  max_pixels);
}

}  // namespace grasp
