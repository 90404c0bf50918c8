#include "dnn_image_classifier.h"

#include <algorithm>
#include <cmath>

#include "error.h"
#include "image_decoder.h"
#include "opencv_errors.h"
#include "stopwatch.h"

namespace grasp {
namespace {

cv::dnn::Net read_network(const ModelMetadata& m) {
  const std::string network = m.directory + "/" + m.network;
  const std::string config = m.config.empty() ? "" : m.directory + "/" + m.config;
  try {
    cv::dnn::Net net = cv::dnn::readNet(network, config);
    if (net.empty()) throw Error(ErrorCode::kInvalidInput, "OpenCV read an empty network");
    net.setPreferableBackend(cv::dnn::DNN_BACKEND_OPENCV);
    net.setPreferableTarget(cv::dnn::DNN_TARGET_CPU);
    return net;
  } catch (const cv::Exception& e) {
    throw Error(ErrorCode::kInvalidInput, "cannot load " + network + ": " + e.what());
  }
}

ModelInfo describe(const ModelMetadata& m) {
  ModelInfo info;
  info.name = m.name;
  info.kind = "image_cnn";
  info.version = m.version;
  info.description = m.description;
  info.licence = m.licence;
  info.labels = m.labels;
  info.prior = m.prior;
  info.details = {
      {"directory", m.directory},
      {"network", m.network},
      {"input", std::to_string(m.input.width) + "x" + std::to_string(m.input.height) +
                    (m.input.rgb ? " RGB" : " BGR")},
      {"output", m.outputs_logits ? "logits" : "probabilities"},
      {"features", m.features_output.empty() ? "none" : m.features_output},
  };
  return info;
}

}  // namespace

Probabilities to_probabilities(const cv::Mat& output, bool logits) {
  const cv::Mat flat = output.reshape(1, 1);
  Probabilities values(static_cast<std::size_t>(flat.total()));
  for (std::size_t i = 0; i < values.size(); ++i) {
    values[i] = static_cast<double>(flat.at<float>(0, static_cast<int>(i)));
  }
  if (logits) {
    const double top = *std::max_element(values.begin(), values.end());
    for (double& v : values) v = std::exp(v - top);
  } else {
    for (double& v : values) v = std::isfinite(v) ? std::max(0.0, v) : 0.0;
  }
  if (auto p = normalized(values)) return *p;
  throw Error(ErrorCode::kInternal, "the network produced no usable probabilities");
}

DnnImageClassifier::DnnImageClassifier(ModelMetadata metadata, std::size_t instances,
                                       std::size_t max_pixels)
    : metadata_(std::move(metadata)),
      info_(describe(metadata_)),
      max_pixels_(max_pixels),
      nets_(std::max<std::size_t>(1, instances), [this] { return read_network(metadata_); }) {
  // Fail at start-up, not on the first request, when the network and the labels disagree.
  const cv::Mat probe(metadata_.input.height, metadata_.input.width, CV_8UC3, cv::Scalar::all(127));
  output_names_ = {metadata_.output_name};
  if (metadata_.output_name.empty()) {
    auto lease = nets_.borrow();
    std::vector<std::string> outputs;
    for (const auto& name : lease.net().getUnconnectedOutLayersNames()) {
      if (name != metadata_.features_output) outputs.push_back(name);
    }
    if (outputs.size() != 1) {
      throw Error(ErrorCode::kInvalidInput, metadata_.directory +
                                                "/model.json: the network has several outputs; "
                                                "name the probabilities in \"output_name\"");
    }
    output_names_ = {outputs[0]};
  }
  if (!metadata_.features_output.empty()) output_names_.push_back(metadata_.features_output);
  const std::size_t outputs = forward(to_blob(probe, metadata_.input)).probabilities.size();
  if (outputs != metadata_.labels.size()) {
    throw Error(ErrorCode::kInvalidInput, metadata_.directory + ": the network gives " +
                                              std::to_string(outputs) +
                                              " outputs but model.json names " +
                                              std::to_string(metadata_.labels.size()) + " labels");
  }
}

DnnImageClassifier::Forward DnnImageClassifier::forward(const cv::Mat& blob) const {
  auto lease = nets_.borrow();
  try {
    lease.net().setInput(blob);
    std::vector<cv::Mat> outputs;
    lease.net().forward(outputs, output_names_);
    Forward out;
    out.probabilities = to_probabilities(outputs.at(0), metadata_.outputs_logits);
    if (outputs.size() > 1) {
      const cv::Mat flat = outputs[1].reshape(1, 1);
      out.features.assign(flat.begin<float>(), flat.end<float>());
    }
    return out;
  } catch (const cv::Exception& e) {
    throw opencv_failure("the network", e);
  }
}

ClassifierOutput DnnImageClassifier::classify(std::string_view encoded,
                                              const std::optional<Roi>& roi) const {
  return translate_opencv_errors("recognizing the image", [&] { return run(encoded, roi); });
}

std::optional<ImageSize> DnnImageClassifier::declared_size(std::string_view encoded) const {
  const ImageHeader header = read_image_header(encoded);
  return ImageSize{header.width, header.height};
}

std::vector<float> DnnImageClassifier::mirrored_features(std::string_view encoded) const {
  if (metadata_.features_output.empty()) return {};
  return translate_opencv_errors("mirroring the image", [&] {
    cv::Mat image = decode_image(encoded, max_pixels_);
    cv::flip(image, image, 1);
    return forward(to_blob(image, metadata_.input)).features;
  });
}

ClassifierOutput DnnImageClassifier::run(std::string_view encoded,
                                         const std::optional<Roi>& roi) const {
  ClassifierOutput out;
  Stopwatch watch;
  cv::Mat image = decode_image(encoded, max_pixels_, &out.image_note);
  out.timings.emplace_back("decode", watch.lap_ms());
  if (roi) image = image(clamp_roi(*roi, image.size()));
  const cv::Mat blob = to_blob(image, metadata_.input);
  out.timings.emplace_back("preprocess", watch.lap_ms());
  Forward result = forward(blob);
  out.probabilities = std::move(result.probabilities);
  out.features = std::move(result.features);
  out.timings.emplace_back("forward", watch.lap_ms());
  out.network_runs = {{"network", 1}};
  return out;
}

}  // namespace grasp
