// The pooling of the landmark network's last residual block into a learned head's features.

#include <gtest/gtest.h>

#include <opencv2/core.hpp>
#include <vector>

#include "error.h"
#include "expect_error.h"
#include "landmark_model.h"

namespace grasp {
namespace {

// A 1x2x7x7 map whose channel 0 holds y * 7 + x and channel 1 holds 1 everywhere.
cv::Mat numbered_map() {
  cv::Mat map(std::vector<int>{1, 2, 7, 7}, CV_32F);
  for (int y = 0; y < 7; ++y) {
    for (int x = 0; x < 7; ++x) {
      map.ptr<float>(0, 0)[y * 7 + x] = static_cast<float>(y * 7 + x);
      map.ptr<float>(0, 1)[y * 7 + x] = 1.0f;
    }
  }
  return map;
}

// The mean of y * 7 + x over rows [top, bottom) and columns [left, right).
float expected_mean(int top, int bottom, int left, int right) {
  double sum = 0.0;
  for (int y = top; y < bottom; ++y) {
    for (int x = left; x < right; ++x) sum += y * 7 + x;
  }
  return static_cast<float>(sum / ((bottom - top) * (right - left)));
}

TEST(LandmarkPooling, WholeMapThenEachQuadrantChannelByChannel) {
  const std::vector<float> pooled = pool_whole_and_quadrants(numbered_map());
  ASSERT_EQ(pooled.size(), 10u);
  // Whole, then top-left, top-right, bottom-left, bottom-right; on a 7x7 map the middle row
  // and column (3) belong to the lower and right quadrants.
  EXPECT_FLOAT_EQ(pooled[0], 24.0f);
  EXPECT_FLOAT_EQ(pooled[2], expected_mean(0, 3, 0, 3));
  EXPECT_FLOAT_EQ(pooled[4], expected_mean(0, 3, 3, 7));
  EXPECT_FLOAT_EQ(pooled[6], expected_mean(3, 7, 0, 3));
  EXPECT_FLOAT_EQ(pooled[8], expected_mean(3, 7, 3, 7));
  for (int area = 0; area < 5; ++area) EXPECT_FLOAT_EQ(pooled[2 * area + 1], 1.0f);
}

TEST(LandmarkPooling, RefusesWhatIsNotAOneImageFloatMap) {
  EXPECT_GRASP_ERROR(pool_whole_and_quadrants(cv::Mat(7, 7, CV_32F, 0.0f)), ErrorCode::kInternal,
                     "1xCxHxW");
  EXPECT_GRASP_ERROR(pool_whole_and_quadrants(cv::Mat(std::vector<int>{2, 3, 7, 7}, CV_32F, 0.0f)),
                     ErrorCode::kInternal, "1xCxHxW");
  EXPECT_GRASP_ERROR(pool_whole_and_quadrants(cv::Mat(std::vector<int>{1, 3, 1, 7}, CV_32F, 0.0f)),
                     ErrorCode::kInternal, "1xCxHxW");
  EXPECT_GRASP_ERROR(pool_whole_and_quadrants(cv::Mat(std::vector<int>{1, 3, 7, 7}, CV_8U, 0)),
                     ErrorCode::kInternal, "1xCxHxW");
}

}  // namespace
}  // namespace grasp
