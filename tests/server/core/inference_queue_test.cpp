#include "inference_queue.h"

#include <gtest/gtest.h>

#include <atomic>
#include <chrono>
#include <future>
#include <stdexcept>
#include <thread>

#include "error.h"
#include "eventually.h"
#include "expect_error.h"
#include "fake_clock.h"

namespace grasp {
namespace {

// Holds the jobs that wait on it until opened; opens itself when destroyed so no test hangs.
class Gate {
 public:
  ~Gate() { open(); }
  void open() {
    {
      std::lock_guard<std::mutex> lock(mutex_);
      open_ = true;
    }
    opened_.notify_all();
  }
  void wait() {
    ++waiting_;
    std::unique_lock<std::mutex> lock(mutex_);
    opened_.wait(lock, [this] { return open_; });
  }
  int waiting() const { return waiting_; }

 private:
  std::mutex mutex_;
  std::condition_variable opened_;
  bool open_ = false;
  std::atomic<int> waiting_{0};
};

using test::eventually;

using test::FakeClock;

// The Retry-After a full queue gives one more image.
int retry_after_of_one_more(InferenceQueue& queue) {
  try {
    queue.run_all({[] {}});
  } catch (const Error& e) {
    return e.retry_after_seconds();
  }
  ADD_FAILURE() << "the queue was not full";
  return -1;
}

TEST(InferenceQueueTest, RunsEveryJobOfABatchAndWaitsForAll) {
  InferenceQueue queue(2, 8);
  std::vector<int> results(5, 0);
  std::vector<std::function<void()>> jobs;
  for (int i = 0; i < 5; ++i) jobs.emplace_back([&results, i] { results[i] = i * i; });
  queue.run_all(std::move(jobs));
  EXPECT_EQ(results, (std::vector<int>{0, 1, 4, 9, 16}));
  EXPECT_EQ(queue.stats().completed, 5u);
  EXPECT_EQ(queue.stats().waiting, 0u);
}

TEST(InferenceQueueTest, ABatchRunsSideBySideOnTheWorkers) {
  InferenceQueue queue(2, 8);
  Gate gate;
  std::atomic<int> running{0}, most{0};
  std::vector<std::function<void()>> jobs;
  for (int i = 0; i < 4; ++i) {
    jobs.emplace_back([&] {
      const int now = ++running;
      int seen = most;
      while (now > seen && !most.compare_exchange_weak(seen, now)) {
      }
      gate.wait();
      --running;
    });
  }
  auto done = std::async(std::launch::async, [&] { queue.run_all(std::move(jobs)); });
  ASSERT_TRUE(eventually([&] { return gate.waiting() == 2; }));
  EXPECT_EQ(queue.stats().running, 2u);
  EXPECT_EQ(queue.stats().waiting, 2u);
  gate.open();
  done.get();
  EXPECT_EQ(most, 2);  // never more than the workers
}

TEST(InferenceQueueTest, RethrowsAJobsErrorAfterTheOthersEnded) {
  InferenceQueue queue(2, 8);
  std::atomic<int> finished{0};
  std::vector<std::function<void()>> jobs;
  jobs.emplace_back([] { throw Error(ErrorCode::kInvalidInput, "cannot decode image 0"); });
  for (int i = 0; i < 3; ++i) {
    jobs.emplace_back([&finished] {
      std::this_thread::sleep_for(std::chrono::milliseconds(20));
      ++finished;
    });
  }
  EXPECT_GRASP_ERROR(queue.run_all(std::move(jobs)), ErrorCode::kInvalidInput, "image 0");
  EXPECT_EQ(finished, 3);  // the caller's data the jobs use is not freed under them
}

TEST(InferenceQueueTest, AFullQueueRefusesWithARetryHintAndRunsNothing) {
  InferenceQueue queue(1, 1);
  Gate gate;
  auto busy = std::async(std::launch::async, [&] { queue.run_all({[&] { gate.wait(); }}); });
  ASSERT_TRUE(eventually([&] { return gate.waiting() == 1; }));
  std::atomic<bool> queued_ran{false};
  auto queued =
      std::async(std::launch::async, [&] { queue.run_all({[&] { queued_ran = true; }}); });
  ASSERT_TRUE(eventually([&] { return queue.stats().waiting == 1; }));

  std::atomic<bool> refused_ran{false};
  try {
    queue.run_all({[&] { refused_ran = true; }});
    ADD_FAILURE() << "a full queue took another job";
  } catch (const Error& e) {
    EXPECT_EQ(e.code(), ErrorCode::kUnavailable);
    EXPECT_NE(std::string(e.what()).find("--queue"), std::string::npos) << e.what();
    EXPECT_GE(e.retry_after_seconds(), 1);
    EXPECT_LE(e.retry_after_seconds(), 60);
  }
  EXPECT_EQ(queue.stats().rejected, 1u);

  gate.open();
  busy.get();
  queued.get();
  EXPECT_TRUE(queued_ran);
  EXPECT_FALSE(refused_ran);
}

TEST(InferenceQueueTest, ABatchIsAdmittedWholeOrNotAtAll) {
  InferenceQueue queue(1, 2);
  Gate gate;
  auto busy = std::async(std::launch::async, [&] { queue.run_all({[&] { gate.wait(); }}); });
  ASSERT_TRUE(eventually([&] { return gate.waiting() == 1; }));
  auto one = std::async(std::launch::async, [&] { queue.run_all({[] {}}); });
  ASSERT_TRUE(eventually([&] { return queue.stats().waiting == 1; }));
  std::atomic<int> ran{0};
  // One place is left; a batch of two does not take it half.
  EXPECT_GRASP_ERROR(queue.run_all({[&] { ++ran; }, [&] { ++ran; }}), ErrorCode::kUnavailable,
                     "the server is busy: its 1 inference worker is running 1 image, 1 image "
                     "waits, and the queue holds 2 images (--queue); this request has 2 images");
  EXPECT_EQ(queue.stats().waiting, 1u);
  EXPECT_EQ(queue.stats().rejected, 2u);
  gate.open();
  busy.get();
  one.get();
  EXPECT_EQ(ran, 0);
}

TEST(InferenceQueueTest, ABatchLargerThanTheQueueGoesWhenNothingWaits) {
  InferenceQueue queue(1, 0);
  std::atomic<int> ran{0};
  std::vector<std::function<void()>> jobs(4, [&ran] { ++ran; });
  queue.run_all(std::move(jobs));
  EXPECT_EQ(ran, 4);
}

TEST(InferenceQueueTest, AJobThatSubmitsAgainRunsItInline) {
  InferenceQueue queue(1, 0);
  int inner = 0;
  queue.run_all({[&] { queue.run_all({[&] { inner = 7; }}); }});
  EXPECT_EQ(inner, 7);
}

TEST(SecondsToDrain, CountsTheJobsWaitingAndWhatTheRunningOnesHaveLeft) {
  // 3 waiting at 2 s, one running with 1.5 s left and one already past the pace.
  EXPECT_DOUBLE_EQ(seconds_to_drain(2.0, 3, {0.5, 5.0}, 2), (3 * 2.0 + 1.5) / 2);
  // No job has ended yet: the one running for 4 s stands for the pace.
  EXPECT_DOUBLE_EQ(seconds_to_drain(0.0, 2, {4.0}, 1), 8.0);
  EXPECT_DOUBLE_EQ(seconds_to_drain(0.0, 0, {}, 2), 0.0);
  EXPECT_DOUBLE_EQ(seconds_to_drain(1.0, 4, {}, 0), 4.0);  // no workers counts as one
}

TEST(InferenceQueueTest, RetryAfterIsTheTimeTheQueueNeedsToDrainAtTheMeasuredPace) {
  FakeClock clock;
  InferenceQueue queue(2, 4, clock.clock());
  // The recent pace: four images of 4 s each, run one at a time so each is timed alone.
  for (int i = 0; i < 4; ++i) queue.run_all({[&] { clock.advance(4); }});
  Gate gate;
  auto running = std::async(std::launch::async, [&] {
    queue.run_all({[&] { gate.wait(); }, [&] { gate.wait(); }});
  });
  ASSERT_TRUE(eventually([&] { return gate.waiting() == 2; }));
  auto waiting = std::async(std::launch::async,
                            [&] { queue.run_all(std::vector<std::function<void()>>(4, [] {})); });
  ASSERT_TRUE(eventually([&] { return queue.stats().waiting == 4; }));
  // Both workers have 4 s to go on the images they hold, then 4 images of 4 s wait for them:
  // (2 * 4 + 4 * 4) / 2 workers = 12 s.
  EXPECT_EQ(retry_after_of_one_more(queue), 12);
  // 3 s later the images running have 1 s left each: (2 * 1 + 4 * 4) / 2 = 9 s.
  clock.advance(3);
  EXPECT_EQ(retry_after_of_one_more(queue), 9);
  gate.open();
  running.get();
  waiting.get();
}

TEST(InferenceQueueTest, BeforeAnyImageEndedThePaceIsAtLeastHowLongTheRunningOnesHaveRun) {
  FakeClock clock;
  InferenceQueue queue(1, 1, clock.clock());
  Gate gate;
  auto running = std::async(std::launch::async, [&] { queue.run_all({[&] { gate.wait(); }}); });
  ASSERT_TRUE(eventually([&] { return gate.waiting() == 1; }));
  auto waiting = std::async(std::launch::async, [&] { queue.run_all({[] {}}); });
  ASSERT_TRUE(eventually([&] { return queue.stats().waiting == 1; }));
  // Nothing has ended, but the image running has taken 10 s so far: the one waiting is taken to
  // need as long.
  clock.advance(10);
  EXPECT_EQ(retry_after_of_one_more(queue), 10);
  gate.open();
  running.get();
  waiting.get();
}

TEST(InferenceQueueTest, ASlowQueueIsNotCappedAtAMinute) {
  FakeClock clock;
  InferenceQueue queue(1, 20, clock.clock());
  queue.run_all({[&] { clock.advance(30); }});
  Gate gate;
  auto running = std::async(std::launch::async, [&] { queue.run_all({[&] { gate.wait(); }}); });
  ASSERT_TRUE(eventually([&] { return gate.waiting() == 1; }));
  auto waiting = std::async(std::launch::async,
                            [&] { queue.run_all(std::vector<std::function<void()>>(20, [] {})); });
  ASSERT_TRUE(eventually([&] { return queue.stats().waiting == 20; }));
  EXPECT_EQ(retry_after_of_one_more(queue), 21 * 30);
  gate.open();
  running.get();
  waiting.get();
}

// A video holds its worker for minutes: its time is no image's pace, and the images waiting drain
// on the other worker alone.
TEST(InferenceQueueTest, ALongJobIsNoImagesPaceAndItsWorkerTakesNoImages) {
  FakeClock clock;
  InferenceQueue queue(2, 2, clock.clock());
  for (int i = 0; i < 4; ++i) queue.run_all({[&] { clock.advance(2); }});  // images of 2 s
  queue.run_all({[&] { clock.advance(300); }}, /*long_job=*/true);         // a video of 5 min
  Gate video_gate;
  auto video = std::async(std::launch::async,
                          [&] { queue.run_all({[&] { video_gate.wait(); }}, /*long_job=*/true); });
  ASSERT_TRUE(eventually([&] { return video_gate.waiting() == 1; }));
  Gate image_gate;
  auto image = std::async(std::launch::async, [&] { queue.run_all({[&] { image_gate.wait(); }}); });
  ASSERT_TRUE(eventually([&] { return image_gate.waiting() == 1; }));
  auto waiting = std::async(std::launch::async,
                            [&] { queue.run_all(std::vector<std::function<void()>>(2, [] {})); });
  ASSERT_TRUE(eventually([&] { return queue.stats().waiting == 2; }));
  clock.advance(600);  // the video has run ten minutes: it still says nothing of an image's pace
  // The image running is past the 2 s pace, so taken to end now; 2 images of 2 s wait, on the
  // one worker the video leaves: 4 s, not the minute the videos' times would have made it.
  EXPECT_EQ(retry_after_of_one_more(queue), 4);
  image_gate.open();
  video_gate.open();
  image.get();
  waiting.get();
  video.get();
}

}  // namespace
}  // namespace grasp
