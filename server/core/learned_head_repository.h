#pragma once

#include <cstddef>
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
  // The newest head over `base_model`'s features that is not retired and reads `dimensions`
  // features (0: any number); nullopt when none is. A head of another layout (trained by another
  // version of the server) is passed over for the newest one this base can feed.
  virtual std::optional<LearnedHead> latest(const std::string& base_model,
                                            std::size_t dimensions) const = 0;
  // Retires the head `version`: kept, but never served again (its version is not reused).
  // False when there is no such head, or it was retired already.
  virtual bool retire(int version) = 0;
};

}  // namespace grasp
