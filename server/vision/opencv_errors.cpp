#include "opencv_errors.h"

#include "log.h"

namespace grasp {

Error opencv_failure(const std::string& what, const cv::Exception& e, ErrorCode code) {
  log_event(LogLevel::kError, what + " failed inside OpenCV", {{"opencv", e.what()}});
  return Error(code, what + " failed (an OpenCV error; the server log has its details)");
}

}  // namespace grasp
