#include "evaluation.h"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <limits>

#include "error.h"

namespace grasp {
namespace {

constexpr double kNaN = std::numeric_limits<double>::quiet_NaN();

std::size_t index_of(std::vector<std::string>& labels, const std::string& label) {
  auto it = std::find(labels.begin(), labels.end(), label);
  if (it != labels.end()) return static_cast<std::size_t>(it - labels.begin());
  labels.push_back(label);
  return labels.size() - 1;
}

MethodReport score(const std::vector<std::string>& labels,
                   const std::vector<std::pair<std::size_t, std::size_t>>& truth_and_prediction) {
  const std::size_t n = labels.size();
  MethodReport report;
  report.confusion.assign(n, std::vector<std::size_t>(n, 0));
  std::size_t correct = 0;
  for (const auto& [truth, prediction] : truth_and_prediction) {
    ++report.confusion[truth][prediction];
    if (truth == prediction) ++correct;
  }
  report.accuracy = static_cast<double>(correct) / static_cast<double>(truth_and_prediction.size());
  for (std::size_t i = 0; i < n; ++i) {
    LabelStats stats;
    stats.label = labels[i];
    for (std::size_t j = 0; j < n; ++j) {
      stats.support += report.confusion[i][j];
      stats.predicted += report.confusion[j][i];
    }
    const auto hits = static_cast<double>(report.confusion[i][i]);
    stats.precision = stats.predicted == 0 ? kNaN : hits / static_cast<double>(stats.predicted);
    stats.recall = stats.support == 0 ? kNaN : hits / static_cast<double>(stats.support);
    report.per_label.push_back(stats);
  }
  return report;
}

std::string cell(double value) {
  if (std::isnan(value)) return "  NaN";
  char buffer[16];
  std::snprintf(buffer, sizeof buffer, "%5.2f", value);
  return buffer;
}

std::string padded(const std::string& text, std::size_t width) {
  return text.size() >= width ? text : text + std::string(width - text.size(), ' ');
}

}  // namespace

EvaluationSample to_sample(const Recognition& recognition, const std::string& truth) {
  const auto& labels = recognition.model->info().labels;
  EvaluationSample sample;
  sample.truth = truth;
  sample.classifier = labels[argmax(recognition.classifier)];
  sample.affordance = labels[argmax(recognition.affordance)];
  sample.fused = labels[recognition.best];
  sample.affordance_used = recognition.affordance_used;
  return sample;
}

EvaluationReport evaluate_predictions(const std::vector<EvaluationSample>& samples,
                                      std::vector<std::string> labels) {
  if (samples.empty()) throw Error(ErrorCode::kInvalidInput, "nothing to evaluate: no samples");
  EvaluationReport report;
  report.samples = samples.size();
  std::vector<std::pair<std::size_t, std::size_t>> classifier, affordance, fused;
  for (const auto& s : samples) {
    const std::size_t truth = index_of(labels, s.truth);
    classifier.emplace_back(truth, index_of(labels, s.classifier));
    affordance.emplace_back(truth, index_of(labels, s.affordance));
    fused.emplace_back(truth, index_of(labels, s.fused));
    if (!s.affordance_used) ++report.without_affordance;
  }
  report.labels = labels;
  report.classifier = score(labels, classifier);
  report.affordance = score(labels, affordance);
  report.fused = score(labels, fused);
  return report;
}

std::string format_report(const EvaluationReport& report) {
  std::size_t width = 10;
  for (const auto& label : report.labels) width = std::max(width, label.size() + 2);
  std::string out = padded("", width) + "  classifier only   affordance only   fused\n";
  out +=
      padded("grasp type", width) + "  prec.  recall    prec.  recall    prec.  recall  support\n";
  for (std::size_t i = 0; i < report.labels.size(); ++i) {
    const auto& c = report.classifier.per_label[i];
    const auto& a = report.affordance.per_label[i];
    const auto& f = report.fused.per_label[i];
    out += padded(report.labels[i], width) + "  " + cell(c.precision) + "  " + cell(c.recall) +
           "    " + cell(a.precision) + "  " + cell(a.recall) + "    " + cell(f.precision) + "  " +
           cell(f.recall) + "  " + std::to_string(c.support) + "\n";
  }
  out += padded("accuracy", width) + "  " + cell(report.classifier.accuracy) + "           " +
         cell(report.affordance.accuracy) + "           " + cell(report.fused.accuracy) + "\n";
  out += std::to_string(report.samples) + " samples";
  if (report.without_affordance > 0) {
    out += ", " + std::to_string(report.without_affordance) +
           " without a usable affordance (affordance = prior)";
  }
  out += "\n";
  for (const auto& note : report.notes) out += "note: " + note + "\n";
  return out;
}

std::string format_confusion(const EvaluationReport& report) {
  std::string out;
  const std::pair<const char*, const MethodReport*> methods[] = {
      {"classifier only", &report.classifier},
      {"affordance only", &report.affordance},
      {"fused", &report.fused}};
  for (const auto& [name, method] : methods) {
    out += std::string("confusion, ") + name + " (rows: truth, columns: prediction)\n";
    for (std::size_t i = 0; i < report.labels.size(); ++i) {
      out += padded(report.labels[i], 24);
      for (std::size_t count : method->confusion[i]) {
        char buffer[16];
        std::snprintf(buffer, sizeof buffer, "%5zu", count);
        out += buffer;
      }
      out += "\n";
    }
  }
  return out;
}

}  // namespace grasp
