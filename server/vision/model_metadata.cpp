#include "model_metadata.h"

#include <cmath>
#include <nlohmann/json.hpp>
#include <set>
#include <sstream>

#include "error.h"
#include "grasp_taxonomy.h"
#include "model_json.h"

namespace grasp {
namespace {

using nlohmann::json;

std::array<double, 3> triple(const json& value, const std::string& what) {
  if (!value.is_array() || value.size() != 3) {
    throw Error(ErrorCode::kInvalidInput, what + " must be a list of 3 numbers");
  }
  return {value[0].get<double>(), value[1].get<double>(), value[2].get<double>()};
}

Preprocessing read_input(const json& input) {
  Preprocessing p;
  p.width = input.at("width").get<int>();
  p.height = input.at("height").get<int>();
  if (p.width <= 0 || p.height <= 0 || p.width > 4096 || p.height > 4096) {
    throw Error(ErrorCode::kInvalidInput, "input width and height must be 1..4096");
  }
  const std::string order = input.value("channel_order", "RGB");
  if (order != "RGB" && order != "BGR") {
    throw Error(ErrorCode::kInvalidInput, "channel_order must be \"RGB\" or \"BGR\"");
  }
  p.rgb = order == "RGB";
  if (input.contains("mean")) p.mean = triple(input["mean"], "mean");
  if (input.contains("std")) p.std = triple(input["std"], "std");
  for (double s : p.std) {
    if (!(s > 0.0)) throw Error(ErrorCode::kInvalidInput, "std entries must be positive");
  }
  p.center_crop = input.value("center_crop", 1.0);
  if (!(p.center_crop > 0.0 && p.center_crop <= 1.0)) {
    throw Error(ErrorCode::kInvalidInput, "center_crop must be in (0, 1]");
  }
  const std::string resize = input.value("resize", "stretch");
  if (resize != "stretch" && resize != "letterbox") {
    throw Error(ErrorCode::kInvalidInput, "resize must be \"stretch\" or \"letterbox\"");
  }
  p.letterbox = resize == "letterbox";
  return p;
}

Probabilities read_prior(const json& meta, const std::vector<std::string>& labels) {
  const Probabilities uniform(labels.size(), 1.0 / static_cast<double>(labels.size()));
  if (!meta.contains("prior") || meta["prior"] == "uniform") return uniform;
  const json& prior = meta["prior"];
  if (!prior.is_object()) {
    throw Error(ErrorCode::kInvalidInput, "prior must be \"uniform\" or a map from label to p");
  }
  Probabilities values;
  for (const auto& label : labels) {
    if (!prior.contains(label)) throw Error(ErrorCode::kInvalidInput, "prior lacks " + label);
    const double p = prior[label].get<double>();
    if (!(p > 0.0) || !std::isfinite(p)) {
      throw Error(ErrorCode::kInvalidInput, "prior of " + label + " must be above zero");
    }
    values.push_back(p);
  }
  return *normalized(values);
}

}  // namespace

ModelMetadata read_model_metadata(const std::string& directory) {
  return read_model_json(directory, [&directory](const json& meta) {
    ModelMetadata m;
    m.directory = directory;
    m.name = meta.at("name").get<std::string>();
    m.kind = meta.value("kind", "image_cnn");
    m.version = meta.value("version", "1");
    m.description = meta.value("description", "");
    m.licence = meta.value("licence", "");
    m.network = meta.value("network", "");
    m.config = meta.value("config", "");
    std::set<std::string> seen;
    for (const auto& label : meta.at("labels")) {
      const GraspType* type = find_grasp_type(label.get<std::string>());
      if (type == nullptr) {
        throw Error(ErrorCode::kInvalidInput,
                    "label '" + label.get<std::string>() + "' is not a grasp type");
      }
      if (!seen.insert(std::string(type->id)).second) {
        throw Error(ErrorCode::kInvalidInput, "label " + std::string(type->id) + " repeats");
      }
      m.labels.emplace_back(type->id);
    }
    if (m.labels.size() < 2) throw Error(ErrorCode::kInvalidInput, "a model needs 2+ labels");
    m.prior = read_prior(meta, m.labels);
    const std::string output = meta.value("output", "logits");
    if (output != "logits" && output != "probabilities") {
      throw Error(ErrorCode::kInvalidInput, "output must be \"logits\" or \"probabilities\"");
    }
    m.outputs_logits = output == "logits";
    m.output_name = meta.value("output_name", "");
    m.features_output = meta.value("features_output", "");
    if (meta.contains("input")) m.input = read_input(meta["input"]);
    return m;
  });
}

}  // namespace grasp
