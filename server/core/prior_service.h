#pragma once

#include <string>

#include "affordance_csv.h"
#include "annotation.h"
#include "prior_repository.h"
#include "serving_model.h"

namespace grasp {

struct PriorView {
  std::string model;
  std::vector<std::string> labels;
  Probabilities prior;        // what fusion divides by now
  Probabilities model_prior;  // what the model's metadata says
  PriorSource source = PriorSource::kModel;
  std::size_t annotations = 0;  // how many labels an annotations prior counted
};

// p(g) per model: the model's own, set explicitly, or the label frequencies of annotations.
// Overrides are stored, and the serving snapshot is swapped for one under the new prior.
class PriorService {
 public:
  PriorService(ServingModelSlot& serving, PriorRepository& priors,
               const AnnotationRepository& annotations)
      : serving_(serving), priors_(priors), annotations_(annotations) {}

  // For the serving model; unavailable while none is loaded.
  PriorView get() const;
  // Every label of the model must get a value above zero (fusion divides by it).
  PriorView set_explicit(const NamedValues& prior);
  // Laplace-smoothed label frequencies of the matching annotations, over the model's labels.
  PriorView set_from_annotations(const AnnotationFilter& filter);
  PriorView reset();

 private:
  PriorView store(const GraspDistribution& prior, PriorSource source, std::size_t counted);

  ServingModelSlot& serving_;
  PriorRepository& priors_;
  const AnnotationRepository& annotations_;
};

}  // namespace grasp
