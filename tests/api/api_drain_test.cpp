// Graceful drain (what SIGTERM does in main.cpp): in-flight requests finish, new ones get 503.
#include <gtest/gtest.h>

#include <future>
#include <thread>

#include "api_server.h"
#include "fake_classifier.h"

namespace grasp {
namespace {

using test::is_error;

// A classifier that takes `delay` per image, so a request is surely in flight.
class SlowClassifier : public test::FakeClassifier {
 public:
  explicit SlowClassifier(std::chrono::milliseconds delay)
      : FakeClassifier({"medium_wrap", "tripod"}, {0.7, 0.3}), delay_(delay) {}
  ClassifierOutput classify(std::string_view encoded,
                            const std::optional<Roi>& roi) const override {
    started_ = true;
    std::this_thread::sleep_for(delay_);
    return FakeClassifier::classify(encoded, roi);
  }
  bool started() const { return started_; }

 private:
  std::chrono::milliseconds delay_;
  mutable std::atomic<bool> started_{false};
};

test::ApiServer::Setup slow_setup(std::shared_ptr<SlowClassifier> model) {
  test::ApiServer::Setup s;
  s.seed = true;
  s.model = std::move(model);
  return s;
}

void wait_for(const std::function<bool()>& condition) {
  const auto deadline = std::chrono::steady_clock::now() + std::chrono::seconds(10);
  while (!condition() && std::chrono::steady_clock::now() < deadline) {
    std::this_thread::sleep_for(std::chrono::milliseconds(1));
  }
}

TEST(DrainTest, InFlightFinishesAndNewRequestsGet503) {
  auto model = std::make_shared<SlowClassifier>(std::chrono::milliseconds(800));
  test::ApiServer server(slow_setup(model));
  auto slow = std::async(std::launch::async, [&server] {
    return server.client().Post("/v1/recognize?object=mug", "image", "image/png");
  });
  wait_for([&] { return model->started(); });
  ASSERT_TRUE(model->started());

  auto drained = std::async(std::launch::async,
                            [&server] { server.server().drain(std::chrono::seconds(10)); });
  wait_for([&] { return server.server().draining(); });
  auto client = server.client();
  EXPECT_TRUE(is_error(client.Get("/v1/objects"), 503, "unavailable", "shutting down"));
  auto health = client.Get("/health");
  ASSERT_TRUE(health);
  EXPECT_EQ(health->status, 503);  // a load balancer takes the instance out
  EXPECT_EQ(health->get_header_value("Retry-After"), "1");

  auto answer = slow.get();
  ASSERT_TRUE(answer) << httplib::to_string(answer.error());
  EXPECT_EQ(answer->status, 200) << answer->body;
  EXPECT_NE(answer->body.find("medium_wrap"), std::string::npos);
  drained.get();
  wait_for([&] { return !server.running(); });  // listen() returns soon after stop()
  EXPECT_FALSE(server.running());
}

TEST(DrainTest, StopsAfterTheTimeoutEvenIfARequestHangs) {
  auto model = std::make_shared<SlowClassifier>(std::chrono::milliseconds(1500));
  test::ApiServer server(slow_setup(model));
  auto slow = std::async(std::launch::async, [&server] {
    return server.client().Post("/v1/recognize?object=mug", "image", "image/png");
  });
  wait_for([&] { return model->started(); });
  const auto start = std::chrono::steady_clock::now();
  server.server().drain(std::chrono::milliseconds(100));
  const auto waited = std::chrono::steady_clock::now() - start;
  EXPECT_LT(waited, std::chrono::milliseconds(1200));
  EXPECT_GE(waited, std::chrono::milliseconds(100));
  slow.get();
}

// A video of 1000 frames at 20 ms each: 20 s of work, far past any drain in these tests.
class EndlessVideoClassifier : public test::FakeClassifier {
 public:
  EndlessVideoClassifier() : FakeClassifier({"medium_wrap", "tripod"}, {0.7, 0.3}) {}
  VideoInfo probe_video(const VideoInput&, const VideoLimits&) const override {
    VideoInfo info;
    info.fps = 10.0;
    info.frames = info.sampled_frames = kFrames;
    info.seconds = kFrames / 10.0;
    return info;
  }
  void classify_video(const VideoInput&, const VideoLimits&,
                      const std::function<void(Frame)>& each) const override {
    for (std::size_t i = 0; i < kFrames; ++i) {
      started_ = true;
      std::this_thread::sleep_for(std::chrono::milliseconds(20));
      Frame frame;
      frame.index = i;
      frame.time = static_cast<double>(i) / 10.0;
      frame.output.probabilities = {0.7, 0.3};
      each(std::move(frame));
    }
  }
  bool started() const { return started_; }

 private:
  static constexpr std::size_t kFrames = 1000;
  mutable std::atomic<bool> started_{false};
};

// A video would hold the process, and its port, for as long as its frames take: the drain tells
// it to stop before its deadline, and it stops at its next frame.
TEST(DrainTest, AVideoStillRunningStopsBeforeTheDrainsDeadline) {
  auto model = std::make_shared<EndlessVideoClassifier>();
  test::ApiServer::Setup setup;
  setup.seed = true;
  setup.model = model;
  test::ApiServer server(setup);
  auto video = std::async(std::launch::async, [&server] {
    return server.client().Post("/v1/recognize/video?object=mug", "x", "video/mp4");
  });
  wait_for([&] { return model->started(); });
  const auto start = std::chrono::steady_clock::now();
  server.server().drain(std::chrono::milliseconds(800));
  EXPECT_LT(std::chrono::steady_clock::now() - start, std::chrono::milliseconds(1500));
  EXPECT_TRUE(is_error(video.get(), 503, "unavailable", "the video's recognition stopped"));
}

}  // namespace
}  // namespace grasp
