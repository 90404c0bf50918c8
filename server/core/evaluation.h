#pragma once

#include <cstddef>
#include <string>
#include <vector>

#include "recognition_service.h"

namespace grasp {

// One labelled image: the true grasp and what each of the paper's three methods predicted.
struct EvaluationSample {
  std::string truth;
  std::string classifier;  // argmax p(g|i)
  std::string affordance;  // argmax p(g|o)
  std::string fused;       // argmax p(g|i,o)
  bool affordance_used = true;
};

struct LabelStats {
  std::string label;
  double precision = 0.0;   // NaN when nothing was predicted as this label, as the paper prints it
  double recall = 0.0;      // NaN when no sample has this label
  std::size_t support = 0;  // samples whose truth is this label
  std::size_t predicted = 0;  // samples predicted as this label
};

struct MethodReport {
  std::vector<LabelStats> per_label;
  double accuracy = 0.0;
  // confusion[t][p]: samples of true label t predicted as p, in `labels` order.
  std::vector<std::vector<std::size_t>> confusion;
};

// The paper's Table I, for classifier only, affordance only and fused recognition.
struct EvaluationReport {
  std::vector<std::string> labels;
  std::size_t samples = 0;
  // Samples fused with the prior instead: no object, an unknown one, or an affordance with no
  // weight on the model's labels.
  std::size_t without_affordance = 0;
  MethodReport classifier;
  MethodReport affordance;
  MethodReport fused;
  std::vector<std::string> notes;  // what a reader should know about the samples
};

// What each method predicted for one recognition. Affordance only is the argmax of p(g|o) as
// used, which is the prior when no affordance applies (then affordance_used is false).
EvaluationSample to_sample(const Recognition& recognition, const std::string& truth);

// `labels` fixes the row order; truths or predictions outside it are appended in first-seen
// order. invalid_input when there are no samples.
EvaluationReport evaluate_predictions(const std::vector<EvaluationSample>& samples,
                                      std::vector<std::string> labels);

// A readable table: one row per grasp type, precision and recall per method, then accuracy.
std::string format_report(const EvaluationReport& report);
// The three confusion matrices, rows = truth, columns = prediction.
std::string format_confusion(const EvaluationReport& report);

}  // namespace grasp
