// The OpenCV adapter's translation: a cv::Exception becomes the project's Error, and OpenCV's
// text (source file, line, assertion) goes to the log, not into the message a client sees.
#include "opencv_errors.h"

#include <gtest/gtest.h>

#include <opencv2/imgproc.hpp>

#include "expect_error.h"

namespace grasp {
namespace {

TEST(TranslateOpencvErrors, ReturnsWhatTheCallReturns) {
  EXPECT_EQ(translate_opencv_errors("adding", [] { return 2 + 2; }), 4);
}

TEST(TranslateOpencvErrors, AnOpenCvAssertionBecomesAnInternalErrorWithoutItsText) {
  testing::internal::CaptureStderr();
  try {
    translate_opencv_errors("resizing the image", [] {
      cv::Mat image;
      cv::resize(image, image, cv::Size());  // asserts: an empty source
    });
    ADD_FAILURE() << "no error";
  } catch (const Error& e) {
    EXPECT_EQ(e.code(), ErrorCode::kInternal);
    EXPECT_EQ(std::string(e.what()).rfind("resizing the image failed", 0), 0u) << e.what();
    EXPECT_EQ(std::string(e.what()).find("OpenCV("), std::string::npos) << e.what();
    EXPECT_EQ(std::string(e.what()).find("Assertion"), std::string::npos) << e.what();
  }
  const std::string log = testing::internal::GetCapturedStderr();
  EXPECT_NE(log.find("resizing the image failed inside OpenCV"), std::string::npos) << log;
  EXPECT_NE(log.find("Assertion failed"), std::string::npos) << log;
}

TEST(TranslateOpencvErrors, AnImageOpenCvRefusesCanBeTheClientsFault) {
  testing::internal::CaptureStderr();
  const Error error =
      opencv_failure("decoding the png image", cv::Exception(), ErrorCode::kInvalidInput);
  testing::internal::GetCapturedStderr();
  EXPECT_EQ(error.code(), ErrorCode::kInvalidInput);
}

}  // namespace
}  // namespace grasp
