#include "preprocessing.h"

#include <gtest/gtest.h>

#include "expect_error.h"
#include "test_images.h"

namespace grasp {
namespace {

using test::solid;

// The blob's value at channel c, row y, column x.
float at(const cv::Mat& blob, int c, int y, int x) {
  return blob.ptr<float>(0, c)[y * blob.size[3] + x];
}

TEST(ClampRoi, KeepsARegionInsideTheImage) {
  EXPECT_EQ(clamp_roi({10, 20, 30, 40}, {100, 100}), cv::Rect(10, 20, 30, 40));
}

TEST(ClampRoi, CutsARegionThatCrossesTheBorder) {
  EXPECT_EQ(clamp_roi({-10, 90, 50, 50}, {100, 100}), cv::Rect(0, 90, 40, 10));
}

TEST(ClampRoi, RefusesEmptyOutsideOrTinyRegions) {
  EXPECT_GRASP_ERROR(clamp_roi({0, 0, 0, 10}, {100, 100}), ErrorCode::kInvalidInput, "positive");
  EXPECT_GRASP_ERROR(clamp_roi({0, 0, 10, -1}, {100, 100}), ErrorCode::kInvalidInput, "positive");
  EXPECT_GRASP_ERROR(clamp_roi({200, 200, 10, 10}, {100, 100}), ErrorCode::kInvalidInput,
                     "outside the 100x100 image");
  EXPECT_GRASP_ERROR(clamp_roi({95, 0, 10, 10}, {100, 100}), ErrorCode::kInvalidInput, "8x8");
}

TEST(CropCenter, KeepsTheCentralFraction) {
  cv::Mat image = solid(100, 60, test::kBlue);
  const cv::Mat crop = crop_center(image, 0.5);
  EXPECT_EQ(crop.size(), cv::Size(50, 30));
  // A view of the middle: the top-left of the crop is pixel (25, 15) of the image.
  image.at<cv::Vec3b>(15, 25) = {1, 2, 3};
  EXPECT_EQ(crop.at<cv::Vec3b>(0, 0), cv::Vec3b(1, 2, 3));
  EXPECT_EQ(crop_center(image, 1.0).size(), image.size());
}

TEST(Letterbox, FitsInsideAndPadsWithBlack) {
  const Letterbox out = letterbox(solid(100, 50, test::kRed), {32, 32});
  EXPECT_EQ(out.image.size(), cv::Size(32, 32));
  EXPECT_DOUBLE_EQ(out.scale, 0.32);
  EXPECT_DOUBLE_EQ(out.offset.x, 0.0);
  EXPECT_DOUBLE_EQ(out.offset.y, 8.0);
  EXPECT_EQ(out.image.at<cv::Vec3b>(0, 16), cv::Vec3b(0, 0, 0));     // padding
  EXPECT_EQ(out.image.at<cv::Vec3b>(16, 16), cv::Vec3b(0, 0, 255));  // the image
  EXPECT_EQ(out.image.at<cv::Vec3b>(31, 16), cv::Vec3b(0, 0, 0));
}

TEST(ToBlob, IsOneByThreeByHeightByWidthInTheNetworksChannelOrder) {
  Preprocessing p;
  p.width = 8;
  p.height = 6;
  const cv::Mat blob = to_blob(solid(20, 10, test::kRed), p);
  ASSERT_EQ(blob.dims, 4);
  EXPECT_EQ(blob.size[0], 1);
  EXPECT_EQ(blob.size[1], 3);
  EXPECT_EQ(blob.size[2], 6);
  EXPECT_EQ(blob.size[3], 8);
  EXPECT_EQ(blob.type(), CV_32F);
  // RGB: red is channel 0, scaled to [0, 1].
  EXPECT_FLOAT_EQ(at(blob, 0, 3, 4), 1.0f);
  EXPECT_FLOAT_EQ(at(blob, 1, 3, 4), 0.0f);
  EXPECT_FLOAT_EQ(at(blob, 2, 3, 4), 0.0f);
  p.rgb = false;
  const cv::Mat bgr = to_blob(solid(20, 10, test::kRed), p);
  EXPECT_FLOAT_EQ(at(bgr, 0, 3, 4), 0.0f);
  EXPECT_FLOAT_EQ(at(bgr, 2, 3, 4), 1.0f);
}

TEST(ToBlob, AppliesMeanAndStdPerChannel) {
  Preprocessing p;
  p.width = p.height = 4;
  p.mean = {0.5, 0.25, 0.0};
  p.std = {0.5, 0.25, 2.0};
  // BGR (0, 255, 255) is RGB (1, 1, 0): (1-0.5)/0.5, (1-0.25)/0.25, (0-0)/2.
  const cv::Mat blob = to_blob(solid(4, 4, cv::Scalar(0, 255, 255)), p);
  EXPECT_FLOAT_EQ(at(blob, 0, 1, 1), 1.0f);
  EXPECT_FLOAT_EQ(at(blob, 1, 1, 1), 3.0f);
  EXPECT_FLOAT_EQ(at(blob, 2, 1, 1), 0.0f);
}

TEST(ToBlob, CropsTheCentreBeforeResizing) {
  // A red centre in a blue frame: with center_crop 0.5 only red reaches the network.
  cv::Mat image = solid(40, 40, test::kBlue);
  image(cv::Rect(10, 10, 20, 20)).setTo(test::kRed);
  Preprocessing p;
  p.width = p.height = 8;
  p.center_crop = 0.5;
  const cv::Mat blob = to_blob(image, p);
  EXPECT_EQ(cv::countNonZero(cv::Mat(8, 8, CV_32F, const_cast<float*>(blob.ptr<float>(0, 2)))), 0);
  p.center_crop = 1.0;
  const cv::Mat whole = to_blob(image, p);
  EXPECT_FLOAT_EQ(at(whole, 2, 0, 0), 1.0f);  // the blue frame is there without the crop
}

TEST(ToBlob, LetterboxKeepsTheAspect) {
  Preprocessing p;
  p.width = p.height = 8;
  p.letterbox = true;
  const cv::Mat blob = to_blob(solid(16, 8, test::kRed), p);
  EXPECT_FLOAT_EQ(at(blob, 0, 0, 4), 0.0f);  // padding row
  EXPECT_FLOAT_EQ(at(blob, 0, 4, 4), 1.0f);
}

}  // namespace
}  // namespace grasp
