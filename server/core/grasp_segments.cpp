#include "grasp_segments.h"

#include <algorithm>
#include <cmath>
#include <limits>

#include "error.h"

namespace grasp {
namespace {

// The emission of a state that disagrees with whether a hand is there: a grasp without a hand,
// or "no grasp" with one. Lower than any fused probability of a label, so a seen hand is
// always some grasp, unless switching to it costs more than a few frames' evidence.
constexpr double kMissing = 1e-4;
// Fused probabilities are floored here before their log, so a label at exactly 0 stays reachable.
constexpr double kFloor = 1e-12;

double emission(const FrameEvidence& frame, std::size_t state, std::size_t labels) {
  const bool none = state == labels;
  if (!frame.hand) return std::log(none ? 1.0 : kMissing);
  if (none) return std::log(kMissing);
  return std::log(std::max(frame.fused[state], kFloor));
}

}  // namespace

std::vector<GraspSegment> decode_segments(const std::vector<FrameEvidence>& frames,
                                          std::size_t labels, const SegmentOptions& options) {
  if (labels == 0) throw Error(ErrorCode::kInternal, "decode_segments needs at least one label");
  for (const FrameEvidence& frame : frames) {
    if (frame.hand && frame.fused.size() != labels) {
      throw Error(ErrorCode::kInternal, "a frame's distribution does not match the labels");
    }
  }
  if (frames.empty()) return {};
  const std::size_t states = labels + 1;  // the last is "no grasp"
  std::vector<double> score(states);
  for (std::size_t s = 0; s < states; ++s) score[s] = emission(frames[0], s, labels);
  // back[t][s]: the state at t-1 on the best path into s at t.
  std::vector<std::vector<std::size_t>> back(frames.size(), std::vector<std::size_t>(states));
  std::vector<double> next(states);
  for (std::size_t t = 1; t < frames.size(); ++t) {
    const std::size_t best_before =
        static_cast<std::size_t>(std::max_element(score.begin(), score.end()) - score.begin());
    for (std::size_t s = 0; s < states; ++s) {
      // Staying is free; any switch costs the same, so the best switch comes from the best state.
      const double stay = score[s];
      const double switched = score[best_before] - options.switch_cost;
      const bool switching = best_before != s && switched > stay;
      back[t][s] = switching ? best_before : s;
      next[s] = (switching ? switched : stay) + emission(frames[t], s, labels);
    }
    score.swap(next);
  }
  std::vector<std::size_t> path(frames.size());
  path.back() =
      static_cast<std::size_t>(std::max_element(score.begin(), score.end()) - score.begin());
  for (std::size_t t = frames.size() - 1; t > 0; --t) path[t - 1] = back[t][path[t]];

  const auto end_of = [&frames](std::size_t last) {
    if (last + 1 < frames.size()) return frames[last + 1].time;
    if (last == 0) return frames[last].time;
    return frames[last].time + (frames[last].time - frames[last - 1].time);
  };
  std::vector<GraspSegment> segments;
  for (std::size_t t = 0; t < frames.size();) {
    std::size_t until = t;
    while (until + 1 < frames.size() && path[until + 1] == path[t]) ++until;
    if (path[t] != labels) {
      GraspSegment segment;
      segment.first = t;
      segment.last = until;
      segment.start = frames[t].time;
      segment.end = end_of(until);
      segment.grasp = path[t];
      segment.object = frames[t].object;
      double sum = 0.0;
      for (std::size_t k = t; k <= until; ++k) {
        if (frames[k].hand) sum += frames[k].fused[path[t]];
      }
      segment.mean_probability = sum / static_cast<double>(until - t + 1);
      segments.push_back(std::move(segment));
    }
    t = until + 1;
  }
  return segments;
}

}  // namespace grasp
