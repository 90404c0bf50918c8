#pragma once

#include <string>

namespace grasp {

// A made-up 640x480 camera-like JPEG (textured, 4:2:0 colour) for recognizing once at start-up,
// so that the decoder's and the pipeline's code is paged in and their buffers are allocated
// before the first client waits on them.
std::string warm_up_jpeg();

}  // namespace grasp
