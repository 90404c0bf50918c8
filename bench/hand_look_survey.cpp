// The measurements behind HandTracker's two shortcuts (the crop look and a palm's single look),
// printed so that anyone can rerun them: on the shared photos, the benchmark's 640x480 frame of
// apple_grasp.jpg, hand crops cut from each at 1.2, 1.4, 1.7 and 2 times the hand's box (as
// the HTTP benchmark cuts its hand crop at 1.4), and the 8 turned and mirrored copies of each.
//
// The reference answer of each image is the two-look search with both shortcuts off. A single
// look "is right" when it lies within 0.027 of that answer (mean landmark distance per side of
// the answer's crop; real hands drift up to 0.027 between two looks). For each image the survey
// prints the crop look's evidence, each palm's first look through the detector's orientation,
// whether the rule accepts it, and the forward passes a request makes before and after.
//
//   build/bench/hand_look_survey [MODELS_DIR [SHARED_DIR]]   (defaults as hand_pipeline_bench)

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>
#include <optional>
#include <string>
#include <vector>

#include "benchmark_frames.h"
#include "error.h"
#include "hand_crop.h"
#include "hand_model_config.h"
#include "hand_plausibility.h"
#include "hand_tracker.h"
#include "landmark_model.h"
#include "palm_detector.h"

namespace grasp {
namespace {

namespace fs = std::filesystem;

constexpr double kRightWithin = 0.027;

using test::camera_frame;
using test::dihedral_copy;
using test::hand_square;

// Where a point of `image` lands in dihedral_copy(image, v); pixel centres map onto pixel centres.
cv::Point2d dihedral_point(cv::Point2d p, cv::Size size, int v) {
  if (v >= 4) p.x = size.width - 1 - p.x;
  switch (v % 4) {
    case 1:
      return {size.height - 1 - p.y, p.x};
    case 2:
      return {size.width - 1 - p.x, size.height - 1 - p.y};
    case 3:
      return {p.y, size.width - 1 - p.x};
    default:
      return p;
  }
}

struct Networks {
  const PalmDetector& palms;
  const LandmarkModel& landmarks;
  const HandTracker& reference;  // both shortcuts off: the two-look search
  const HandTracker& tracker;    // as configured
};

struct Look {
  LookEvidence evidence;
  std::vector<cv::Point2d> points;
};

Look look_through(const Networks& n, const cv::Mat& image, const HandCrop& crop,
                  const PalmDetection* palm) {
  const CropLandmarks seen =
      n.landmarks.run(warp_hand_crop(image, crop, LandmarkModel::kInputSize));
  Look out;
  const cv::Matx23d to_image = crop_to_image(crop, LandmarkModel::kInputSize);
  for (const cv::Point3d& p : seen.points) out.points.push_back(apply(to_image, {p.x, p.y}));
  out.evidence = look_evidence(crop, out.points, seen.presence, assess_anatomy(seen.world), palm);
  return out;
}

// Totals of one rule over the survey.
struct Tally {
  int looks = 0, accepted = 0, right = 0, accepted_right = 0, accepted_wrong = 0;
  int accepted_without_hand = 0;
  double worst_accepted = 0.0;
  void add(bool accepts, std::optional<double> error) {
    ++looks;
    const bool is_right = error && *error <= kRightWithin;
    right += is_right;
    if (!accepts) return;
    ++accepted;
    if (!error) {
      ++accepted_without_hand;
      return;
    }
    accepted_right += is_right;
    accepted_wrong += !is_right;
    worst_accepted = std::max(worst_accepted, *error);
  }
  void print(const char* name) const {
    std::printf(
        "%s: %d looks, %d right; accepted %d (%d right, %d wrong, %d on images the reference "
        "finds no hand in), worst accepted %.4f\n",
        name, looks, right, accepted, accepted_right, accepted_wrong, accepted_without_hand,
        worst_accepted);
  }
};

struct Totals {
  Tally crop, first;
  int palm_before = 0, palm_after = 0, landmark_before = 0, landmark_after = 0, images = 0;
  int lost = 0, gained = 0, gained_right = 0, moved = 0;
};

// The reference's hand in an uncut photo, for the crops cut from it.
struct Answer {
  std::vector<cv::Point2d> points;
  double scale = 0.0;  // side of its final crop
};

// `uncut`: the answer for the photo `image` was cut from, already in `image`'s pixels; it stands
// in where the reference finds no hand in the cut (the palm detector misses many tight crops).
void survey(const Networks& n, const std::string& name, const cv::Mat& image, const Answer* uncut,
            Totals& totals) {
  const TrackResult reference = n.reference.track(image, std::nullopt);
  const TrackResult fast = n.tracker.track(image, std::nullopt);
  std::optional<std::vector<cv::Point2d>> answer;
  double scale = 0.0;
  bool from_uncut = false;
  if (!reference.hands.empty()) {
    answer.emplace();
    for (const cv::Point3d& p : reference.hands.front().points) answer->emplace_back(p.x, p.y);
    scale = reference.hands.front().crop.side;
  } else if (uncut != nullptr) {
    answer = uncut->points;
    scale = uncut->scale;
    from_uncut = true;
  }
  const auto error = [&](const std::vector<cv::Point2d>& points) -> std::optional<double> {
    if (!answer) return std::nullopt;
    return skeleton_disagreement(points, *answer, scale);
  };
  std::optional<double> fast_error;
  if (!fast.hands.empty()) {
    std::vector<cv::Point2d> points;
    for (const cv::Point3d& p : fast.hands.front().points) points.emplace_back(p.x, p.y);
    fast_error = error(points);
  }
  ++totals.images;
  totals.palm_before += reference.palm_forwards;
  totals.landmark_before += reference.landmark_forwards;
  totals.palm_after += fast.palm_forwards;
  totals.landmark_after += fast.landmark_forwards;
  const bool found = !reference.hands.empty();
  const bool lost = found && fast.hands.empty();
  const bool gained = !found && !fast.hands.empty();
  const bool moved = fast_error && *fast_error > kRightWithin;
  totals.lost += lost;
  totals.gained += gained;
  totals.gained_right += gained && from_uncut && !moved;
  totals.moved += moved;
  std::printf("%-44s %4dx%-4d runs %d+%d -> %d+%d  %s%s%s\n", name.c_str(), image.cols, image.rows,
              reference.palm_forwards, reference.landmark_forwards, fast.palm_forwards,
              fast.landmark_forwards,
              fast.hands.empty() ? "no hand" : ("by " + fast.hands.front().found_by).c_str(),
              lost     ? ", LOST the reference's hand"
              : gained ? ", found a hand the reference missed"
                       : "",
              moved ? " (MOVED from the answer)" : "");
  if (from_uncut) std::printf("    (answer: the uncut photo's, the reference found none here)\n");

  const auto show = [](const char* what, const Look& l, bool accepts, std::optional<double> err) {
    const LookEvidence& e = l.evidence;
    std::printf("    %-12s presence %.4f anatomy %.2f tilt %5.1f framing %.2f offset %.3f", what,
                e.presence, e.anatomy, e.tilt_degrees, e.framing, e.offset);
    if (e.keypoint_disagreement) std::printf(" keypoints %.3f", *e.keypoint_disagreement);
    std::printf(" -> %s", accepts ? "accept" : "reject");
    if (err) std::printf(", %.4f from the answer%s", *err, *err <= kRightWithin ? "" : " (wrong)");
    std::printf("\n");
  };
  const Look crop = look_through(n, image, crop_look_crop(image.size()), nullptr);
  const bool crop_accepts = crop_look_suffices(crop.evidence);
  totals.crop.add(crop_accepts, error(crop.points));
  show("crop look", crop, crop_accepts, error(crop.points));

  const std::vector<PalmDetection> palms =
      n.palms.detect(image, n.tracker.options().min_palm_score);
  for (std::size_t i = 0; i < palms.size() && i < 3; ++i) {
    const Look first = look_through(n, image, hand_crop_from_palm(palms[i]), &palms[i]);
    const bool accepts = first_look_suffices(first.evidence);
    totals.first.add(accepts, error(first.points));
    show(("palm " + std::to_string(i)).c_str(), first, accepts, error(first.points));
  }
}

int run(const fs::path& models, const fs::path& shared) {
  const HandModelConfig config = read_hand_model_config(models.string());
  HandTrackerOptions reference_options = config.tracker;
  reference_options.crop_first = false;
  reference_options.single_look = false;
  const PalmDetector palms((models / config.palm_detector).string(), 1);
  const LandmarkModel landmarks((models / config.landmark_model).string(), 1);
  const HandTracker reference(palms, landmarks, reference_options);
  const HandTracker tracker(palms, landmarks, config.tracker);
  const Networks n{palms, landmarks, reference, tracker};
  const fs::path images = shared / "data" / "images";
  struct Source {
    std::string name;
    cv::Mat image;
  };
  std::vector<Source> sources;
  for (const char* name :
       {"apple_grasp.jpg", "pexels-daria-shevtsova-1578238.jpg", "pexels-natalie-3759656.jpg",
        "pexels-ricardo-utsumi-1314554.jpg", "cat.bmp", "parrot.jpg"}) {
    const cv::Mat image = cv::imread((images / name).string());
    if (image.empty()) {
      std::fprintf(stderr, "hand_look_survey: cannot read %s\n", (images / name).c_str());
      return 1;
    }
    sources.push_back({name, image});
    if (sources.size() == 1) sources.push_back({"apple_grasp 640x480 frame", camera_frame(image)});
  }
  Totals totals;
  for (const Source& source : sources) {
    struct Cut {
      std::string name;
      cv::Mat image;
      std::optional<Answer> uncut;
    };
    std::vector<Cut> cuts = {{source.name, source.image, std::nullopt}};
    const TrackResult found = n.reference.track(source.image, std::nullopt);
    cv::Rect previous;
    for (double margin : {1.2, 1.4, 1.7, 2.0}) {
      if (found.hands.empty()) break;
      const TrackedHand& hand = found.hands.front();
      const cv::Rect square = hand_square(hand.points, source.image.size(), margin);
      // A large hand clamps several margins to the same square; it is surveyed once.
      if (square == previous) continue;
      previous = square;
      char label[96];
      std::snprintf(label, sizeof label, "%s crop %.1fx", source.name.c_str(), margin);
      Answer answer{{}, hand.crop.side};
      for (const cv::Point3d& p : hand.points)
        answer.points.emplace_back(p.x - square.x, p.y - square.y);
      cuts.push_back({label, source.image(square).clone(), answer});
    }
    for (const Cut& cut : cuts) {
      for (int v = 0; v < 8; ++v) {
        const char* copies[] = {"",          " turned 90",   " turned 180",   " turned 270",
                                " mirrored", " mirrored 90", " mirrored 180", " mirrored 270"};
        Answer mapped;
        if (cut.uncut) {
          mapped = *cut.uncut;
          for (cv::Point2d& p : mapped.points) p = dihedral_point(p, cut.image.size(), v);
        }
        survey(n, cut.name + copies[v], dihedral_copy(cut.image, v), cut.uncut ? &mapped : nullptr,
               totals);
      }
    }
  }
  std::printf("\n");
  totals.crop.print("crop look");
  totals.first.print("palm first look");
  std::printf(
      "%d images: palm runs %d -> %d, landmark runs %d -> %d; hands lost %d, gained %d (%d where "
      "the uncut photo's answer confirms them), moved more than %.3f from the answer %d\n",
      totals.images, totals.palm_before, totals.palm_after, totals.landmark_before,
      totals.landmark_after, totals.lost, totals.gained, totals.gained_right, kRightWithin,
      totals.moved);
  return 0;
}

}  // namespace
}  // namespace grasp

int main(int argc, char** argv) {
  namespace fs = std::filesystem;
  const char* models_env = std::getenv("GRASP_MODELS_DIR");
  const char* shared_env = std::getenv("GRASP_SHARED_DIR");
  const fs::path models =
      argc > 1
          ? fs::path(argv[1])
          : fs::path(models_env && *models_env ? models_env : GRASP_DEFAULT_MODELS_DIR) / "default";
  const fs::path shared =
      argc > 2 ? fs::path(argv[2])
               : fs::path(shared_env && *shared_env ? shared_env : GRASP_DEFAULT_SHARED_DIR);
  try {
    return grasp::run(models, shared);
  } catch (const grasp::Error& e) {
    std::fprintf(stderr, "hand_look_survey: %s\n", e.what());
    return 1;
  }
}
