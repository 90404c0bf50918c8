#pragma once

#include <memory>
#include <mutex>
#include <optional>
#include <string>

#include "fusion.h"
#include "grasp_classifier.h"
#include "learned_head.h"
#include "prior_repository.h"

namespace grasp {

// Where the p(g) in use came from.
enum class PriorSource { kModel, kExplicit, kAnnotations };

// What the server serves, fixed once made: a request keeps the snapshot it started with while
// a new one is swapped in whole.
struct ServingModel {
  std::shared_ptr<const GraspClassifier> classifier;
  // 16 hex digits of the model directory's files, "-v<version>" added for a learned head: it
  // changes whenever the network, its metadata or its head change.
  std::string fingerprint;
  // The model whose features the outputs carry: the learned head's base, else `classifier`.
  std::shared_ptr<const GraspClassifier> base;
  std::string base_fingerprint;
  std::shared_ptr<const LearnedHead> head;  // nullptr unless `classifier` is a learned head
  Probabilities prior;                      // the p(g) fusion divides by, one per label, > 0
  PriorSource prior_source = PriorSource::kModel;
  std::size_t prior_annotations = 0;  // how many labels an annotations prior counted

  const ModelInfo& info() const { return classifier->info(); }
};

// A loaded model, served under its own prior.
ServingModel serving_model(std::shared_ptr<const GraspClassifier> classifier,
                           std::string fingerprint);
// `head` over the features of `model`'s base, under the head's own prior.
ServingModel serving_model_with_head(const ServingModel& model, LearnedHead head);
// `model` with p(g) overridden. An override that leaves a label of the model without weight is
// not used (fusion divides by it): the model's own prior stays, under the given source.
ServingModel with_prior(ServingModel model, const GraspDistribution& prior, PriorSource source,
                        std::size_t annotations);

// The one serving model, swapped atomically as a whole.
class ServingModelSlot {
 public:
  // Whenever a model is served, the override stored for its name in `priors` (if given) applies.
  explicit ServingModelSlot(const PriorRepository* priors = nullptr) : priors_(priors) {}

  // nullptr until a model is served.
  std::shared_ptr<const ServingModel> current() const;
  // current(); unavailable while no model is served.
  std::shared_ptr<const ServingModel> require() const;

  // Serves `model`, under the override stored for its name when there is one.
  void serve(ServingModel model);
  // Serves the current model under `prior` (its own prior for nullopt) if it is still named
  // `model`; returns the snapshot serving afterwards.
  std::shared_ptr<const ServingModel> set_prior(const std::string& model,
                                                const std::optional<GraspDistribution>& prior,
                                                PriorSource source, std::size_t annotations);

 private:
  const PriorRepository* priors_;
  mutable std::mutex mutex_;  // guards current_, and makes each change read and swap at once
  std::shared_ptr<const ServingModel> current_;
};

}  // namespace grasp
