#pragma once

#include <optional>
#include <string>
#include <vector>

#include "learned_head.h"

namespace grasp {

// Persistence for learned heads, so an accepted head survives a restart.
class LearnedHeadRepository {
 public:
  virtual ~LearnedHeadRepository() = default;
  // Stores it with the next version number and returns that number.
  virtual int save(const LearnedHead& head) = 0;
  // The newest head over `base_model`'s features that is not retired; nullopt when none is.
  virtual std::optional<LearnedHead> latest(const std::string& base_model) const = 0;
  // Retires the head `version`: kept, but never served again (its version is not reused).
  // False when there is no such head, or it was retired already.
  virtual bool retire(int version) = 0;
};

}  // namespace grasp
