// The inference workers behind a bounded queue, through HTTP: a full queue answers 503 with
// Retry-After at once instead of letting clients pile up, /metrics shows the queue, and the
// images of a batch run side by side.
#include <gtest/gtest.h>

#include <condition_variable>
#include <future>
#include <mutex>
#include <thread>

#include "api_server.h"
#include "eventually.h"
#include "fake_classifier.h"
#include "fake_clock.h"
#include "metrics_text.h"

namespace grasp {
namespace {

using test::is_error;
using test::sample;

// A classifier that holds every image until the test opens it, and counts how many it holds at
// once. Opens itself when destroyed, so a failing test does not hang.
class GatedClassifier : public test::FakeClassifier {
 public:
  GatedClassifier() : FakeClassifier({"medium_wrap", "tripod"}, {0.7, 0.3}) {}
  ~GatedClassifier() override { open(); }

  ClassifierOutput classify(std::string_view encoded,
                            const std::optional<Roi>& roi) const override {
    std::unique_lock<std::mutex> lock(mutex_);
    ++held_;
    most_held_ = std::max(most_held_, held_);
    changed_.notify_all();
    changed_.wait(lock, [this] { return open_; });
    --held_;
    lock.unlock();
    if (clock_) clock_->advance(seconds_per_image_);
    return FakeClassifier::classify(encoded, roi);
  }

  void open() {
    std::lock_guard<std::mutex> lock(mutex_);
    open_ = true;
    changed_.notify_all();
  }
  void close() {
    std::lock_guard<std::mutex> lock(mutex_);
    open_ = false;
  }
  // Each image, once let through, takes `seconds` of the clock: a slow model without sleeping.
  void set_cost(test::FakeClock* clock, int seconds) {
    clock_ = clock;
    seconds_per_image_ = seconds;
  }
  // Waits (up to ten seconds) until `n` images are held; false if they never were.
  bool wait_until_holding(int n) const {
    std::unique_lock<std::mutex> lock(mutex_);
    return changed_.wait_for(lock, std::chrono::seconds(10), [&] { return held_ >= n; });
  }
  int most_held() const {
    std::lock_guard<std::mutex> lock(mutex_);
    return most_held_;
  }

 private:
  mutable std::mutex mutex_;
  mutable std::condition_variable changed_;
  bool open_ = false;
  mutable int held_ = 0;
  mutable int most_held_ = 0;
  test::FakeClock* clock_ = nullptr;
  int seconds_per_image_ = 0;
};

test::ApiServer::Setup with_workers(std::shared_ptr<GatedClassifier> model, std::size_t threads,
                                    std::size_t queue) {
  test::ApiServer::Setup s;
  s.seed = true;
  s.model = std::move(model);
  s.workers = true;
  s.options.threads = threads;
  s.options.queue = queue;
  return s;
}

using test::eventually;

TEST(OverloadTest, AFullQueueAnswers503WithRetryAfterAndTheQueuedOnesFinish) {
  auto model = std::make_shared<GatedClassifier>();
  test::ApiServer server(with_workers(model, 1, 1));
  auto post = [&server] {
    return server.client().Post("/v1/recognize?object=mug", "image", "image/png");
  };
  auto running = std::async(std::launch::async, post);
  ASSERT_TRUE(model->wait_until_holding(1));
  auto queued = std::async(std::launch::async, post);
  auto metrics = [&server] { return server.client().Get("/metrics")->body; };
  ASSERT_TRUE(eventually([&] { return sample(metrics(), "grasp_inference_queue_depth") == 1; }));

  auto refused = post();
  EXPECT_TRUE(is_error(refused, 503, "unavailable", "busy"));
  ASSERT_TRUE(refused);
  ASSERT_TRUE(refused->has_header("Retry-After"));
  const int retry_after = std::stoi(refused->get_header_value("Retry-After"));
  EXPECT_GE(retry_after, 1);
  EXPECT_LE(retry_after, 60);

  const std::string text = metrics();
  EXPECT_EQ(sample(text, "grasp_inference_workers"), 1);
  EXPECT_EQ(sample(text, "grasp_inference_workers_busy"), 1);
  EXPECT_EQ(sample(text, "grasp_inference_queue_capacity"), 1);
  EXPECT_EQ(sample(text, "grasp_inference_rejected_total"), 1);
  // Cheap requests are not held up by the full queue.
  auto objects = server.client().Get("/v1/objects");
  ASSERT_TRUE(objects);
  EXPECT_EQ(objects->status, 200);

  model->open();
  for (auto* pending : {&running, &queued}) {
    auto answer = pending->get();
    ASSERT_TRUE(answer) << httplib::to_string(answer.error());
    EXPECT_EQ(answer->status, 200) << answer->body;
  }
  const std::string after = metrics();
  EXPECT_EQ(sample(after, "grasp_inference_queue_depth"), 0);
  EXPECT_EQ(sample(after, "grasp_inference_completed_total"), 2);
  EXPECT_EQ(model->most_held(), 1);  // one worker: never two networks at once
}

TEST(OverloadTest, RetryAfterIsTheQueuesExpectedWaitAtTheRecentPace) {
  test::FakeClock clock;
  auto model = std::make_shared<GatedClassifier>();
  model->set_cost(&clock, 5);
  auto setup = with_workers(model, 1, 1);
  setup.clock = clock.clock();
  test::ApiServer server(setup);
  auto post = [&server] {
    return server.client().Post("/v1/recognize?object=mug", "image", "image/png");
  };
  // The recent pace: 5 s an image.
  model->open();
  for (int i = 0; i < 3; ++i) ASSERT_EQ(post()->status, 200);
  model->close();
  auto running = std::async(std::launch::async, post);
  ASSERT_TRUE(model->wait_until_holding(1));
  auto queued = std::async(std::launch::async, post);
  ASSERT_TRUE(eventually([&] { return server.recognition().worker_stats().waiting == 1; }));
  // The image running has 5 s to go and the one waiting takes 5 s more, on one worker.
  auto refused = post();
  ASSERT_TRUE(is_error(refused, 503, "unavailable", "busy"));
  EXPECT_EQ(refused->get_header_value("Retry-After"), "10");
  model->open();
  for (auto* pending : {&running, &queued}) EXPECT_EQ(pending->get()->status, 200);
}

TEST(OverloadTest, TheImagesOfABatchRunSideBySide) {
  auto model = std::make_shared<GatedClassifier>();
  test::ApiServer server(with_workers(model, 2, 4));
  auto batch = std::async(std::launch::async, [&server] {
    const std::string body = R"({"images": [")" + std::string("aW1n") + R"(", "aW1n", "aW1n"],
                                 "object": "mug"})";
    return server.client().Post("/v1/recognize", body, "application/json");
  });
  ASSERT_TRUE(model->wait_until_holding(2));
  model->open();
  auto answer = batch.get();
  ASSERT_TRUE(answer) << httplib::to_string(answer.error());
  ASSERT_EQ(answer->status, 200) << answer->body;
  const auto body = test::json_of(answer);
  ASSERT_EQ(body["results"].size(), 3u);
  for (const auto& result : body["results"]) {
    EXPECT_EQ(result["fused"].size(), 2u);
    EXPECT_TRUE(result["timings_ms"].contains("queue")) << result["timings_ms"];
  }
  EXPECT_EQ(model->most_held(), 2);
}

TEST(OverloadTest, ABatchThatDoesNotFitIsRefusedWhole) {
  auto model = std::make_shared<GatedClassifier>();
  test::ApiServer server(with_workers(model, 1, 2));
  auto post = [&server] {
    return server.client().Post("/v1/recognize?object=mug", "image", "image/png");
  };
  auto running = std::async(std::launch::async, post);
  ASSERT_TRUE(model->wait_until_holding(1));
  auto queued = std::async(std::launch::async, post);
  ASSERT_TRUE(eventually([&] { return server.recognition().worker_stats().waiting == 1; }));
  // One place is left; a batch of two does not take it half.
  const std::string body = R"({"images": ["aW1n", "aW1n"], "object": "mug"})";
  EXPECT_TRUE(is_error(server.client().Post("/v1/recognize", body, "application/json"), 503,
                       "unavailable", "busy"));
  model->open();
  for (auto* pending : {&running, &queued}) {
    auto answer = pending->get();
    ASSERT_TRUE(answer);
    EXPECT_EQ(answer->status, 200);
  }
  EXPECT_EQ(model->calls(), 2);  // no image of the refused batch ran
}

}  // namespace
}  // namespace grasp
