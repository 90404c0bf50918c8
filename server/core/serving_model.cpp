#include "serving_model.h"

#include "error.h"

namespace grasp {

ServingModel serving_model(std::shared_ptr<const GraspClassifier> classifier,
                           std::string fingerprint) {
  ServingModel model;
  model.prior = classifier->info().prior;
  model.base = classifier;
  model.base_fingerprint = fingerprint;
  model.classifier = std::move(classifier);
  model.fingerprint = std::move(fingerprint);
  return model;
}

ServingModel serving_model_with_head(const ServingModel& model, LearnedHead head) {
  const int version = head.version;
  auto learned = std::make_shared<const LearnedHeadClassifier>(model.base, std::move(head));
  ServingModel out;
  out.head = std::shared_ptr<const LearnedHead>(learned, &learned->head());
  out.prior = learned->info().prior;
  out.classifier = std::move(learned);
  out.fingerprint = model.base_fingerprint + "-v" + std::to_string(version);
  out.base = model.base;
  out.base_fingerprint = model.base_fingerprint;
  return out;
}

ServingModel with_prior(ServingModel model, const GraspDistribution& prior, PriorSource source,
                        std::size_t annotations) {
  model.prior = model.info().prior;
  if (auto p = over_labels(prior, model.info().labels)) {
    bool positive = true;
    for (double v : *p) positive = positive && v > 0.0;
    if (positive) model.prior = std::move(*p);
  }
  model.prior_source = source;
  model.prior_annotations = annotations;
  return model;
}

std::shared_ptr<const ServingModel> ServingModelSlot::current() const {
  std::lock_guard<std::mutex> lock(mutex_);
  return current_;
}

std::shared_ptr<const ServingModel> ServingModelSlot::require() const {
  auto model = current();
  if (!model) throw Error(ErrorCode::kUnavailable, "the model is still loading");
  return model;
}

void ServingModelSlot::serve(ServingModel model) {
  std::lock_guard<std::mutex> lock(mutex_);
  // The source of a stored override is not persisted: after a swap or a restart it is explicit.
  if (auto prior = priors_ ? priors_->find(model.info().name) : std::nullopt) {
    model = with_prior(std::move(model), *prior, PriorSource::kExplicit, 0);
  }
  current_ = std::make_shared<const ServingModel>(std::move(model));
}

std::shared_ptr<const ServingModel> ServingModelSlot::set_prior(
    const std::string& model, const std::optional<GraspDistribution>& prior, PriorSource source,
    std::size_t annotations) {
  std::lock_guard<std::mutex> lock(mutex_);
  if (!current_ || current_->info().name != model) return current_;
  ServingModel next = *current_;
  if (prior) {
    next = with_prior(std::move(next), *prior, source, annotations);
  } else {
    next.prior = next.info().prior;
    next.prior_source = PriorSource::kModel;
    next.prior_annotations = 0;
  }
  current_ = std::make_shared<const ServingModel>(std::move(next));
  return current_;
}

}  // namespace grasp
