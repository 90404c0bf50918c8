#include "warm_up_image.h"

#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>
#include <vector>

#include "error.h"

namespace grasp {

std::string warm_up_jpeg() {
  cv::Mat image(480, 640, CV_8UC3);
  cv::RNG rng(20261213);  // fixed: the same bytes every start
  rng.fill(image, cv::RNG::UNIFORM, 0, 256);
  cv::GaussianBlur(image, image, cv::Size(7, 7), 0);  // texture a camera could see, not pure noise
  std::vector<unsigned char> bytes;
  if (!cv::imencode(".jpg", image, bytes, {cv::IMWRITE_JPEG_QUALITY, 90})) {
    throw Error(ErrorCode::kInternal, "cannot encode the warm-up image");
  }
  return std::string(bytes.begin(), bytes.end());
}

}  // namespace grasp
