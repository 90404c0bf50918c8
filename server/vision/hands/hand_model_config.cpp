#include "hand_model_config.h"

#include <nlohmann/json.hpp>

#include "error.h"
#include "model_json.h"

namespace grasp {
namespace {

using nlohmann::json;

double fraction(const json& thresholds, const char* key, double fallback) {
  const double value = thresholds.value(key, fallback);
  if (!(value >= 0.0 && value <= 1.0)) {
    throw Error(ErrorCode::kInvalidInput, std::string("thresholds.") + key + " must be in [0, 1]");
  }
  return value;
}

std::string file_name(const json& meta, const char* key) {
  const std::string name = meta.at(key).get<std::string>();
  if (name.empty() || name.find('/') != std::string::npos) {
    throw Error(ErrorCode::kInvalidInput, std::string(key) + " must name a file in the directory");
  }
  return name;
}

}  // namespace

HandModelConfig read_hand_model_config(const std::string& directory) {
  return read_model_json(directory, [&directory](const json& meta) {
    HandModelConfig c;
    c.directory = directory;
    c.name = meta.at("name").get<std::string>();
    c.version = meta.value("version", "1");
    c.description = meta.value("description", "");
    c.palm_detector = file_name(meta, "palm_detector");
    c.landmark_model = file_name(meta, "landmark_model");
    c.grasp_head = file_name(meta, "grasp_head");
    const json thresholds = meta.value("thresholds", json::object());
    HandTrackerOptions& t = c.tracker;
    t.min_palm_score = fraction(thresholds, "min_palm_score", t.min_palm_score);
    t.min_presence = fraction(thresholds, "min_presence", t.min_presence);
    t.accept_quality = fraction(thresholds, "accept_quality", t.accept_quality);
    t.min_quality = fraction(thresholds, "min_quality", t.min_quality);
    if (t.min_quality > t.accept_quality) {
      throw Error(ErrorCode::kInvalidInput, "thresholds.min_quality exceeds accept_quality");
    }
    t.max_hands = meta.value("max_hands", t.max_hands);
    if (t.max_hands < 1 || t.max_hands > 8) {
      throw Error(ErrorCode::kInvalidInput, "max_hands must be 1..8");
    }
    t.fallback_search = meta.value("fallback_search", t.fallback_search);
    t.crop_first = meta.value("crop_first", t.crop_first);
    t.single_look = meta.value("single_look", t.single_look);
    return c;
  });
}

}  // namespace grasp
