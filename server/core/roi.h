#pragma once

#include <string>

namespace grasp {

// A region of interest in image pixels.
struct Roi {
  int x = 0;
  int y = 0;
  int width = 0;
  int height = 0;
};

// Each side within +-100000 pixels; invalid_input otherwise. (The image bounds are checked later.)
Roi make_roi(long long x, long long y, long long width, long long height);

// "x,y,width,height", four integers, through make_roi; invalid_input otherwise.
Roi parse_roi(const std::string& text);

}  // namespace grasp
