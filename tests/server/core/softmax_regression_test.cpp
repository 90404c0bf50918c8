#include "softmax_regression.h"

#include <gtest/gtest.h>

#include <cmath>
#include <numeric>
#include <random>

#include "error.h"

namespace grasp {
namespace {

// Two features; the label is which of three centres a point lies near, with noise.
std::vector<TrainingExample> clusters(std::size_t per_class, double noise, std::uint64_t seed) {
  const double centres[3][2] = {{0, 0}, {3, 0}, {0, 3}};
  std::mt19937_64 random(seed);
  std::normal_distribution<double> jitter(0.0, noise);
  std::vector<TrainingExample> out;
  for (std::size_t i = 0; i < per_class; ++i) {
    for (std::size_t k = 0; k < 3; ++k) {
      out.push_back({{static_cast<float>(centres[k][0] + jitter(random)),
                      static_cast<float>(centres[k][1] + jitter(random))},
                     k,
                     {}});
    }
  }
  return out;
}

TEST(SoftmaxRegression, SeparatesSeparableClustersAndGivesDistributions) {
  const auto examples = clusters(30, 0.3, 1);
  const SoftmaxModel model = fit_softmax(examples, 3, {});
  std::size_t correct = 0;
  for (const auto& e : examples) {
    const Probabilities p = model.predict(e.features);
    EXPECT_NEAR(std::accumulate(p.begin(), p.end(), 0.0), 1.0, 1e-9);
    if (argmax(p) == e.label) ++correct;
  }
  EXPECT_EQ(correct, examples.size());
}

TEST(SoftmaxRegression, AStrongerPenaltyGivesSofterProbabilities) {
  const auto examples = clusters(30, 0.3, 2);
  TrainingOptions weak, strong;
  weak.l2 = 1e-3;
  strong.l2 = 1.0;
  const float centre[] = {3, 0};
  const std::vector<float> x(centre, centre + 2);
  EXPECT_GT(fit_softmax(examples, 3, weak).predict(x)[1],
            fit_softmax(examples, 3, strong).predict(x)[1]);
}

TEST(SoftmaxRegression, CrossValidationScoresHeldOutFolds) {
  const auto easy = cross_validate(clusters(20, 0.3, 3), 3, {}, 5, 7);
  const auto hard = cross_validate(clusters(20, 3.0, 3), 3, {}, 5, 7);
  EXPECT_GT(easy.accuracy, 0.95);
  EXPECT_LT(hard.accuracy, easy.accuracy);
  EXPECT_GT(hard.log_loss, easy.log_loss);
  std::size_t calls = 0;
  cross_validate(clusters(10, 0.3, 3), 3, {}, 4, 7, [&](std::size_t, std::size_t total) {
    ++calls;
    EXPECT_EQ(total, 4u);
  });
  EXPECT_EQ(calls, 4u);
}

// Predictions made overconfident by squaring their logits' scale are brought back: the fitted
// temperature recovers the factor, and applying it to a model scales its logits.
TEST(SoftmaxRegression, TheTemperatureUndoesOverconfidenceOnOutOfFoldPredictions) {
  const auto cv = cross_validate(clusters(40, 1.5, 4), 3, {}, 5, 7);
  ASSERT_EQ(cv.out_of_fold.size(), 120u);
  ASSERT_EQ(cv.labels.size(), 120u);
  const double calibrated = fit_temperature(cv.out_of_fold, cv.labels);
  std::vector<Probabilities> sharpened;
  for (const Probabilities& p : cv.out_of_fold) {
    Probabilities q(p.size());
    double sum = 0.0;
    for (std::size_t k = 0; k < p.size(); ++k) sum += q[k] = std::pow(p[k], 3.0);
    for (double& v : q) v /= sum;
    sharpened.push_back(q);
  }
  EXPECT_NEAR(fit_temperature(sharpened, cv.labels) / calibrated, 3.0, 0.01);
  EXPECT_EQ(fit_temperature({}, {}), 1.0);

  SoftmaxModel model = fit_softmax(clusters(20, 0.3, 5), 3, {});
  const std::vector<float> x = {1.0f, 1.0f};
  const Probabilities before = model.predict(x);
  apply_temperature(model, 2.0);
  const Probabilities after = model.predict(x);
  // softmax(z / 2): each ratio of probabilities is the square root of the original's.
  EXPECT_NEAR(after[1] / after[0], std::sqrt(before[1] / before[0]), 1e-9);
}

// An example's mirrored features are one more example of its label when fitting, and never a
// prediction to score: cross-validation scores each example once, by its own features.
TEST(SoftmaxRegression, MirroredFeaturesAreFittedOnAsExamplesButNeverScored) {
  const auto originals = clusters(10, 0.5, 6);
  const auto mirrors = clusters(10, 0.5, 7);
  std::vector<TrainingExample> twinned = originals, flat = originals;
  for (std::size_t i = 0; i < twinned.size(); ++i) {
    twinned[i].mirrored = mirrors[i].features;
    flat.push_back({mirrors[i].features, mirrors[i].label, {}});
  }
  // The same rows in another order: the same gradient sums, up to rounding.
  const SoftmaxModel a = fit_softmax(twinned, 3, {}), b = fit_softmax(flat, 3, {});
  ASSERT_EQ(a.weights.size(), b.weights.size());
  for (std::size_t i = 0; i < a.weights.size(); ++i) EXPECT_NEAR(a.weights[i], b.weights[i], 1e-9);
  for (std::size_t d = 0; d < 2; ++d) EXPECT_NEAR(a.mean[d], b.mean[d], 1e-9);
  const auto without = fit_softmax(originals, 3, {});
  EXPECT_GT(std::abs(a.mean[0] - without.mean[0]), 1e-6);  // the mirrors did count

  const CrossValidation cv = cross_validate(twinned, 3, {}, 5, 7);
  EXPECT_EQ(cv.out_of_fold.size(), originals.size());

  twinned[3].mirrored = {1.0f, 2.0f, 3.0f};
  EXPECT_THROW(fit_softmax(twinned, 3, {}), Error);
}

TEST(SoftmaxRegression, TheSplitIsStratifiedAndKeepsOneOfEachForTraining) {
  std::vector<TrainingExample> examples = clusters(8, 0.3, 4);
  examples.push_back({{9, 9}, 3, {}});  // a label seen once stays in training
  const auto [train, held_out] = stratified_split(examples, 0.25, 5);
  EXPECT_EQ(train.size() + held_out.size(), examples.size());
  std::size_t held[4] = {0, 0, 0, 0};
  for (std::size_t i : held_out) ++held[examples[i].label];
  EXPECT_EQ(held[0], 2u);
  EXPECT_EQ(held[1], 2u);
  EXPECT_EQ(held[2], 2u);
  EXPECT_EQ(held[3], 0u);
}

// Examples of random features and random labels, each twice in a row, as neighbouring frames of
// one take come.
std::vector<TrainingExample> noise_in_twins(std::size_t pairs, std::size_t dimensions) {
  std::mt19937_64 random(11);
  std::normal_distribution<float> value(0.0f, 1.0f);
  std::uniform_int_distribution<std::size_t> label(0, 2);
  std::vector<TrainingExample> out;
  for (std::size_t i = 0; i < pairs; ++i) {
    TrainingExample e{std::vector<float>(dimensions), label(random), {}};
    for (float& v : e.features) v = value(random);
    out.push_back(e);
    out.push_back(e);
  }
  return out;
}

// The labels are noise, so nothing generalizes. Folds and the held-out part are runs of
// neighbours, so a twin is scored by a model that never saw its sibling and the cross-validated
// accuracy stays near chance (1/3); shuffled folds scored twins by their memorized siblings
// (0.85 before runs replaced shuffles).
TEST(SoftmaxRegression, NeighboursShareAFoldSoNearDuplicatesDoNotInflateTheScore) {
  const auto examples = noise_in_twins(60, 80);
  TrainingOptions weak;
  weak.l2 = 1e-3;
  const CrossValidation cv = cross_validate(examples, 3, weak, 5, 7);
  ASSERT_EQ(cv.out_of_fold.size(), examples.size());
  EXPECT_LT(cv.accuracy, 0.5);

  // Twins split between training and held out: only where a label's held-out run begins or ends.
  const auto [train, held_out] = stratified_split(examples, 0.25, 5);
  std::vector<bool> held(examples.size(), false);
  for (std::size_t i : held_out) held[i] = true;
  std::size_t split = 0;
  for (std::size_t i = 0; i < examples.size(); i += 2) split += held[i] != held[i + 1];
  EXPECT_GT(held_out.size(), examples.size() / 5);
  EXPECT_LE(split, 2u * 3u);
}

TEST(SoftmaxRegression, TrainingIsRepeatable) {
  const auto examples = clusters(10, 1.0, 6);
  EXPECT_EQ(fit_softmax(examples, 3, {}).weights, fit_softmax(examples, 3, {}).weights);
}

}  // namespace
}  // namespace grasp
