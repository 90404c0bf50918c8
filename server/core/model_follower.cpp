#include "model_follower.h"

#include "fusion.h"

namespace grasp {

bool ModelFollower::poll() {
  const std::int64_t heads = changes_("learned_heads");
  const std::int64_t priors = changes_("model_priors");
  const auto current = serving_.current();
  if (!current) return false;
  bool served = false;
  if (heads != heads_seen_) {
    heads_seen_ = heads;
    served = follow_head(*current);
  }
  if (priors != priors_seen_) {
    priors_seen_ = priors;
    served = follow_prior(served ? *serving_.current() : *current) || served;
  }
  return served;
}

bool ModelFollower::follow_head(const ServingModel& current) {
  // The newest head not retired that this base can feed, whichever way it moved: a head trained
  // by another server, or one retired there (DELETE /v1/models/head), which gives back the one
  // before it or the base. One of another layout (a server of another version trained it) is
  // passed over.
  auto latest = heads_.latest(current.base->info().name, current.base->info().feature_dimensions);
  if (!latest) {
    if (!current.head) return false;
    serving_.serve(serving_model(current.base, current.base_fingerprint));
    return true;
  }
  if (current.head && current.head->version == latest->version) return false;
  serving_.serve(serving_model_with_head(current, std::move(*latest)));
  return true;
}

bool ModelFollower::follow_prior(const ServingModel& current) {
  const std::string& name = current.info().name;
  const auto stored = priors_.find(name);
  if (!stored && current.prior_source == PriorSource::kModel) return false;
  if (stored && over_labels(*stored, current.info().labels) == current.prior) return false;
  serving_.set_prior(name, stored, PriorSource::kExplicit, 0);
  return true;
}

}  // namespace grasp
