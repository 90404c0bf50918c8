#pragma once

#include <cstddef>
#include <string>
#include <vector>

#include "learned_head.h"

namespace grasp::test {

// A two-label head over one feature x (taken as it is: mean 0, scale 1): p(labels[0]) =
// sigmoid(2x); its prior is {0.75, 0.25}.
inline LearnedHead one_feature_head(int version, std::string base_model,
                                    std::vector<std::string> labels) {
  LearnedHead head;
  head.version = version;
  head.base_model = std::move(base_model);
  head.labels = std::move(labels);
  head.prior = {0.75, 0.25};
  head.model.classes = 2;
  head.model.dimensions = 1;
  head.model.mean = {0.0};
  head.model.scale = {1.0};
  head.model.weights = {1.0, 0.0, -1.0, 0.0};
  return head;
}

// A two-label head over `dimensions` features, every weight `weight` (0: it says the prior's
// nothing), for tests that need heads of a layout rather than their answers.
inline LearnedHead blank_head(std::string base_model, std::vector<std::string> labels,
                              std::size_t dimensions, double weight = 0.0) {
  LearnedHead head;
  head.base_model = std::move(base_model);
  head.labels = std::move(labels);
  head.prior = {0.75, 0.25};
  head.model.classes = 2;
  head.model.dimensions = dimensions;
  head.model.mean.assign(dimensions, 0.0);
  head.model.scale.assign(dimensions, 1.0);
  head.model.weights.assign(2 * (dimensions + 1), weight);
  return head;
}

}  // namespace grasp::test
