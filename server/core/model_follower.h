#pragma once

#include <cstdint>
#include <functional>
#include <string_view>

#include "learned_head_repository.h"
#include "prior_repository.h"
#include "serving_model.h"

namespace grasp {

// Keeps this server serving what a store shared with other servers says: the newest learned head
// not retired over the served model's base (the base alone when none is left; what is served
// stays when that head reads another layout), and the stored p(g) override. A head trained or
// retired, or a prior set, through another replica reaches this one by poll(), which reads the
// store only when `changes(table)` (what others changed in "learned_heads" or "model_priors") has
// moved.
class ModelFollower {
 public:
  using Changes = std::function<std::int64_t(std::string_view table)>;

  ModelFollower(ServingModelSlot& serving, const LearnedHeadRepository& heads,
                const PriorRepository& priors, Changes changes)
      : serving_(serving), heads_(heads), priors_(priors), changes_(std::move(changes)) {}

  // Serves what changed since the last call; true when it served something new.
  bool poll();

 private:
  bool follow_head(const ServingModel& current);
  bool follow_prior(const ServingModel& current);

  ServingModelSlot& serving_;
  const LearnedHeadRepository& heads_;
  const PriorRepository& priors_;
  Changes changes_;
  std::int64_t heads_seen_ = 0;
  std::int64_t priors_seen_ = 0;
};

}  // namespace grasp
