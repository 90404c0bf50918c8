#pragma once

#include <cstdint>
#include <optional>
#include <string>
#include <string_view>
#include <vector>

#include "fusion.h"

namespace grasp {

// The reference implementation's two ways to turn observations into p(g|o).
enum class AffordanceKind {
  kVaried,   // observation counts, normalized
  kUniform,  // equal weight over every grasp type ever observed on the object
};

const char* to_string(AffordanceKind kind);
// nullopt for anything but "varied" or "uniform" (compared forgivingly).
std::optional<AffordanceKind> parse_affordance_kind(std::string_view text);

// What an object affords for one named task ("drink", "hang"): the same counts and explicit
// distribution as the object's own, kept apart from them.
struct TaskAffordance {
  std::string name;                               // as first written; lookups compare name_key()s
  GraspDistribution counts;                       // observations per grasp id; only entries > 0
  std::optional<GraspDistribution> distribution;  // takes precedence over counts while set
  std::int64_t revision = 0;                      // the database revision of this task's last write
};

// One object of the affordance database.
struct ObjectAffordance {
  std::string name;  // as first written; lookups compare name_key()s
  std::vector<std::string> aliases;
  GraspDistribution counts;  // observations per grasp id; only entries > 0
  // Set by an explicit PUT or a CSV import; takes precedence over counts while set.
  std::optional<GraspDistribution> distribution;
  std::int64_t revision = 0;          // the database revision of this object's last write
  std::vector<TaskAffordance> tasks;  // ordered by name_key()
};

// What p(g|o) is for this object: the explicit distribution when set, else normalized counts
// (kVaried) or equal weight over the grasps with non-zero entries (kUniform). Empty when the
// object has neither counts nor a distribution.
GraspDistribution affordance_of(const ObjectAffordance& object, AffordanceKind kind);

// "distribution" or "counts": which of the two affordance_of used.
const char* affordance_source(const ObjectAffordance& object);

// p(g|o,t), as affordance_of: the task's distribution when set, else its counts.
GraspDistribution affordance_of(const TaskAffordance& task, AffordanceKind kind);
const char* affordance_source(const TaskAffordance& task);

// The object's task whose name has the name_key() of `task`; nullptr if none.
const TaskAffordance* find_task(const ObjectAffordance& object, std::string_view task);

}  // namespace grasp
