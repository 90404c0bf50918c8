#pragma once

#include <opencv2/core.hpp>
#include <string>
#include <utility>

#include "error.h"

namespace grasp {

// The Error a cv::Exception raised while `what` ran becomes, after logging OpenCV's own text
// (source file, line, assertion) for the operator: clients see `what` and the code, never
// OpenCV's internals. `code` is internal unless the input is to blame (an image OpenCV refused).
Error opencv_failure(const std::string& what, const cv::Exception& e,
                     ErrorCode code = ErrorCode::kInternal);

// Runs f and returns what it returns; a cv::Exception out of it is thrown as opencv_failure().
template <typename F>
decltype(auto) translate_opencv_errors(const std::string& what, F&& f) {
  try {
    return std::forward<F>(f)();
  } catch (const cv::Exception& e) {
    throw opencv_failure(what, e);
  }
}

}  // namespace grasp
