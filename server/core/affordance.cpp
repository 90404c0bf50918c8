#include "affordance.h"

#include "grasp_taxonomy.h"
#include "name_key.h"

namespace grasp {
namespace {

GraspDistribution normalized_map(const GraspDistribution& values) {
  double sum = 0.0;
  for (const auto& [grasp, value] : values) sum += value;
  GraspDistribution out;
  if (!(sum > 0.0)) return out;
  for (const auto& [grasp, value] : values) {
    if (value > 0.0) out[grasp] = value / sum;
  }
  return out;
}

GraspDistribution uniform_over_support(const GraspDistribution& values) {
  GraspDistribution support;
  for (const auto& [grasp, value] : values) {
    if (value > 0.0) support[grasp] = 1.0;
  }
  return normalized_map(support);
}

GraspDistribution affordance_from(const GraspDistribution& counts,
                                  const std::optional<GraspDistribution>& distribution,
                                  AffordanceKind kind) {
  const GraspDistribution& source = distribution ? *distribution : counts;
  return kind == AffordanceKind::kVaried ? normalized_map(source) : uniform_over_support(source);
}

}  // namespace

const char* to_string(AffordanceKind kind) {
  return kind == AffordanceKind::kVaried ? "varied" : "uniform";
}

std::optional<AffordanceKind> parse_affordance_kind(std::string_view text) {
  const std::string key = name_key(text);
  if (key == "varied") return AffordanceKind::kVaried;
  if (key == "uniform" || key == "uniformal") return AffordanceKind::kUniform;
  return std::nullopt;
}

GraspDistribution affordance_of(const ObjectAffordance& object, AffordanceKind kind) {
  return affordance_from(object.counts, object.distribution, kind);
}

const char* affordance_source(const ObjectAffordance& object) {
  return object.distribution ? "distribution" : "counts";
}

GraspDistribution affordance_of(const TaskAffordance& task, AffordanceKind kind) {
  return affordance_from(task.counts, task.distribution, kind);
}

const char* affordance_source(const TaskAffordance& task) {
  return task.distribution ? "distribution" : "counts";
}

const TaskAffordance* find_task(const ObjectAffordance& object, std::string_view task) {
  const std::string key = name_key(task);
  if (key.empty()) return nullptr;
  for (const TaskAffordance& candidate : object.tasks) {
    if (name_key(candidate.name) == key) return &candidate;
  }
  return nullptr;
}

}  // namespace grasp
