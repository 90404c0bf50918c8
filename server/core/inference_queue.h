#pragma once

#include <chrono>
#include <condition_variable>
#include <cstdint>
#include <deque>
#include <functional>
#include <mutex>
#include <set>
#include <thread>
#include <vector>

namespace grasp {

// Seconds until `waiting` jobs and the ones running (each for running_for[i] seconds so far) are
// done on `workers`, when a job takes `pace` seconds. A running job is taken to need at least as
// long as it has run, and with no pace known (0) the longest of them stands for it.
double seconds_to_drain(double pace, std::size_t waiting, const std::vector<double>& running_for,
                        std::size_t workers);

// A fixed set of inference workers behind a bounded queue. Each worker runs one job at a time,
// so with one network copy per worker a job never waits for a network, and a client never
// waits behind more than `capacity` others: past that it is told to come back (unavailable,
// with a retry hint) instead of piling up.
class InferenceQueue {
 public:
  struct Stats {
    std::size_t workers = 0;
    std::size_t capacity = 0;  // jobs that may wait
    std::size_t waiting = 0;
    std::size_t running = 0;
    std::uint64_t completed = 0;
    std::uint64_t rejected = 0;  // jobs refused because the queue was full
  };

  // What jobs are timed with, for the retry hint; tests pass a clock they move themselves.
  using Clock = std::function<std::chrono::steady_clock::time_point()>;

  InferenceQueue(std::size_t workers, std::size_t capacity,
                 Clock now = std::chrono::steady_clock::now);
  // Finishes the jobs already queued, then joins the workers.
  ~InferenceQueue();
  InferenceQueue(const InferenceQueue&) = delete;
  InferenceQueue& operator=(const InferenceQueue&) = delete;

  // Runs every job on the workers and returns when all have ended, rethrowing the first
  // exception a job threw. All are admitted or none: when the queue cannot take them (it takes
  // a batch larger than `capacity` only when empty), throws unavailable with a retry hint and
  // runs nothing. Called from a worker (a job that recognizes again), runs the jobs inline.
  //
  // A `long_job` (a whole video) is left out of the pace the retry hint is worked out at, and the
  // worker it holds out of the workers the queue is taken to drain on: its minutes would
  // otherwise make every image's hint minutes too.
  void run_all(std::vector<std::function<void()>> jobs, bool long_job = false);

  Stats stats() const;

 private:
  struct Batch;
  struct Job {
    std::function<void()> work;
    Batch* batch;
    std::size_t index;
    bool long_job = false;
  };

  void work();
  // Seconds until the jobs waiting and running now are done, at the recent pace; at least 1.
  int retry_after_seconds() const;

  const std::size_t capacity_;
  const Clock now_;
  mutable std::mutex mutex_;
  std::condition_variable ready_;
  std::deque<Job> queue_;
  bool stopping_ = false;
  std::size_t running_ = 0;
  std::size_t running_long_ = 0;  // of `running_`, long jobs
  std::uint64_t completed_ = 0;
  std::uint64_t rejected_ = 0;
  std::deque<double> recent_seconds_;  // the last jobs' durations, for the retry hint
  std::multiset<std::chrono::steady_clock::time_point> running_since_;
  std::vector<std::thread> workers_;
};

}  // namespace grasp
