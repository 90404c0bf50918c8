#pragma once

// What the tests of the default model on the shared photos have in common. Environment:
// GRASP_MODELS_DIR (the directory tools/prepare_default_model.sh fills; the model is its default/)
// and GRASP_SHARED_DIR (with data/images/).

#include <gtest/gtest.h>

#include <cstdlib>
#include <filesystem>
#include <optional>
#include <string>

namespace grasp::test {

inline std::optional<std::filesystem::path> directory_from_env(const char* variable) {
  const char* value = std::getenv(variable);
  if (value == nullptr || *value == '\0' || !std::filesystem::is_directory(value)) {
    return std::nullopt;
  }
  return std::filesystem::path(value);
}

// GRASP_MODELS_DIR/default, when it holds a model.json.
inline std::optional<std::filesystem::path> default_model_dir() {
  const auto models = directory_from_env("GRASP_MODELS_DIR");
  if (!models || !std::filesystem::exists(*models / "default" / "model.json")) return std::nullopt;
  return *models / "default";
}

// A test of the default model on the shared photos: skips, saying why, when either is missing,
// and fails when the model is there but did not load.
class SharedPhotosTest : public ::testing::Test {
 protected:
  // From SetUp: whether the suite's model loaded, and why not when it was there but failed.
  void require_model_and_photos(bool loaded, const std::string& load_error) {
    if (!load_error.empty()) FAIL() << "the default model did not load: " << load_error;
    if (!loaded) {
      GTEST_SKIP() << "no model: set GRASP_MODELS_DIR to a directory holding default/model.json "
                      "(tools/prepare_default_model.sh BUILD_DIR/models writes it)";
    }
    const auto shared = directory_from_env("GRASP_SHARED_DIR");
    if (!shared || !std::filesystem::is_directory(*shared / "data" / "images")) {
      GTEST_SKIP() << "no photos: set GRASP_SHARED_DIR to the shared folder with data/images/";
    }
    images_ = *shared / "data" / "images";
  }

  std::filesystem::path images_;
};

}  // namespace grasp::test
