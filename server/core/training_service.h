#pragma once

#include <atomic>
#include <cstdint>
#include <memory>
#include <mutex>
#include <optional>
#include <string>
#include <thread>
#include <utility>
#include <vector>

#include "annotation.h"
#include "learned_head_repository.h"
#include "serving_model.h"
#include "softmax_regression.h"
#include "training_lock.h"

namespace grasp {

struct TrainingRequest {
  AnnotationFilter filter;  // which annotations to learn from
  double held_out = 0.25;   // fraction kept aside to compare the new head with the current one
  std::size_t folds = 5;    // cross-validation folds for choosing the L2 penalty
  std::uint64_t seed = 1;
};

struct TrainingResult {
  bool accepted = false;
  std::string reason;  // why it was or was not swapped in
  int version = 0;     // of the stored head, when accepted
  std::vector<std::string> labels;
  std::size_t examples = 0;           // the compared head's: all but the held-out ones
  std::size_t mirrored_examples = 0;  // of `examples`, those also trained on mirrored
  std::size_t held_out = 0;
  std::size_t served_examples = 0;  // when accepted: the served head's, every example
  double l2 = 0.0;
  double cv_accuracy = 0.0;
  double cv_log_loss = 0.0;        // before the temperature
  double temperature = 1.0;        // fitted on the cross-validation's out-of-fold predictions
  double held_out_accuracy = 0.0;  // the new head
  double current_accuracy = 0.0;   // the model serving now, on the same held-out annotations
};

struct TrainingStatus {
  enum class State { kIdle, kRunning, kDone, kFailed };
  State state = State::kIdle;
  std::string stage;
  double progress = 0.0;  // 0..1
  std::optional<TrainingResult> result;
  std::string error;
  std::string started_at;
};

const char* to_string(TrainingStatus::State state);

// Trains a learned head from stored annotations in the background, one job at a time, and swaps
// it in atomically only when it beats the serving model on held-out annotations; the head it
// swaps in is then fitted again on every annotation, the held-out ones too.
class TrainingService {
 public:
  // `lock`, when given, is held while a job runs: a job started while another server sharing the
  // store trains is a conflict.
  TrainingService(ServingModelSlot& serving, const AnnotationRepository& annotations,
                  LearnedHeadRepository& heads, TrainingLock* lock = nullptr)
      : serving_(serving), annotations_(annotations), heads_(heads), lock_(lock) {}
  // Stops a running job at its next step (a server that is stopping must not wait minutes for
  // it), then waits for it.
  ~TrainingService();

  // conflict while a job runs; unavailable while no model is loaded.
  TrainingStatus start(const TrainingRequest& request);
  TrainingStatus status() const;
  // Blocks until the running job, if any, has finished.
  void wait();
  // Asks the running job, if any, to stop at its next step: it fails ("the server is stopping")
  // and swaps nothing in. Returns at once; no job may start after it.
  void stop();

  // Runs a job in the calling thread (what start() runs in the background).
  TrainingResult train(const TrainingRequest& request);

  // Takes the learned head served out of service: it is retired in the store (never served again,
  // here, by a replica or after a restart), and the newest head before it over the same base is
  // served, else the base model alone. Returns the retired head's version and the snapshot served
  // then. not_found when no head is served; conflict while a job runs (it would swap its own in).
  std::pair<int, std::shared_ptr<const ServingModel>> retire_head();

 private:
  void report(const std::string& stage, double progress);
  // The annotations with features of `base`'s layout that `requested` matches, never held-out
  // ones; invalid_input for fewer than kMinExamples.
  std::vector<Annotation> trainable_annotations(const GraspClassifier& base,
                                                const AnnotationFilter& requested) const;
  // A head over result.labels, its L2 penalty chosen by cross-validation and its temperature
  // fitted; fills result's l2, cv_accuracy, cv_log_loss and temperature.
  LearnedHead fit_head(const std::vector<TrainingExample>& train, const TrainingRequest& request,
                       TrainingResult& result);
  // The head over result.labels fitted on `examples` with result's l2 and temperature.
  static LearnedHead fitted_head(const std::vector<TrainingExample>& examples,
                                 const TrainingResult& result);
  // Stores the accepted head and serves it over `current`'s base; sets result's version and
  // reason.
  void swap_in(const ServingModel& current, LearnedHead head, TrainingResult& result);

  ServingModelSlot& serving_;
  const AnnotationRepository& annotations_;
  LearnedHeadRepository& heads_;
  TrainingLock* lock_;
  mutable std::mutex mutex_;
  TrainingStatus status_;
  std::thread worker_;
  std::atomic<bool> stopping_{false};
};

}  // namespace grasp
