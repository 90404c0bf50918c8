#pragma once

#include <cstdint>
#include <functional>
#include <string>
#include <vector>

#include "fusion.h"

namespace grasp {

// Multinomial logistic regression on standardized features. Chosen for the learned head because
// annotations are few (tens to hundreds per type): it is convex (training is repeatable), its
// L2 penalty picked by cross-validation keeps it calibrated, and it trains in milliseconds.
struct SoftmaxModel {
  std::size_t classes = 0;
  std::size_t dimensions = 0;
  std::vector<double> mean;     // per feature
  std::vector<double> scale;    // per feature, > 0
  std::vector<double> weights;  // classes x (dimensions + 1), the last column the bias

  // Probabilities per class; `features` has `dimensions` entries.
  Probabilities predict(const std::vector<float>& features) const;
};

struct TrainingExample {
  std::vector<float> features;
  std::size_t label = 0;  // < classes
  // The features of the example's image mirrored, or empty: fitted on as a second example of the
  // same label, never scored (cross-validation keeps it in its original's fold).
  std::vector<float> mirrored;
};

struct TrainingOptions {
  double l2 = 1e-2;
  int iterations = 400;
};

// Fits by Nesterov-accelerated gradient descent on the mean log-loss plus l2·|W|². The examples
// must all have the same number of features; invalid_input otherwise or when there are none.
SoftmaxModel fit_softmax(const std::vector<TrainingExample>& examples, std::size_t classes,
                         const TrainingOptions& options);

struct CrossValidation {
  double accuracy = 0.0;
  double log_loss = 0.0;
  // Each example's p(g) from the fold that did not train on it, and its label: what a
  // temperature is fitted on.
  std::vector<Probabilities> out_of_fold;
  std::vector<std::size_t> labels;
};

// k-fold cross-validation, stratified by label: each label's examples, in their order, are cut
// into `folds` consecutive runs (where the runs start is drawn from `seed`), so that neighbours,
// often near-duplicate frames of one take, are scored together by a model that saw none of them.
// `progress(done, total)` is called after each fold.
CrossValidation cross_validate(const std::vector<TrainingExample>& examples, std::size_t classes,
                               const TrainingOptions& options, std::size_t folds,
                               std::uint64_t seed,
                               const std::function<void(std::size_t, std::size_t)>& progress = {});

// The temperature T for which softmax(log p / T) has the least mean log-loss on `predictions`
// (1 when there are none): T > 1 softens an overconfident model, T < 1 sharpens a timid one.
// Searched over [1/20, 20] in log T, to a relative precision of 1e-4.
double fit_temperature(const std::vector<Probabilities>& predictions,
                       const std::vector<std::size_t>& labels);

// Divides the model's logits by `temperature`, so predict() answers the calibrated p(g).
void apply_temperature(SoftmaxModel& model, double temperature);

// Splits indices into (train, held-out), stratified by label, held-out about `fraction` of each
// label (one consecutive run of it, where the run starts drawn from `seed`) with at least one
// example kept for training.
std::pair<std::vector<std::size_t>, std::vector<std::size_t>> stratified_split(
    const std::vector<TrainingExample>& examples, double fraction, std::uint64_t seed);

}  // namespace grasp
