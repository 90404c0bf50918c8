#include "grasp_classifier.h"

#include "error.h"

namespace grasp {

VideoInfo GraspClassifier::probe_video(const VideoInput&, const VideoLimits&) const {
  throw Error(ErrorCode::kUnsupportedMedia,
              "the model '" + info().name + "' (" + info().kind + ") does not take videos");
}

void GraspClassifier::classify_video(const VideoInput& video, const VideoLimits& limits,
                                     const std::function<void(Frame)>&) const {
  probe_video(video, limits);
}

}  // namespace grasp
