#include "prior_service.h"

#include <algorithm>

#include "affordance_service.h"
#include "error.h"

namespace grasp {
namespace {

// The least share of the total an explicit prior may give a label.
constexpr double kMinPriorShare = 1e-12;

PriorView view_of(const ServingModel& model) {
  const ModelInfo& info = model.info();
  PriorView view;
  view.model = info.name;
  view.labels = info.labels;
  view.model_prior = info.prior;
  view.prior = model.prior;
  view.source = model.prior_source;
  view.annotations = model.prior_annotations;
  return view;
}

}  // namespace

PriorView PriorService::get() const { return view_of(*serving_.require()); }

PriorView PriorService::store(const GraspDistribution& prior, PriorSource source,
                              std::size_t counted) {
  const std::string name = serving_.require()->info().name;
  priors_.put(name, prior);
  serving_.set_prior(name, prior, source, counted);
  return get();
}

PriorView PriorService::set_explicit(const NamedValues& values) {
  const GraspDistribution prior = validate_grasp_values(values, "prior");
  const auto model = serving_.require();
  const auto& labels = model->info().labels;
  for (const auto& label : labels) {
    if (prior.count(label) == 0) {
      throw Error(
          ErrorCode::kInvalidInput,
          "prior: every label of the model needs a value above zero; " + label + " has none");
    }
  }
  GraspDistribution restricted;
  double total = 0.0;
  for (const auto& label : labels) total += restricted[label] = prior.at(label);
  // Fusion divides by p(g): a share that rounds to zero, or so near it that the quotient could
  // overflow, would be replaced by the model's prior and the edit lost.
  for (const auto& [label, weight] : restricted) {
    if (!(weight / total >= kMinPriorShare)) {
      throw Error(ErrorCode::kInvalidInput,
                  "prior: " + label +
                      "'s share of the total is below 1e-12; p(g|i,o) divides "
                      "by p(g), so give every label a weight nearer the others'");
    }
  }
  return store(restricted, PriorSource::kExplicit, 0);
}

PriorView PriorService::set_from_annotations(const AnnotationFilter& filter) {
  const auto model = serving_.require();
  const auto& labels = model->info().labels;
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
  return store(counts, PriorSource::kAnnotations, counted);
}

PriorView PriorService::reset() {
  const std::string name = serving_.require()->info().name;
  priors_.remove(name);
  serving_.set_prior(name, std::nullopt, PriorSource::kModel, 0);
  return get();
}

}  // namespace grasp
