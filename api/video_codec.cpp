#include "video_codec.h"

#include <cmath>

#include "grasp_taxonomy.h"

namespace grasp::api {
namespace {

double rounded(double value, double step) { return std::round(value / step) * step; }

Json probabilities(const Probabilities& p) {
  Json out = Json::array();
  for (double v : p) out.push_back(rounded(v, 1e-5));
  return out;
}

Json runs(const NetworkRuns& network_runs) {
  Json out = Json::object();
  for (const auto& [network, count] : network_runs) out[network] = count;
  return out;
}

Json compact_hand(const HandObservation& hand) {
  Json points = Json::array();
  for (const Point3& p : hand.landmarks) points.push_back({rounded(p.x, 0.1), rounded(p.y, 0.1)});
  return {{"box",
           {{"x", rounded(hand.box.x, 0.1)},
            {"y", rounded(hand.box.y, 0.1)},
            {"width", rounded(hand.box.width, 0.1)},
            {"height", rounded(hand.box.height, 0.1)}}},
          {"quality", hand.quality ? Json(rounded(*hand.quality, 1e-3)) : Json(nullptr)},
          {"handedness", hand.handedness},
          {"landmarks", std::move(points)},
          {"selection", hand.selection}};
}

std::string grasp_name(const std::string& id) {
  const GraspType* type = find_grasp_type(id);
  return type ? std::string(type->display_name) : id;
}

}  // namespace

Json encode_video_header(const ModelInfo& model, const VideoInfo& info) {
  return {{"type", "video"},
          {"model", {{"name", model.name}, {"kind", model.kind}, {"version", model.version}}},
          {"labels", model.labels},
          {"video",
           {{"fps", info.fps},
            {"frames", info.frames},
            {"sampled_frames", info.sampled_frames},
            {"seconds", info.seconds},
            {"width", info.width},
            {"height", info.height}}}};
}

Json encode_video_frame(const FrameRecognition& frame) {
  const Recognition& r = frame.recognition;
  const std::string& best = r.model->info().labels[r.best];
  Json others = Json::array();
  for (const OtherHandRecognition& other : r.other_hands) {
    Json hand = compact_hand(other.hand);
    hand["grasp"] = r.model->info().labels[other.best];
    hand["fused"] = probabilities(other.fused);
    others.push_back(std::move(hand));
  }
  return {{"type", "frame"},
          {"index", frame.index},
          {"time", rounded(frame.time, 1e-4)},
          {"grasp", r.hand ? Json(best) : Json(nullptr)},
          {"probability", rounded(r.fused[r.best], 1e-5)},
          {"object", r.object.query},
          {"hand", r.hand ? compact_hand(*r.hand) : Json(nullptr)},
          {"other_hands", std::move(others)},
          {"classifier", probabilities(r.classifier)},
          {"affordance", probabilities(r.affordance)},
          {"fused", probabilities(r.fused)},
          {"network_runs", runs(r.network_runs)},
          {"notes", r.notes}};
}

Json encode_video_segments(const VideoRecognition& result) {
  const std::vector<std::string>& labels = result.model->info().labels;
  Json segments = Json::array();
  for (const GraspSegment& s : result.segments) {
    segments.push_back({{"start", rounded(s.start, 1e-4)},
                        {"end", rounded(s.end, 1e-4)},
                        {"first_frame", result.frame_indices[s.first]},
                        {"last_frame", result.frame_indices[s.last]},
                        {"grasp", labels[s.grasp]},
                        {"grasp_name", grasp_name(labels[s.grasp])},
                        {"object", s.object},
                        {"mean_probability", rounded(s.mean_probability, 1e-5)}});
  }
  return {{"type", "segments"},
          {"frames_analysed", result.frames},
          {"network_runs", runs(result.network_runs)},
          {"segments", std::move(segments)},
          {"notes", result.notes}};
}

Json encode_video(const ModelInfo& model, const VideoInfo& info, Json frames,
                  const VideoRecognition& result) {
  Json out = encode_video_header(model, info);
  out.erase("type");
  out["frames"] = std::move(frames);
  Json tail = encode_video_segments(result);
  out["frames_analysed"] = tail["frames_analysed"];
  out["network_runs"] = std::move(tail["network_runs"]);
  out["segments"] = std::move(tail["segments"]);
  out["notes"] = std::move(tail["notes"]);
  return out;
}

}  // namespace grasp::api
