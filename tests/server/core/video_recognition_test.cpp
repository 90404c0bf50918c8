#include "video_recognition.h"

#include <gtest/gtest.h>

#include <memory>

#include "error.h"
#include "expect_error.h"
#include "fake_classifier.h"
#include "memory_repository.h"

namespace grasp {
namespace {

const std::vector<std::string> kLabels = {"medium_wrap", "power_sphere"};

// A classifier whose video is a list of per-frame p(g|i), at 10 fps; an empty entry is a frame
// without a hand (its output is the prior, as the hand classifier's is).
class FakeVideoClassifier : public test::FakeClassifier {
 public:
  explicit FakeVideoClassifier(std::vector<Probabilities> frames)
      : FakeClassifier(kLabels, {0.5, 0.5}), frames_(std::move(frames)) {}

  VideoInfo probe_video(const VideoInput&, const VideoLimits& limits) const override {
    if (frames_.size() > limits.max_frames) throw Error(ErrorCode::kTooLarge, "too many frames");
    VideoInfo info;
    info.fps = 10.0;
    info.frames = info.sampled_frames = frames_.size();
    info.seconds = static_cast<double>(frames_.size()) / 10.0;
    return info;
  }
  void classify_video(const VideoInput& video, const VideoLimits& limits,
                      const std::function<void(Frame)>& each) const override {
    probe_video(video, limits);
    for (std::size_t i = 0; i < frames_.size(); ++i) {
      Frame frame;
      frame.index = i;
      frame.time = static_cast<double>(i) / 10.0;
      frame.output.probabilities = frames_[i].empty() ? info().prior : frames_[i];
      if (!frames_[i].empty()) frame.output.hand = HandObservation{};
      frame.output.network_runs = {{"landmark_model", 1}, {"palm_detector", i == 0 ? 1 : 0}};
      each(std::move(frame));
    }
  }

 private:
  std::vector<Probabilities> frames_;
};

class VideoRecognitionTest : public ::testing::Test {
 protected:
  VideoRecognitionTest() {
    ObjectAffordance mug;
    mug.name = "mug";
    mug.counts = {{"medium_wrap", 9}, {"power_sphere", 1}};
    repository_.add(mug);
    ObjectAffordance ball;
    ball.name = "ball";
    ball.counts = {{"medium_wrap", 1}, {"power_sphere", 9}};
    repository_.add(ball);
  }

  void serve(std::vector<Probabilities> frames) {
    serving_.serve(
        serving_model(std::make_shared<FakeVideoClassifier>(std::move(frames)), "fingerprint"));
  }

  test::MemoryRepository repository_;
  ServingModelSlot serving_;
  ObjectLookup objects_{repository_};
  RecognitionService recognition_{serving_, objects_};
  VideoRecognitionService service_{serving_, recognition_, VideoLimits{}};
};

TEST(ObjectAt, TheLaterSpanWinsAndTheObjectHoldsElsewhere) {
  VideoRecognitionRequest request;
  request.object = "cup";
  request.objects = {{0.0, 2.0, "mug"}, {1.5, 3.0, "ball"}};
  EXPECT_EQ(object_at(request, 0.5), "mug");
  EXPECT_EQ(object_at(request, 1.7), "ball");
  EXPECT_EQ(object_at(request, 3.0), "ball");
  EXPECT_EQ(object_at(request, 3.1), "cup");
}

TEST_F(VideoRecognitionTest, EachFrameIsFusedWithTheObjectOfItsTimeAndHandedOnInOrder) {
  // The image is unsure throughout; the object changes at 0.5 s, and with it the grasp.
  serve(std::vector<Probabilities>(10, {0.5, 0.5}));
  VideoRecognitionRequest request;
  request.objects = {{0.0, 0.45, "mug"}, {0.5, 1.0, "ball"}};
  std::vector<std::size_t> seen;
  const VideoRecognition result = service_.recognize(request, [&](const FrameRecognition& f) {
    seen.push_back(f.index);
    EXPECT_EQ(f.recognition.best, f.time < 0.5 ? 0u : 1u) << f.time;
  });
  EXPECT_EQ(seen, (std::vector<std::size_t>{0, 1, 2, 3, 4, 5, 6, 7, 8, 9}));
  EXPECT_EQ(result.frames, 10u);
  EXPECT_EQ(result.network_runs, (NetworkRuns{{"landmark_model", 10}, {"palm_detector", 1}}));
  ASSERT_EQ(result.segments.size(), 2u);
  EXPECT_EQ(result.segments[0].object, "mug");
  EXPECT_EQ(result.segments[0].last, 4u);
  EXPECT_EQ(result.segments[1].object, "ball");
  EXPECT_EQ(result.segments[1].grasp, 1u);
  EXPECT_NEAR(result.segments[1].mean_probability, 0.9, 1e-9);
}

// A video whose client went away (or whose server's drain stopped waiting) stops at its next
// frame, and one already abandoned while it waited in the queue reads no frame at all.
TEST_F(VideoRecognitionTest, AnAbandonedVideoStopsAtItsNextFrame) {
  serve(std::vector<Probabilities>(10, {0.9, 0.1}));
  VideoRecognitionRequest request;
  std::size_t seen = 0;
  request.abandoned = [&seen] { return seen >= 3; };
  EXPECT_GRASP_ERROR(service_.recognize(request, [&](const FrameRecognition&) { ++seen; }),
                     ErrorCode::kUnavailable, "its client went away");
  EXPECT_EQ(seen, 3u);
  seen = 0;
  request.abandoned = [] { return true; };
  EXPECT_GRASP_ERROR(service_.recognize(request, [&](const FrameRecognition&) { ++seen; }),
                     ErrorCode::kUnavailable, "stopped");
  EXPECT_EQ(seen, 0u);
}

// Each video holds a worker while it lasts: past max_running at once, one is refused (with a
// retry hint) before it reads a frame, and a turn is given back however its video ended.
TEST_F(VideoRecognitionTest, NoMoreVideosRunAtOnceThanAllowed) {
  serve(std::vector<Probabilities>(3, {0.9, 0.1}));
  VideoRecognitionService one_at_a_time{serving_, recognition_, VideoLimits{}, 1};
  std::size_t seen = 0;
  const auto count = [&seen](const FrameRecognition&) { ++seen; };
  {
    const VideoRecognitionService::Turn held = one_at_a_time.take_turn();
    try {
      one_at_a_time.recognize({}, count);
      ADD_FAILURE() << "a second video ran";
    } catch (const Error& e) {
      EXPECT_EQ(e.code(), ErrorCode::kUnavailable);
      EXPECT_STREQ(e.what(),
                   "1 video is being recognized, as many as this server runs at once (each holds "
                   "an inference worker while it lasts); retry later");
      EXPECT_GT(e.retry_after_seconds(), 0);
    }
    EXPECT_EQ(seen, 0u);
    EXPECT_EQ(one_at_a_time.recognize(held, {}, count).frames, 3u) << "on the turn it holds";
  }
  VideoRecognitionRequest abandoned;
  abandoned.abandoned = [] { return true; };
  EXPECT_THROW(one_at_a_time.recognize(abandoned, count), Error);
  EXPECT_EQ(one_at_a_time.recognize({}, count).frames, 3u) << "both turns were given back";
  // Without a limit (0), any number at once.
  const VideoRecognitionService::Turn a = service_.take_turn();
  const VideoRecognitionService::Turn b = service_.take_turn();
  EXPECT_EQ(service_.recognize({}, count).frames, 3u);
}

TEST_F(VideoRecognitionTest, FramesWithoutAHandAreNoGraspBetweenSegments) {
  serve({{0.9, 0.1}, {0.9, 0.1}, {0.9, 0.1}, {}, {}, {}, {0.9, 0.1}, {0.9, 0.1}});
  const VideoRecognition result = service_.recognize({}, [](const FrameRecognition&) {});
  ASSERT_EQ(result.segments.size(), 2u);
  EXPECT_EQ(result.segments[0].last, 2u);
  EXPECT_DOUBLE_EQ(result.segments[0].end, 0.3);
  EXPECT_EQ(result.segments[1].first, 6u);
}

TEST_F(VideoRecognitionTest, BadOptionsAndNoModelAreRefusedBeforeTheVideoIsRead) {
  serve({{0.9, 0.1}});
  VideoRecognitionRequest request;
  request.smoothing = 2.0;
  EXPECT_THROW(service_.check(request), Error);
  request = {};
  request.objects = {{2.0, 1.0, "mug"}};
  EXPECT_THROW(service_.check(request), Error);
  request = {};
  request.segments.switch_cost = -1.0;
  EXPECT_THROW(service_.check(request), Error);
  ServingModelSlot empty;
  VideoRecognitionService unserved{empty, recognition_, VideoLimits{}};
  try {
    unserved.check({});
    FAIL() << "no error";
  } catch (const Error& e) {
    EXPECT_EQ(e.code(), ErrorCode::kUnavailable);
  }
}

TEST_F(VideoRecognitionTest, TheServiceLimitsReachTheClassifier) {
  serve(std::vector<Probabilities>(5, {0.9, 0.1}));
  VideoLimits limits;
  limits.max_frames = 4;
  VideoRecognitionService limited{serving_, recognition_, limits};
  try {
    limited.check({});
    FAIL() << "no error";
  } catch (const Error& e) {
    EXPECT_EQ(e.code(), ErrorCode::kTooLarge);
  }
}

}  // namespace
}  // namespace grasp
