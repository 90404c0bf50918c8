#pragma once

#include <atomic>
#include <optional>
#include <string>
#include <vector>

#include "error.h"
#include "grasp_classifier.h"

namespace grasp::test {

// A classifier that answers fixed probabilities, so service and API tests control p(g|i). An
// image equal to "bad" is refused as a decoder would refuse it, one equal to "busy" as a full
// inference queue refuses it (unavailable, with a time to come back).
class FakeClassifier : public GraspClassifier {
 public:
  FakeClassifier(std::vector<std::string> labels, Probabilities probabilities,
                 Probabilities prior = {})
      : probabilities_(std::move(probabilities)) {
    info_.name = "fake";
    info_.kind = "fake";
    info_.version = "1";
    info_.labels = std::move(labels);
    info_.prior = prior.empty() ? Probabilities(info_.labels.size(),
                                                1.0 / static_cast<double>(info_.labels.size()))
                                : std::move(prior);
  }

  const ModelInfo& info() const override { return info_; }

  ClassifierOutput classify(std::string_view encoded,
                            const std::optional<Roi>& roi) const override {
    ++calls_;
    last_roi_ = roi;
    if (encoded == "bad") throw Error(ErrorCode::kInvalidInput, "the image is corrupt");
    if (encoded == "busy") throw Error(ErrorCode::kUnavailable, "the server is busy", 1);
    ClassifierOutput out;
    out.probabilities = probabilities_;
    out.timings.emplace_back("classify", 0.0);
    for (const Probabilities& other : other_hands_) out.other_hands.push_back({{}, other, {}});
    return out;
  }

  // The features a learned head over it would read (ModelInfo::feature_dimensions).
  void set_feature_dimensions(std::size_t n) { info_.feature_dimensions = n; }

  // Each call also reports one other hand per entry, with these probabilities.
  void set_other_hands(std::vector<Probabilities> hands) { other_hands_ = std::move(hands); }

  // An image written "WxH" ("6300x6300") declares that size; others declare none.
  std::optional<ImageSize> declared_size(std::string_view encoded) const override {
    const auto x = encoded.find('x');
    if (x == std::string_view::npos) return std::nullopt;
    try {
      return ImageSize{std::stoll(std::string(encoded.substr(0, x))),
                       std::stoll(std::string(encoded.substr(x + 1)))};
    } catch (const std::logic_error&) {
      return std::nullopt;
    }
  }
  std::size_t max_pixels() const override { return max_pixels_; }
  void set_max_pixels(std::size_t limit) { max_pixels_ = limit; }

  int calls() const { return calls_; }
  std::optional<Roi> last_roi() const { return last_roi_; }

 private:
  ModelInfo info_;
  std::vector<Probabilities> other_hands_;
  Probabilities probabilities_;
  std::size_t max_pixels_ = 0;
  mutable std::atomic<int> calls_{0};
  mutable std::optional<Roi> last_roi_;
};

}  // namespace grasp::test
