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

// Jobs whose durations make the recent pace: enough to smooth one odd image, few enough to follow
// a change of load (or of model) within a few seconds.
constexpr std::size_t kPaceWindow = 16;
// A bound on the hint should the estimate run away (an image stuck for minutes); a slow queue's
// real wait, minutes at most with --queue images of tens of seconds each, stays under it.
constexpr double kMostRetrySeconds = 3600.0;

}  // namespace

double seconds_to_drain(double pace, std::size_t waiting, const std::vector<double>& running_for,
                        std::size_t workers) {
  if (pace <= 0.0) {
    for (double seconds : running_for) pace = std::max(pace, seconds);
  }
  double work = static_cast<double>(waiting) * pace;
  for (double seconds : running_for) work += std::max(pace - seconds, 0.0);
  return work / static_cast<double>(std::max<std::size_t>(1, workers));
}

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

void InferenceQueue::run_all(std::vector<std::function<void()>> jobs, bool long_job) {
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
      const auto many = [](std::size_t n, const char* what) {
        return std::to_string(n) + " " + what + (n == 1 ? "" : "s");
      };
      const std::size_t workers = workers_.size();
      throw Error(ErrorCode::kUnavailable,
                  "the server is busy: its " + many(workers, "inference worker") +
                      (workers == 1 ? " is" : " are") + " running " + many(running_, "image") +
                      ", " + many(waiting, "image") + (waiting == 1 ? " waits" : " wait") +
                      ", and the queue holds " + many(capacity_, "image") +
                      " (--queue); this request has " + many(jobs.size(), "image") +
                      "; retry shortly",
                  retry_after_seconds());
    }
    for (std::size_t i = 0; i < jobs.size(); ++i) {
      queue_.push_back({std::move(jobs[i]), &batch, i, long_job});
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
    const auto start = now_();
    const auto since = job.long_job ? running_since_.end() : running_since_.insert(start);
    if (job.long_job) ++running_long_;
    lock.unlock();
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
    if (job.long_job) {
      --running_long_;
    } else {
      running_since_.erase(since);
      recent_seconds_.push_back(seconds);
      if (recent_seconds_.size() > kPaceWindow) recent_seconds_.pop_front();
    }
    job.batch->errors[job.index] = error;
    if (--job.batch->pending == 0) job.batch->done.notify_all();
  }
}

// The pace is the plain mean of the last jobs (no prior, so the first slow jobs count in full),
// per job on one worker; the queue drains at workers / pace, after the running jobs end.
int InferenceQueue::retry_after_seconds() const {
  double pace = 0.0;
  for (double seconds : recent_seconds_) pace += seconds;
  if (!recent_seconds_.empty()) pace /= static_cast<double>(recent_seconds_.size());
  const auto now = now_();
  std::vector<double> running_for;
  for (const auto& start : running_since_) {
    running_for.push_back(std::chrono::duration<double>(now - start).count());
  }
  // Long jobs waiting are counted as images are (a hint of some seconds, not of their minutes);
  // the workers long jobs hold take no images until they end.
  const std::size_t free_workers =
      workers_.size() > running_long_ ? workers_.size() - running_long_ : 1;
  const double seconds = seconds_to_drain(pace, queue_.size(), running_for, free_workers);
  return static_cast<int>(std::clamp(std::ceil(seconds), 1.0, kMostRetrySeconds));
}

InferenceQueue::Stats InferenceQueue::stats() const {
  std::lock_guard<std::mutex> lock(mutex_);
  return {workers_.size(), capacity_, queue_.size(), running_, completed_, rejected_};
}

}  // namespace grasp
