#include "prior_service.h"

#include <algorithm>

#include "affordance_service.h"
#include "error.h"

namespace grasp {

// The source of a stored override is not persisted: after a restart it reads "explicit".
void PriorService::load() {
  for (const auto& [model, prior] : priors_.all()) recognition_.set_prior_override(model, prior);
}

std::shared_ptr<const GraspClassifier> PriorService::serving() const {
  auto model = recognition_.model();
  if (!model) throw Error(ErrorCode::kUnavailable, "the model is still loading");
  return model;
}

PriorView PriorService::get() const {
  const auto model = serving();
  const ModelInfo& info = model->info();
  PriorView view;
  view.model = info.name;
  view.labels = info.labels;
  view.model_prior = info.prior;
  view.prior = recognition_.prior_of(*model);
  view.source = "model";
  if (recognition_.prior_override(info.name)) {
    std::lock_guard<std::mutex> lock(mutex_);
    auto it = sources_.find(info.name);
    view.source = it == sources_.end() ? "explicit" : it->second.first;
    view.annotations = it == sources_.end() ? 0 : it->second.second;
  }
  return view;
}

PriorView PriorService::store(const GraspDistribution& prior, const std::string& source,
                              std::size_t counted) {
  const std::string name = serving()->info().name;
  priors_.put(name, prior);
  recognition_.set_prior_override(name, prior);
  {
    std::lock_guard<std::mutex> lock(mutex_);
    sources_[name] = {source, counted};
  }
  return get();
}

PriorView PriorService::set_explicit(const NamedValues& values) {
  const GraspDistribution prior = validate_grasp_values(values, "prior");
  const auto& labels = serving()->info().labels;
  for (const auto& label : labels) {
    if (prior.count(label) == 0) {
      throw Error(
          ErrorCode::kInvalidInput,
          "prior: every label of the model needs a value above zero; " + label + " has none");
    }
  }
  GraspDistribution restricted;
  for (const auto& label : labels) restricted[label] = prior.at(label);
  return store(restricted, "explicit", 0);
}

PriorView PriorService::set_from_annotations(const AnnotationFilter& filter) {
  const auto& labels = serving()->info().labels;
  GraspDistribution counts;
  for (const auto& label : labels) counts[label] = 1.0;  // Laplace: no label gets zero
  AnnotationFilter all = filter;
  all.limit = 0;
  all.purposes = trainable_purposes(filter.purposes);  // a prior is fitted too: never held out
  std::size_t counted = 0;
  for (const auto& annotation : annotations_.list(all)) {
    auto it = counts.find(annotation.grasp);
    if (it == counts.end()) continue;
    it->second += 1.0;
    ++counted;
  }
  if (counted == 0) {
    throw Error(ErrorCode::kInvalidInput, "no annotations of this model's grasp types to count");
  }
  return store(counts, "annotations", counted);
}

PriorView PriorService::reset() {
  const std::string name = serving()->info().name;
  priors_.remove(name);
  recognition_.set_prior_override(name, std::nullopt);
  {
    std::lock_guard<std::mutex> lock(mutex_);
    sources_.erase(name);
  }
  return get();
}

}  // namespace grasp
