#include "hand_model_config.h"

#include <gtest/gtest.h>

#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <string>

#include "error.h"

namespace grasp {
namespace {

namespace fs = std::filesystem;

class HandModelConfigTest : public ::testing::Test {
 protected:
  void SetUp() override {
    std::string pattern = (fs::temp_directory_path() / "hand-config-XXXXXX").string();
    ASSERT_NE(mkdtemp(pattern.data()), nullptr);
    dir_ = pattern;
  }
  void TearDown() override {
    std::error_code ignored;
    fs::remove_all(dir_, ignored);
  }
  void write(const std::string& text) { std::ofstream(dir_ / "model.json") << text; }

  fs::path dir_;
};

constexpr const char* kFiles =
    R"("palm_detector": "p.onnx", "landmark_model": "l.onnx", "grasp_head": "h.json")";

TEST_F(HandModelConfigTest, ReadsFilesAndThresholds) {
  write(std::string(R"({"name": "hands", "kind": "mediapipe_hands", "version": "7", )") + kFiles +
        R"(, "thresholds": {"min_palm_score": 0.6, "accept_quality": 0.4}, "max_hands": 1,
            "fallback_search": false})");
  const HandModelConfig c = read_hand_model_config(dir_.string());
  EXPECT_EQ(c.name, "hands");
  EXPECT_EQ(c.version, "7");
  EXPECT_EQ(c.palm_detector, "p.onnx");
  EXPECT_EQ(c.landmark_model, "l.onnx");
  EXPECT_EQ(c.grasp_head, "h.json");
  EXPECT_DOUBLE_EQ(c.tracker.min_palm_score, 0.6);
  EXPECT_DOUBLE_EQ(c.tracker.accept_quality, 0.4);
  EXPECT_DOUBLE_EQ(c.tracker.min_quality, HandTrackerOptions{}.min_quality);  // the default
  EXPECT_EQ(c.tracker.max_hands, 1);
  EXPECT_FALSE(c.tracker.fallback_search);
}

void expect_invalid(const std::string& directory, const std::string& fragment) {
  try {
    read_hand_model_config(directory);
    ADD_FAILURE() << "expected invalid_input mentioning " << fragment;
  } catch (const Error& e) {
    EXPECT_EQ(e.code(), ErrorCode::kInvalidInput);
    EXPECT_NE(std::string(e.what()).find(fragment), std::string::npos) << e.what();
    EXPECT_NE(std::string(e.what()).find("model.json"), std::string::npos) << e.what();
  }
}

TEST_F(HandModelConfigTest, NamesWhatIsMissingOrWrong) {
  write(R"({"name": "hands", "landmark_model": "l.onnx", "grasp_head": "h.json"})");
  expect_invalid(dir_.string(), "palm_detector");
  write(std::string(R"({"name": "hands", )") + kFiles + R"(, "thresholds": {"min_quality": 1.5}})");
  expect_invalid(dir_.string(), "min_quality");
  write(std::string(R"({"name": "hands", )") + kFiles +
        R"(, "thresholds": {"min_quality": 0.5, "accept_quality": 0.3}})");
  expect_invalid(dir_.string(), "accept_quality");
  write(R"({"name": "hands", "palm_detector": "../p.onnx", "landmark_model": "l.onnx",
            "grasp_head": "h.json"})");
  expect_invalid(dir_.string(), "palm_detector");
  write("{not json");
  expect_invalid(dir_.string(), "parse");
}

TEST_F(HandModelConfigTest, NamesAMissingFile) {
  expect_invalid((dir_ / "absent").string(), "cannot read");
}

}  // namespace
}  // namespace grasp
