#include "inference_queue.h"

#include <algorithm>
#include <chrono>
#include <cmath>
#include <exception>
#include <string>

#include "error.h"

namespace grasp {
namespace {

// Whether this thread is one of a queue's workers: a job that submits again runs inline rather
// than waiting for a place it holds itself.
thread_local bool on_worker = false;

}  // namespace

// The jobs of one run_all() call, ended when `pending` reaches zero.
struct InferenceQueue::Batch {
  std::size_t pending = 0;
  std::vector<std::exception_ptr> errors;
  std::condition_variable done;
};

InferenceQueue::InferenceQueue(std::size_t workers, std::size_t capacity, Clock now)
    : capacity_(capacity), now_(std::move(now)) {
  workers = std::max<std::size_t>(1, workers);
  for (std::size_t i = 0; i < workers; ++i) workers_.emplace_back([this] { work(); });
}

InferenceQueue::~InferenceQueue() {
  {
    std::lock_guard<std::mutex> lock(mutex_);
    stopping_ = true;
  }
  ready_.notify_all();
  for (std::thread& worker : workers_) worker.join();
}

void InferenceQueue::run_all(std::vector<std::function<void()>> jobs) {
  if (jobs.empty()) return;
  if (on_worker) {
    for (auto& job : jobs) job();
    return;
  }
  Batch batch;
  batch.pending = jobs.size();
  batch.errors.resize(jobs.size());
  {
    std::unique_lock<std::mutex> lock(mutex_);
    const std::size_t waiting = queue_.size();
    const std::size_t room = workers_.size() + capacity_;
    const std::size_t load = running_ + waiting;
    const std::size_t places = load < room ? room - load : 0;
    // A batch larger than the queue could never fit; it goes when nothing is waiting.
    const bool oversized_turn = jobs.size() > capacity_ && waiting == 0;
    if (jobs.size() > places && !oversized_turn) {
      rejected_ += jobs.size();
      throw Error(ErrorCode::kUnavailable,
                  "the server is busy: " + std::to_string(waiting) +
                      " images are waiting for the " + std::to_string(workers_.size()) +
                      " inference workers (at most " + std::to_string(capacity_) +
                      " may wait, --queue); retry shortly",
                  retry_after_seconds(waiting));
    }
    for (std::size_t i = 0; i < jobs.size(); ++i) {
      queue_.push_back({std::move(jobs[i]), &batch, i});
    }
  }
  ready_.notify_all();
  {
    std::unique_lock<std::mutex> lock(mutex_);
    batch.done.wait(lock, [&batch] { return batch.pending == 0; });
  }
  for (const std::exception_ptr& error : batch.errors) {
    if (error) std::rethrow_exception(error);
  }
}

void InferenceQueue::work() {
  on_worker = true;
  std::unique_lock<std::mutex> lock(mutex_);
  for (;;) {
    ready_.wait(lock, [this] { return stopping_ || !queue_.empty(); });
    if (queue_.empty()) return;  // stopping, and nothing is left to do
    Job job = std::move(queue_.front());
    queue_.pop_front();
    ++running_;
    lock.unlock();
    const auto start = now_();
    std::exception_ptr error;
    try {
      job.work();
    } catch (...) {
      error = std::current_exception();
    }
    const double seconds = std::chrono::duration<double>(now_() - start).count();
    lock.lock();
    --running_;
    ++completed_;
    mean_job_seconds_ = 0.9 * mean_job_seconds_ + 0.1 * seconds;
    job.batch->errors[job.index] = error;
    if (--job.batch->pending == 0) job.batch->done.notify_all();
  }
}

int InferenceQueue::retry_after_seconds(std::size_t waiting) const {
  const double seconds =
      static_cast<double>(waiting) * mean_job_seconds_ / static_cast<double>(workers_.size());
  return static_cast<int>(std::clamp(std::ceil(seconds), 1.0, 60.0));
}

InferenceQueue::Stats InferenceQueue::stats() const {
  std::lock_guard<std::mutex> lock(mutex_);
  return {workers_.size(), capacity_, queue_.size(), running_, completed_, rejected_};
}

}  // namespace grasp
