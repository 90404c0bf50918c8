// Writes the clips the end-to-end video test sends: each PHOTO moved 2 px a frame for FRAMES
// frames, one after the other, at 640x480 and 30 fps, MJPEG in AVI.
// Usage: make_test_video OUT.avi PHOTO FRAMES [PHOTO FRAMES ...]

#include <cstdlib>
#include <iostream>
#include <opencv2/imgcodecs.hpp>

#include "test_videos.h"

int main(int argc, char** argv) {
  if (argc < 4 || argc % 2 != 0) {
    std::cerr << "usage: make_test_video OUT.avi PHOTO FRAMES [PHOTO FRAMES ...]\n";
    return 2;
  }
  std::vector<cv::Mat> frames;
  for (int i = 2; i + 1 < argc; i += 2) {
    const cv::Mat photo = cv::imread(argv[i]);
    if (photo.empty()) {
      std::cerr << "cannot read " << argv[i] << "\n";
      return 1;
    }
    for (const cv::Mat& frame :
         grasp::test::moving_clip(photo, {640, 480}, std::atoi(argv[i + 1]), 2, 0)) {
      frames.push_back(frame);
    }
  }
  if (!grasp::test::write_video(argv[1], frames, 30.0, "MJPG")) {
    std::cerr << "this OpenCV cannot write MJPG AVI\n";
    return 1;
  }
  return 0;
}
