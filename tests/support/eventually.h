#pragma once

#include <chrono>
#include <functional>
#include <thread>

namespace grasp::test {

// Polls `condition` until it holds (true) or ten seconds pass (false), so a test that waits for
// another thread neither sleeps a guessed time nor hangs.
inline bool eventually(const std::function<bool()>& condition) {
  const auto deadline = std::chrono::steady_clock::now() + std::chrono::seconds(10);
  while (!condition()) {
    if (std::chrono::steady_clock::now() > deadline) return false;
    std::this_thread::sleep_for(std::chrono::milliseconds(1));
  }
  return true;
}

}  // namespace grasp::test
