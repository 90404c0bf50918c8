#include "training_service.h"

#include <algorithm>
#include <set>
#include <utility>

#include "error.h"
#include "grasp_taxonomy.h"
#include "learned_head.h"
#include "softmax_regression.h"
#include "utc_time.h"

namespace grasp {
namespace {

constexpr std::size_t kMinExamples = 10;
const double kPenalties[] = {1e-3, 1e-2, 1e-1, 1.0};

std::size_t cross_validation_folds(const TrainingRequest& request, std::size_t examples) {
  return std::max<std::size_t>(2, std::min(request.folds, examples));
}

// Progress counts one step per penalty and fold, then the fit, then the fit on every example.
std::size_t progress_steps(const TrainingRequest& request, std::size_t examples) {
  return std::size(kPenalties) * cross_validation_folds(request, examples) + 2;
}

// The serving model's prediction for a stored annotation: a learned head predicts from the
// features; any other model from the p(g|i) it gave when the label arrived.
// What the serving model says of a held-out label without having learned from it: the head's
// answer for a label that arrived after the head was fitted; for one it may have been fitted on
// (the head served learns from every label, the held-out ones of its own training too), the
// answer recorded when the label arrived, which nothing had learned from yet. Judged on labels it
// had learned, a head would look near perfect and no new one would ever beat it.
std::string current_prediction(const ServingModel& current, const Annotation& annotation) {
  if (const LearnedHead* head = current.head.get()) {
    const bool unseen = annotation.created_at > head->created_at;  // both ISO 8601, UTC
    if (unseen && annotation.features.size() == head->model.dimensions) {
      return head->labels[argmax(head->model.predict(annotation.features))];
    }
  }
  if (annotation.classifier.empty()) return "";
  return std::max_element(annotation.classifier.begin(), annotation.classifier.end(),
                          [](const auto& a, const auto& b) { return a.second < b.second; })
      ->first;
}

// The labels the annotations use, in taxonomy order, so heads trained on the same data list them
// the same way; invalid_input for fewer than two.
std::vector<std::string> labels_in_taxonomy_order(const std::vector<Annotation>& annotations) {
  std::vector<std::string> labels;
  for (const auto& type : grasp_taxonomy()) {
    for (const auto& a : annotations) {
      if (a.grasp == type.id) {
        labels.emplace_back(type.id);
        break;
      }
    }
  }
  if (labels.size() < 2) {
    throw Error(ErrorCode::kInvalidInput, "training needs annotations of at least 2 grasp types");
  }
  return labels;
}

// Drops an annotation whose grasp and features repeat an earlier one's (the same photo labelled
// again the same way): it teaches nothing new, and held out beside its twin it would score the
// new head on what it trained on. Returns how many were dropped.
std::size_t drop_repeats(std::vector<Annotation>& annotations) {
  std::set<std::pair<std::string, std::vector<float>>> seen;
  const auto before = annotations.size();
  annotations.erase(std::remove_if(annotations.begin(), annotations.end(),
                                   [&seen](const Annotation& a) {
                                     return !seen.insert({a.grasp, a.features}).second;
                                   }),
                    annotations.end());
  return before - annotations.size();
}

// One example per annotation, in the same order, labelled by index into `labels`.
std::vector<TrainingExample> examples_of(const std::vector<Annotation>& annotations,
                                         const std::vector<std::string>& labels) {
  std::vector<TrainingExample> examples;
  for (const auto& a : annotations) {
    const auto label = std::find(labels.begin(), labels.end(), a.grasp);
    examples.push_back(
        {a.features, static_cast<std::size_t>(label - labels.begin()), a.mirrored_features});
  }
  return examples;
}

}  // namespace

const char* to_string(TrainingStatus::State state) {
  switch (state) {
    case TrainingStatus::State::kIdle:
      return "idle";
    case TrainingStatus::State::kRunning:
      return "running";
    case TrainingStatus::State::kDone:
      return "done";
    case TrainingStatus::State::kFailed:
      return "failed";
  }
  return "";
}

TrainingService::~TrainingService() {
  stop();
  wait();
}

void TrainingService::stop() { stopping_ = true; }

namespace {

void stop_if(const std::atomic<bool>& stopping) {
  if (stopping) {
    throw Error(ErrorCode::kUnavailable,
                "the training stopped: the server is stopping; start it again once it is back");
  }
}

}  // namespace

void TrainingService::wait() {
  std::thread worker;
  {
    std::lock_guard<std::mutex> lock(mutex_);
    worker.swap(worker_);
  }
  if (worker.joinable()) worker.join();
}

TrainingStatus TrainingService::status() const {
  std::lock_guard<std::mutex> lock(mutex_);
  return status_;
}

void TrainingService::report(const std::string& stage, double progress) {
  stop_if(stopping_);
  std::lock_guard<std::mutex> lock(mutex_);
  status_.stage = stage;
  status_.progress = progress;
}

TrainingStatus TrainingService::start(const TrainingRequest& request) {
  stop_if(stopping_);
  serving_.require();                           // unavailable while loading
  trainable_purposes(request.filter.purposes);  // a filter of none is refused now, not by the job
  std::thread finished;
  {
    std::lock_guard<std::mutex> lock(mutex_);
    if (status_.state == TrainingStatus::State::kRunning) {
      throw Error(ErrorCode::kConflict, "a training job is already running (GET its status)");
    }
    if (lock_ && !lock_->try_acquire()) {
      throw Error(ErrorCode::kConflict,
                  "a training job is running on another server that shares the database");
    }
    finished.swap(worker_);
    status_ = TrainingStatus{};
    status_.state = TrainingStatus::State::kRunning;
    status_.stage = "collecting annotations";
    status_.started_at = utc_now(TimePrecision::kMilliseconds);  // also the job's id
  }
  if (finished.joinable()) finished.join();
  std::lock_guard<std::mutex> lock(mutex_);
  worker_ = std::thread([this, request] {
    TrainingStatus final_status;
    try {
      final_status.result = train(request);
      final_status.state = TrainingStatus::State::kDone;
      final_status.stage = "done";
    } catch (const std::exception& e) {
      final_status.state = TrainingStatus::State::kFailed;
      final_status.stage = "failed";
      final_status.error = e.what();
    }
    if (lock_) lock_->release();
    std::lock_guard<std::mutex> done(mutex_);
    final_status.progress = 1.0;
    final_status.started_at = status_.started_at;
    status_ = final_status;
  });
  return status_;
}

TrainingResult TrainingService::train(const TrainingRequest& request) {
  const std::shared_ptr<const ServingModel> current = serving_.require();
  const std::vector<Annotation> annotations = trainable_annotations(*current->base, request.filter);
  TrainingResult result;
  result.labels = labels_in_taxonomy_order(annotations);
  const std::vector<TrainingExample> examples = examples_of(annotations, result.labels);

  const auto [train_indices, held_out_indices] =
      stratified_split(examples, request.held_out, request.seed);
  std::vector<TrainingExample> train;
  for (std::size_t i : train_indices) train.push_back(examples[i]);
  result.examples = train.size();
  result.mirrored_examples = static_cast<std::size_t>(std::count_if(
      train.begin(), train.end(), [](const TrainingExample& e) { return !e.mirrored.empty(); }));
  result.held_out = held_out_indices.size();
  if (held_out_indices.empty()) {
    throw Error(ErrorCode::kInvalidInput, "too few annotations per grasp type to hold any out");
  }
  if (train.size() < kMinExamples) {
    throw Error(ErrorCode::kInvalidInput,
                "the held-out part leaves " + std::to_string(train.size()) +
                    " annotations to train on; at least " + std::to_string(kMinExamples) +
                    " are needed (hold fewer out)");
  }

  LearnedHead head = fit_head(train, request, result);
  head.base_model = current->base->info().name;

  std::size_t new_correct = 0, current_correct = 0;
  for (std::size_t i : held_out_indices) {
    const std::string& truth = annotations[i].grasp;
    if (head.labels[argmax(head.model.predict(annotations[i].features))] == truth) ++new_correct;
    if (current_prediction(*current, annotations[i]) == truth) ++current_correct;
  }
  result.held_out_accuracy = static_cast<double>(new_correct) / result.held_out;
  result.current_accuracy = static_cast<double>(current_correct) / result.held_out;
  result.accepted = result.held_out_accuracy > result.current_accuracy;
  if (!result.accepted) {
    result.reason = "the new head is not better than " + current->info().name +
                    " on the held-out annotations; the serving model is unchanged";
    return result;
  }
  // The comparison above has decided. The head served learns from every example, the held-out
  // ones too, with the penalty and temperature chosen without them: a quarter more labels.
  const auto steps = static_cast<double>(progress_steps(request, train.size()));
  report("fitting on every annotation", (steps - 1.0) / steps);
  LearnedHead served = fitted_head(examples, result);
  served.base_model = head.base_model;
  result.served_examples = examples.size();
  stop_if(stopping_);
  swap_in(*current, std::move(served), result);
  return result;
}

std::vector<Annotation> TrainingService::trainable_annotations(
    const GraspClassifier& base, const AnnotationFilter& requested) const {
  AnnotationFilter filter = requested;
  filter.purposes = trainable_purposes(filter.purposes);  // never the held-out ones
  filter.feature_model = base.info().name;
  filter.limit = 0;
  std::vector<Annotation> annotations = annotations_.list(filter);
  // Features of another layout (stored by an older version of the base model) cannot be mixed.
  const std::size_t dimensions = base.info().feature_dimensions;
  std::size_t older_layout = 0;
  annotations.erase(std::remove_if(annotations.begin(), annotations.end(),
                                   [&](const Annotation& a) {
                                     if (a.features.empty()) return true;
                                     if (dimensions == 0 || a.features.size() == dimensions) {
                                       return false;
                                     }
                                     ++older_layout;
                                     return true;
                                   }),
                    annotations.end());
  const std::size_t repeats = drop_repeats(annotations);
  if (annotations.size() < kMinExamples) {
    std::string message = "training needs at least " + std::to_string(kMinExamples) +
                          " annotations with features from " + base.info().name + "; there are " +
                          std::to_string(annotations.size());
    if (repeats > 0) {
      message += " (and " + std::to_string(repeats) +
                 " that repeat one of them: the same image labelled again with the same grasp "
                 "counts once)";
    }
    if (older_layout > 0) {
      message += " (" + std::to_string(older_layout) + " more hold " +
                 "features of an older layout than its " + std::to_string(dimensions) +
                 "; annotate those photos again)";
    }
    throw Error(ErrorCode::kInvalidInput, message);
  }
  return annotations;
}

LearnedHead TrainingService::fit_head(const std::vector<TrainingExample>& train,
                                      const TrainingRequest& request, TrainingResult& result) {
  const std::size_t classes = result.labels.size();
  // Choose the penalty by cross-validated log-loss: the calibration matters for fusion.
  const std::size_t folds = cross_validation_folds(request, train.size());
  double best_loss = 0.0;
  CrossValidation best_cv;
  const auto steps = static_cast<double>(progress_steps(request, train.size()));
  std::size_t step = 0;
  for (double l2 : kPenalties) {
    TrainingOptions options;
    options.l2 = l2;
    const CrossValidation cv =
        cross_validate(train, classes, options, folds, request.seed, [&](std::size_t, std::size_t) {
          report("cross-validating", static_cast<double>(++step) / steps);
        });
    if (result.l2 == 0.0 || cv.log_loss < best_loss) {
      best_loss = cv.log_loss;
      result.l2 = l2;
      result.cv_accuracy = cv.accuracy;
      best_cv = cv;
    }
  }
  report("fitting", (steps - 2.0) / steps);
  // Calibrated by construction: the temperature that best fits the cross-validation's
  // out-of-fold predictions, folded into the weights (fusion assumes p(g|i) is a posterior).
  result.temperature = fit_temperature(best_cv.out_of_fold, best_cv.labels);
  result.cv_log_loss = best_cv.log_loss;
  return fitted_head(train, result);
}

LearnedHead TrainingService::fitted_head(const std::vector<TrainingExample>& examples,
                                         const TrainingResult& result) {
  const std::size_t classes = result.labels.size();
  TrainingOptions options;
  options.l2 = result.l2;
  LearnedHead head;
  head.model = fit_softmax(examples, classes, options);
  apply_temperature(head.model, result.temperature);
  head.labels = result.labels;
  head.prior.assign(classes, 1.0);  // Laplace: no label the head knows has zero prior
  for (const auto& e : examples) head.prior[e.label] += 1.0;
  head.prior = *normalized(head.prior);
  return head;
}

std::pair<int, std::shared_ptr<const ServingModel>> TrainingService::retire_head() {
  std::lock_guard<std::mutex> guard(mutex_);
  if (status_.state == TrainingStatus::State::kRunning) {
    throw Error(ErrorCode::kConflict,
                "a training job is running; retire its head, if it swaps one in, once it is done");
  }
  // A job on another server sharing the store would swap its head in over the one retired.
  if (lock_ && !lock_->try_acquire()) {
    throw Error(ErrorCode::kConflict,
                "a training job is running on another server that shares the database");
  }
  struct Release {
    TrainingLock* lock;
    ~Release() {
      if (lock) lock->release();
    }
  } release{lock_};
  const std::shared_ptr<const ServingModel> current = serving_.require();
  if (!current->head) {
    throw Error(ErrorCode::kNotFound,
                "no learned head is served: " + current->info().name + " is the model as shipped");
  }
  const int version = current->head->version;
  heads_.retire(version);  // false when a replica retired it first: the same end
  const ServingModel base = serving_model(current->base, current->base_fingerprint);
  const std::size_t dimensions = base.base->info().feature_dimensions;
  // The newest head before it that this base can feed, else the base.
  if (auto previous = heads_.latest(base.base->info().name, dimensions)) {
    serving_.serve(serving_model_with_head(base, std::move(*previous)));
  } else {
    serving_.serve(base);
  }
  return {version, serving_.require()};
}

void TrainingService::swap_in(const ServingModel& current, LearnedHead head,
                              TrainingResult& result) {
  head.created_at = utc_now();
  head.examples = result.served_examples;
  head.l2 = result.l2;
  head.cv_accuracy = result.cv_accuracy;
  head.held_out_accuracy = result.held_out_accuracy;
  head.baseline_accuracy = result.current_accuracy;
  head.version = result.version = heads_.save(head);
  ServingModel model = serving_model_with_head(current, std::move(head));
  result.reason = "swapped in: " + model.info().name + " beats " + current.info().name +
                  " on the held-out annotations";
  serving_.serve(std::move(model));
}

}  // namespace grasp
