#include "learned_head.h"

#include <gtest/gtest.h>

#include <cmath>
#include <memory>
#include <string>
#include <vector>

#include "learned_heads.h"

namespace grasp {
namespace {

const std::vector<std::string> kLabels = {"medium_wrap", "power_sphere"};

// A base model whose features are read from the "image": "f:0.5,2" gives the features {0.5, 2},
// "f:" none (as when no hand is found). A video's frames are such images.
class FeatureBase : public GraspClassifier {
 public:
  FeatureBase() {
    info_.name = "base";
    info_.kind = "fake";
    info_.labels = {"medium_wrap", "power_sphere", "lateral"};
    info_.prior = {0.2, 0.3, 0.5};
    info_.feature_dimensions = 1;
  }
  const ModelInfo& info() const override { return info_; }
  ClassifierOutput classify(std::string_view encoded, const std::optional<Roi>&) const override {
    ClassifierOutput out;
    out.probabilities = {0.1, 0.1, 0.8};
    std::string rest(encoded.substr(2));
    for (std::size_t at = 0; !rest.empty() && at != std::string::npos;) {
      const std::size_t comma = rest.find(',', at);
      out.features.push_back(std::stof(rest.substr(at, comma - at)));
      at = comma == std::string::npos ? comma : comma + 1;
    }
    out.other_hands.push_back({{}, {0.3, 0.3, 0.4}, {-3.0F}});
    return out;
  }
  VideoInfo probe_video(const VideoInput& video, const VideoLimits&) const override {
    VideoInfo info;
    info.frames = info.sampled_frames = video.frames.size();
    return info;
  }
  void classify_video(const VideoInput& video, const VideoLimits&,
                      const std::function<void(Frame)>& each) const override {
    for (std::size_t i = 0; i < video.frames.size(); ++i) {
      each({i, static_cast<double>(i), classify(video.frames[i], std::nullopt)});
    }
  }

 private:
  ModelInfo info_;
};

// p(medium_wrap) = sigmoid(2x) over the base's one feature x.
LearnedHeadClassifier classifier() {
  return LearnedHeadClassifier(std::make_shared<FeatureBase>(),
                               test::one_feature_head(4, "base", kLabels));
}

TEST(LearnedHeadTest, ItsLabelsAndPriorAreTheHeadsAndItsNameSaysWhatItIsBuiltOn) {
  const LearnedHeadClassifier learned = classifier();
  EXPECT_EQ(learned.info().name, "base+learned-v4");
  EXPECT_EQ(learned.info().kind, "learned_head");
  EXPECT_EQ(learned.info().labels, kLabels);
  EXPECT_EQ(learned.info().prior, (Probabilities{0.75, 0.25}));
}

TEST(LearnedHeadTest, TheHeadReplacesTheBasesProbabilitiesForTheHandAndEveryOtherHand) {
  const ClassifierOutput out = classifier().classify("f:1", std::nullopt);
  ASSERT_EQ(out.probabilities.size(), 2U);
  EXPECT_NEAR(out.probabilities[0], 1.0 / (1.0 + std::exp(-2.0)), 1e-9);
  EXPECT_NEAR(out.probabilities[0] + out.probabilities[1], 1.0, 1e-12);
  ASSERT_EQ(out.other_hands.size(), 1U);
  EXPECT_NEAR(out.other_hands[0].probabilities[0], 1.0 / (1.0 + std::exp(6.0)), 1e-9);
  EXPECT_FALSE(out.note.has_value());
  EXPECT_EQ(out.timings.back().first, "learned_head");
}

TEST(LearnedHeadTest, NoFeaturesGiveTheHeadsPriorAndSaySo) {
  const ClassifierOutput out = classifier().classify("f:", std::nullopt);
  EXPECT_EQ(out.probabilities, (Probabilities{0.75, 0.25}));
  ASSERT_TRUE(out.note.has_value());
  EXPECT_NE(out.note->find("no features"), std::string::npos) << *out.note;
}

TEST(LearnedHeadTest, FeaturesOfAnotherLayoutGiveThePriorAndTheNoteNamesBothSizes) {
  const ClassifierOutput out = classifier().classify("f:1,2", std::nullopt);
  EXPECT_EQ(out.probabilities, (Probabilities{0.75, 0.25}));
  ASSERT_TRUE(out.note.has_value());
  EXPECT_NE(out.note->find("reads 1 features and the base model gives 2"), std::string::npos)
      << *out.note;
}

TEST(LearnedHeadTest, EveryFrameOfAVideoIsAnsweredByTheHeadAsAnImageWouldBe) {
  const LearnedHeadClassifier learned = classifier();
  VideoInput video;
  video.frames = {"f:1", "f:", "f:-1"};
  EXPECT_EQ(learned.probe_video(video, {}).sampled_frames, 3U);
  std::vector<GraspClassifier::Frame> frames;
  learned.classify_video(video, {},
                         [&](GraspClassifier::Frame frame) { frames.push_back(std::move(frame)); });
  ASSERT_EQ(frames.size(), 3U);
  for (std::size_t i = 0; i < frames.size(); ++i) {
    EXPECT_EQ(frames[i].index, i);
    EXPECT_EQ(frames[i].output.probabilities,
              learned.classify(video.frames[i], std::nullopt).probabilities)
        << "frame " << i;
  }
  EXPECT_GT(frames[0].output.probabilities[0], 0.5);
  EXPECT_EQ(frames[1].output.probabilities, (Probabilities{0.75, 0.25}));
  EXPECT_LT(frames[2].output.probabilities[0], 0.5);
}

}  // namespace
}  // namespace grasp
