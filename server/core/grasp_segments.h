#pragma once

#include <cstddef>
#include <string>
#include <vector>

#include "fusion.h"

namespace grasp {

// What one sampled frame of a demonstration says, for the temporal model.
struct FrameEvidence {
  double time = 0.0;    // seconds from the video's start
  bool hand = false;    // a hand was found; `fused` is read only then
  Probabilities fused;  // p(g|i,o) over the model's labels
  std::string object;   // the object the frame was fused with
};

// The temporal model's knobs. Per frame a grasp state g emits p(g|i,o) when a hand is seen and
// kMissing when none is; the "no grasp" state emits 1 and kMissing the other way round.
struct SegmentOptions {
  // Nats paid for changing state: a lone frame that disagrees with its neighbours by less than
  // twice this (in log probability) does not start a segment of its own.
  double switch_cost = 4.0;
};

// A run of frames decoded as one grasp.
struct GraspSegment {
  std::size_t first = 0;  // index into the frames decoded
  std::size_t last = 0;   // inclusive
  double start = 0.0;     // the first frame's time
  // Where the last frame's span ends: the next frame's time, or for the clip's last frame its
  // time plus the step before it (its own time for a one-frame clip).
  double end = 0.0;
  std::size_t grasp = 0;          // label index
  std::string object;             // the object of the segment's first frame
  double mean_probability = 0.0;  // mean p(g|i,o) of `grasp` over the segment's frames
};

// The most likely state sequence (Viterbi) over the labels plus "no grasp", with switch_cost for
// every change, as segments of grasp states in time order. Frames are in time order; every
// `fused` of a frame with a hand has one entry per label (`labels` of them, labels >= 1).
std::vector<GraspSegment> decode_segments(const std::vector<FrameEvidence>& frames,
                                          std::size_t labels, const SegmentOptions& options = {});

}  // namespace grasp
