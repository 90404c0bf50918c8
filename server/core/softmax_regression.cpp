#include "softmax_regression.h"

#include <algorithm>
#include <cmath>
#include <map>
#include <random>

#include "error.h"

namespace grasp {
namespace {

std::vector<double> standardized(const SoftmaxModel& model, const std::vector<float>& features) {
  std::vector<double> x(model.dimensions + 1, 1.0);
  for (std::size_t d = 0; d < model.dimensions; ++d) {
    x[d] = (static_cast<double>(features[d]) - model.mean[d]) / model.scale[d];
  }
  return x;
}

void softmax_in_place(std::vector<double>& logits) {
  const double top = *std::max_element(logits.begin(), logits.end());
  double sum = 0.0;
  for (double& v : logits) sum += (v = std::exp(v - top));
  for (double& v : logits) v /= sum;
}

// Groups example indices by label, each group in the examples' order turned by an offset drawn
// from `seed`: cutting a group into consecutive runs keeps neighbours (frames of one take, stored
// one after another) together, and the seed moves where the cuts fall, not who is beside whom.
std::map<std::size_t, std::vector<std::size_t>> runs_by_label(
    const std::vector<TrainingExample>& examples, std::uint64_t seed) {
  std::map<std::size_t, std::vector<std::size_t>> groups;
  for (std::size_t i = 0; i < examples.size(); ++i) groups[examples[i].label].push_back(i);
  std::mt19937_64 random(seed);
  for (auto& [label, indices] : groups) {
    const std::size_t offset = random() % indices.size();
    std::rotate(indices.begin(), indices.begin() + static_cast<long>(offset), indices.end());
  }
  return groups;
}

std::vector<TrainingExample> pick(const std::vector<TrainingExample>& examples,
                                  const std::vector<std::size_t>& indices) {
  std::vector<TrainingExample> out;
  for (std::size_t i : indices) out.push_back(examples[i]);
  return out;
}

}  // namespace

Probabilities SoftmaxModel::predict(const std::vector<float>& features) const {
  if (features.size() != dimensions) {
    throw Error(ErrorCode::kInternal, "the head expects " + std::to_string(dimensions) +
                                          " features, got " + std::to_string(features.size()));
  }
  const std::vector<double> x = standardized(*this, features);
  std::vector<double> logits(classes, 0.0);
  for (std::size_t k = 0; k < classes; ++k) {
    for (std::size_t d = 0; d <= dimensions; ++d)
      logits[k] += weights[k * (dimensions + 1) + d] * x[d];
  }
  softmax_in_place(logits);
  return logits;
}

SoftmaxModel fit_softmax(const std::vector<TrainingExample>& examples, std::size_t classes,
                         const TrainingOptions& options) {
  if (examples.empty()) throw Error(ErrorCode::kInvalidInput, "no examples to train on");
  SoftmaxModel model;
  model.classes = classes;
  model.dimensions = examples[0].features.size();
  const std::size_t d1 = model.dimensions + 1;
  // Each example's features, and its mirrored ones after it when it has them.
  std::vector<const std::vector<float>*> rows;
  std::vector<std::size_t> labels;
  const auto add = [&](const std::vector<float>& row, std::size_t label) {
    if (row.size() != model.dimensions) {
      throw Error(ErrorCode::kInvalidInput, "examples have different numbers of features");
    }
    rows.push_back(&row);
    labels.push_back(label);
  };
  for (const auto& e : examples) {
    if (e.label >= classes) throw Error(ErrorCode::kInvalidInput, "a label is out of range");
    add(e.features, e.label);
    if (!e.mirrored.empty()) add(e.mirrored, e.label);
  }
  const auto n = static_cast<double>(rows.size());
  model.mean.assign(model.dimensions, 0.0);
  model.scale.assign(model.dimensions, 0.0);
  for (const std::vector<float>* row : rows) {
    for (std::size_t d = 0; d < model.dimensions; ++d) model.mean[d] += (*row)[d] / n;
  }
  for (const std::vector<float>* row : rows) {
    for (std::size_t d = 0; d < model.dimensions; ++d) {
      const double delta = (*row)[d] - model.mean[d];
      model.scale[d] += delta * delta / n;
    }
  }
  // A constant feature gets scale 1, so it standardizes to zero and carries no weight.
  for (double& s : model.scale) s = s > 1e-12 ? std::sqrt(s) : 1.0;

  std::vector<std::vector<double>> x;
  for (const std::vector<float>* row : rows) x.push_back(standardized(model, *row));

  // Standardized inputs bound the log-loss gradient's Lipschitz constant by (d + 1) / 2 + 2·l2.
  const double step = 1.0 / (0.5 * static_cast<double>(d1) + 2.0 * options.l2);
  std::vector<double> w(classes * d1, 0.0), previous = w, look = w, gradient(w.size());
  std::vector<double> p(classes);
  for (int t = 1; t <= options.iterations; ++t) {
    const double momentum = (t - 1.0) / (t + 2.0);
    for (std::size_t i = 0; i < w.size(); ++i) look[i] = w[i] + momentum * (w[i] - previous[i]);
    std::fill(gradient.begin(), gradient.end(), 0.0);
    for (std::size_t s = 0; s < x.size(); ++s) {
      for (std::size_t k = 0; k < classes; ++k) {
        p[k] = 0.0;
        for (std::size_t d = 0; d < d1; ++d) p[k] += look[k * d1 + d] * x[s][d];
      }
      softmax_in_place(p);
      p[labels[s]] -= 1.0;
      for (std::size_t k = 0; k < classes; ++k) {
        for (std::size_t d = 0; d < d1; ++d) gradient[k * d1 + d] += p[k] * x[s][d] / n;
      }
    }
    for (std::size_t k = 0; k < classes; ++k) {
      for (std::size_t d = 0; d + 1 < d1; ++d) {  // the bias is not penalized
        gradient[k * d1 + d] += 2.0 * options.l2 * look[k * d1 + d];
      }
    }
    previous = w;
    for (std::size_t i = 0; i < w.size(); ++i) w[i] = look[i] - step * gradient[i];
  }
  model.weights = std::move(w);
  return model;
}

std::pair<std::vector<std::size_t>, std::vector<std::size_t>> stratified_split(
    const std::vector<TrainingExample>& examples, double fraction, std::uint64_t seed) {
  std::vector<std::size_t> train, held_out;
  for (const auto& [label, indices] : runs_by_label(examples, seed)) {
    const auto take = std::min(indices.size() - 1,
                               static_cast<std::size_t>(std::lround(fraction * indices.size())));
    held_out.insert(held_out.end(), indices.begin(), indices.begin() + static_cast<long>(take));
    train.insert(train.end(), indices.begin() + static_cast<long>(take), indices.end());
  }
  return {train, held_out};
}

CrossValidation cross_validate(const std::vector<TrainingExample>& examples, std::size_t classes,
                               const TrainingOptions& options, std::size_t folds,
                               std::uint64_t seed,
                               const std::function<void(std::size_t, std::size_t)>& progress) {
  if (folds < 2) throw Error(ErrorCode::kInvalidInput, "cross-validation needs 2 or more folds");
  std::vector<std::size_t> fold_of(examples.size());
  for (const auto& [label, indices] : runs_by_label(examples, seed)) {
    for (std::size_t j = 0; j < indices.size(); ++j)
      fold_of[indices[j]] = j * folds / indices.size();
  }
  CrossValidation result;
  std::size_t scored = 0;
  for (std::size_t fold = 0; fold < folds; ++fold) {
    std::vector<std::size_t> train, test;
    for (std::size_t i = 0; i < examples.size(); ++i)
      (fold_of[i] == fold ? test : train).push_back(i);
    if (train.empty() || test.empty()) continue;
    const SoftmaxModel model = fit_softmax(pick(examples, train), classes, options);
    for (std::size_t i : test) {
      const Probabilities p = model.predict(examples[i].features);
      if (argmax(p) == examples[i].label) result.accuracy += 1.0;
      result.log_loss -= std::log(std::max(p[examples[i].label], 1e-12));
      result.out_of_fold.push_back(p);
      result.labels.push_back(examples[i].label);
      ++scored;
    }
    if (progress) progress(fold + 1, folds);
  }
  if (scored > 0) {
    result.accuracy /= static_cast<double>(scored);
    result.log_loss /= static_cast<double>(scored);
  }
  return result;
}

namespace {

double tempered_log_loss(const std::vector<Probabilities>& predictions,
                         const std::vector<std::size_t>& labels, double temperature) {
  double loss = 0.0;
  for (std::size_t i = 0; i < predictions.size(); ++i) {
    std::vector<double> logits(predictions[i].size());
    for (std::size_t k = 0; k < logits.size(); ++k) {
      logits[k] = std::log(std::max(predictions[i][k], 1e-300)) / temperature;
    }
    softmax_in_place(logits);
    loss -= std::log(std::max(logits[labels[i]], 1e-300));
  }
  return loss / static_cast<double>(std::max<std::size_t>(1, predictions.size()));
}

}  // namespace

double fit_temperature(const std::vector<Probabilities>& predictions,
                       const std::vector<std::size_t>& labels) {
  if (predictions.empty()) return 1.0;
  // Golden-section search; the log-loss is unimodal in log T for a fixed set of predictions.
  const double ratio = (std::sqrt(5.0) - 1.0) / 2.0;
  double low = std::log(1.0 / 20.0), high = std::log(20.0);
  const auto loss = [&](double log_t) {
    return tempered_log_loss(predictions, labels, std::exp(log_t));
  };
  double a = high - ratio * (high - low), b = low + ratio * (high - low);
  double fa = loss(a), fb = loss(b);
  while (high - low > 1e-4) {
    if (fa < fb) {
      high = b;
      b = a;
      fb = fa;
      a = high - ratio * (high - low);
      fa = loss(a);
    } else {
      low = a;
      a = b;
      fa = fb;
      b = low + ratio * (high - low);
      fb = loss(b);
    }
  }
  return std::exp((low + high) / 2.0);
}

void apply_temperature(SoftmaxModel& model, double temperature) {
  for (double& w : model.weights) w /= temperature;
}

}  // namespace grasp
