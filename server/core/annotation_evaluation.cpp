#include "annotation_evaluation.h"

#include <algorithm>

#include "error.h"

namespace grasp {
namespace {

// p(g|i) over the serving model's labels for a stored annotation; nullopt when it cannot say.
std::optional<Probabilities> classifier_of(const ServingModel& model, const Annotation& a) {
  if (const LearnedHead* head = model.head.get()) {
    if (a.feature_model == head->base_model && a.features.size() == head->model.dimensions) {
      return head->model.predict(a.features);
    }
    return std::nullopt;
  }
  if (a.feature_model != model.info().name) return std::nullopt;
  return over_labels(a.classifier, model.info().labels);
}

}  // namespace

EvaluationReport evaluate_annotations(
    const RecognitionService& recognition, const std::shared_ptr<const ServingModel>& model,
    const AnnotationRepository& annotations, const AnnotationFilter& filter,
    const std::function<void(std::size_t, std::size_t)>& progress) {
  if (!model) throw Error(ErrorCode::kUnavailable, "the model is still loading");
  AnnotationFilter all = filter;
  all.limit = 0;
  std::vector<std::string> notes;
  if (all.purposes.empty()) {
    // The held-out annotations when there are any: the others built what is evaluated.
    AnnotationFilter held_out = all;
    held_out.purposes = {AnnotationPurpose::kEvaluation};
    if (annotations.count(held_out) > 0) {
      all = held_out;
      notes.push_back("evaluated on the annotations held out for evaluation");
    } else {
      notes.push_back(
          "no annotation is held out for evaluation, so every matching one is evaluated; those "
          "with purpose \"affordance\" are counted in the affordance they are fused with, and "
          "a learned head may have trained on them");
    }
  } else {
    const bool leaks =
        std::any_of(all.purposes.begin(), all.purposes.end(),
                    [](AnnotationPurpose p) { return p != AnnotationPurpose::kEvaluation; });
    if (leaks) {
      notes.push_back(
          "annotations that are not held out are evaluated: the affordance or a learned head "
          "may already hold them");
    }
  }
  const std::vector<Annotation> stored = annotations.list(all);
  std::vector<EvaluationSample> samples;
  for (std::size_t i = 0; i < stored.size(); ++i) {
    const Annotation& a = stored[i];
    if (auto p = classifier_of(*model, a)) {
      ClassifierOutput output;
      output.probabilities = std::move(*p);
      RecognitionRequest request;
      request.object = a.object;
      samples.push_back(to_sample(recognition.fuse(model, std::move(output), request), a.grasp));
    }
    if (progress) progress(i + 1, stored.size());
  }
  if (stored.empty()) {
    throw Error(ErrorCode::kInvalidInput,
                "no stored annotation matches the filter: nothing to evaluate");
  }
  if (samples.empty()) {
    throw Error(ErrorCode::kInvalidInput, "no stored annotation has p(g|i) from " +
                                              model->info().name + " (of " +
                                              std::to_string(stored.size()) + " matching)");
  }
  EvaluationReport report = evaluate_predictions(samples, model->info().labels);
  report.notes = std::move(notes);
  return report;
}

}  // namespace grasp
