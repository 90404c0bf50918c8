#pragma once

#include <atomic>
#include <chrono>

#include "inference_queue.h"

namespace grasp::test {

// A clock that moves only when told, so that jobs take exactly the time a test says: a slow
// classifier without sleeping, and retry hints checked to the second without timing flakes.
class FakeClock {
 public:
  InferenceQueue::Clock clock() {
    return [this] { return std::chrono::steady_clock::time_point(std::chrono::seconds(now_)); };
  }
  void advance(int seconds) { now_ += seconds; }

 private:
  std::atomic<int> now_{1000};
};

}  // namespace grasp::test
