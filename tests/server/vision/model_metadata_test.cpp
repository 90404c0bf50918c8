#include "model_metadata.h"

#include <gtest/gtest.h>

#include <fstream>

#include "expect_error.h"
#include "temp_dir.h"

namespace grasp {
namespace {

class ModelMetadataTest : public ::testing::Test {
 protected:
  // Writes DIR/model.json with `fields` spliced after the required name and labels.
  std::string write(const std::string& fields,
                    const std::string& labels = R"(["medium_wrap", "tripod"])") {
    std::ofstream(dir_.file("model.json"))
        << R"({"name": "m", "network": "model.onnx", "labels": )" << labels
        << (fields.empty() ? "" : ", ") << fields << "}";
    return dir_.path().string();
  }

  test::TempDir dir_;
};

TEST_F(ModelMetadataTest, ReadsDefaults) {
  const ModelMetadata m = read_model_metadata(write(""));
  EXPECT_EQ(m.name, "m");
  EXPECT_EQ(m.kind, "image_cnn");
  EXPECT_EQ(m.directory, dir_.path().string());
  EXPECT_EQ(m.network, "model.onnx");
  EXPECT_EQ(m.labels, (std::vector<std::string>{"medium_wrap", "tripod"}));
  EXPECT_EQ(m.prior, (Probabilities{0.5, 0.5}));
  EXPECT_TRUE(m.outputs_logits);
  EXPECT_EQ(m.input.width, 224);
  EXPECT_TRUE(m.input.rgb);
}

TEST_F(ModelMetadataTest, ReadsEveryField) {
  const ModelMetadata m = read_model_metadata(write(
      R"("kind": "image_cnn", "version": "7", "description": "d", "licence": "MIT",
         "output": "probabilities", "output_name": "prob",
         "prior": {"medium_wrap": 3, "tripod": 1},
         "input": {"width": 64, "height": 48, "channel_order": "BGR", "mean": [0.1, 0.2, 0.3],
                   "std": [0.5, 0.6, 0.7], "center_crop": 0.875, "resize": "letterbox"})",
      R"(["MediumWrap", "Tripod"])"));
  EXPECT_EQ(m.version, "7");
  EXPECT_EQ(m.licence, "MIT");
  EXPECT_EQ(m.labels, (std::vector<std::string>{"medium_wrap", "tripod"}))
      << "names resolve to ids";
  EXPECT_FALSE(m.outputs_logits);
  EXPECT_EQ(m.output_name, "prob");
  EXPECT_DOUBLE_EQ(m.prior[0], 0.75) << "the prior is normalized";
  EXPECT_DOUBLE_EQ(m.prior[1], 0.25);
  EXPECT_EQ(m.input.width, 64);
  EXPECT_EQ(m.input.height, 48);
  EXPECT_FALSE(m.input.rgb);
  EXPECT_DOUBLE_EQ(m.input.mean[2], 0.3);
  EXPECT_DOUBLE_EQ(m.input.std[1], 0.6);
  EXPECT_DOUBLE_EQ(m.input.center_crop, 0.875);
  EXPECT_TRUE(m.input.letterbox);
}

TEST_F(ModelMetadataTest, RefusesBadLabels) {
  EXPECT_GRASP_ERROR(read_model_metadata(write("", R"(["medium_wrap", "jazz hands"])")),
                     ErrorCode::kInvalidInput, "label 'jazz hands' is not a grasp type");
  EXPECT_GRASP_ERROR(read_model_metadata(write("", R"(["medium_wrap", "MediumWrap"])")),
                     ErrorCode::kInvalidInput, "repeats");
  EXPECT_GRASP_ERROR(read_model_metadata(write("", R"(["medium_wrap"])")), ErrorCode::kInvalidInput,
                     "2+ labels");
  EXPECT_GRASP_ERROR(read_model_metadata(write("", R"([1, 2])")), ErrorCode::kInvalidInput,
                     "model.json");
}

TEST_F(ModelMetadataTest, RefusesABadPrior) {
  EXPECT_GRASP_ERROR(read_model_metadata(write(R"("prior": {"medium_wrap": 1})")),
                     ErrorCode::kInvalidInput, "prior lacks tripod");
  EXPECT_GRASP_ERROR(read_model_metadata(write(R"("prior": {"medium_wrap": 1, "tripod": 0})")),
                     ErrorCode::kInvalidInput, "prior of tripod must be above zero");
  EXPECT_GRASP_ERROR(read_model_metadata(write(R"("prior": [0.5, 0.5])")), ErrorCode::kInvalidInput,
                     "prior must be");
  EXPECT_GRASP_ERROR(read_model_metadata(write(R"("prior": {"medium_wrap": 1, "tripod": "x"})")),
                     ErrorCode::kInvalidInput, "model.json");
}

TEST_F(ModelMetadataTest, RefusesBadInputAndOutput) {
  const std::pair<const char*, const char*> cases[] = {
      {R"("output": "scores")", "output must be"},
      {R"("input": {"width": 0, "height": 32})", "1..4096"},
      {R"("input": {"height": 32})", "width"},
      {R"("input": {"width": 32, "height": 32, "channel_order": "RGBA"})", "channel_order"},
      {R"("input": {"width": 32, "height": 32, "mean": [0, 0]})", "mean must be a list of 3"},
      {R"("input": {"width": 32, "height": 32, "std": [1, 0, 1]})", "std entries must be positive"},
      {R"("input": {"width": 32, "height": 32, "center_crop": 0})", "center_crop"},
      {R"("input": {"width": 32, "height": 32, "resize": "squash"})", "resize must be"},
  };
  for (const auto& [fields, text] : cases) {
    SCOPED_TRACE(fields);
    EXPECT_GRASP_ERROR(read_model_metadata(write(fields)), ErrorCode::kInvalidInput, text);
  }
}

TEST_F(ModelMetadataTest, NamesTheFileOnEveryError) {
  EXPECT_GRASP_ERROR(read_model_metadata(dir_.file("nowhere")), ErrorCode::kInvalidInput,
                     "cannot read");
  std::ofstream(dir_.file("model.json")) << "{not json";
  EXPECT_GRASP_ERROR(read_model_metadata(dir_.path().string()), ErrorCode::kInvalidInput,
                     dir_.file("model.json"));
  std::ofstream(dir_.file("model.json")) << R"({"labels": ["tripod", "lateral"]})";
  EXPECT_GRASP_ERROR(read_model_metadata(dir_.path().string()), ErrorCode::kInvalidInput, "name");
}

}  // namespace
}  // namespace grasp
