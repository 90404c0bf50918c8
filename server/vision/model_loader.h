#pragma once

#include <memory>
#include <string>

#include "grasp_classifier.h"
#include "serving_model.h"

namespace grasp {

struct ModelLoadOptions {
  std::size_t instances = 1;  // network copies, one per concurrent request
  std::size_t max_pixels = 40'000'000;
};

// How many threads OpenCV uses inside each forward pass (and its other parallel calls), for the
// whole process; 0 leaves OpenCV's default, one per core.
void set_inference_threads(std::size_t threads);

// Loads the model in `directory` by the kind its model.json names.
std::shared_ptr<const GraspClassifier> load_model(const std::string& directory,
                                                  const ModelLoadOptions& options);

// What identifies the model in `directory`: the SHA-256 of every regular file in it (names and
// contents, in name order), cut to 16 hex digits.
std::string fingerprint_of(const std::string& directory);

// load_model() with its fingerprint, ready to serve under its own prior.
ServingModel load_serving_model(const std::string& directory, const ModelLoadOptions& options);

}  // namespace grasp
