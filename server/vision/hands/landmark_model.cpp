#include "landmark_model.h"

#include <algorithm>
#include <opencv2/dnn.hpp>

#include "error.h"
#include "opencv_errors.h"
#include "palm_detector.h"

namespace grasp {
namespace {

// OpenCV orders unnamed outputs differently from the ONNX file, so name them.
const std::vector<std::string> kOutputs = {"landmarks", "hand_flag", "handedness",
                                           "world_landmarks"};
// The global average pooling before the model's heads, as tools/tflite2onnx.py names the node
// (after the TFLite tensor) and OpenCV then names its layer. Reading it costs no extra run.
const std::string kEmbeddingLayer = "onnx_node!model_1/model/global_average_pooling2d/Mean";
// The residual blocks' sums are Add nodes, which OpenCV names "onnx_node!<tensor>" after the
// TFLite tensor (".../add_8/add" in the full model, ".../add_9/add" in the lite).
const std::string kBlockSuffix = "/add";

// The last residual block's sum before `embedding` in the network's (topological) layer order:
// the map the pooled features are expanded from. Empty when there is none.
std::string last_block_before(const cv::dnn::Net& net, const std::string& embedding) {
  std::string block;
  for (const std::string& name : net.getLayerNames()) {
    if (name == embedding) return block;
    if (name.size() > kBlockSuffix.size() &&
        name.compare(name.size() - kBlockSuffix.size(), kBlockSuffix.size(), kBlockSuffix) == 0) {
      block = name;
    }
  }
  return {};
}

// The mean of channel `c` of `map` (1xCxHxW) over rows [top, bottom) and columns [left, right).
float mean_over(const cv::Mat& map, int c, int top, int bottom, int left, int right) {
  const int width = map.size[3];
  const float* plane = map.ptr<float>(0, c);
  double sum = 0.0;
  for (int y = top; y < bottom; ++y) {
    for (int x = left; x < right; ++x) sum += plane[y * width + x];
  }
  return static_cast<float>(sum / ((bottom - top) * (right - left)));
}

}  // namespace

std::vector<float> pool_whole_and_quadrants(const cv::Mat& map) {
  if (map.dims != 4 || map.size[0] != 1 || map.size[2] < 2 || map.size[3] < 2 ||
      map.type() != CV_32F) {
    throw Error(ErrorCode::kInternal, "pooling by quadrants takes a 1xCxHxW float map, H, W >= 2");
  }
  const int channels = map.size[1];
  const int height = map.size[2];
  const int width = map.size[3];
  const int middle_y = height / 2;
  const int middle_x = width / 2;
  const int areas[5][4] = {{0, height, 0, width},
                           {0, middle_y, 0, middle_x},
                           {0, middle_y, middle_x, width},
                           {middle_y, height, 0, middle_x},
                           {middle_y, height, middle_x, width}};
  std::vector<float> out;
  out.reserve(static_cast<std::size_t>(5 * channels));
  for (const auto& a : areas) {
    for (int c = 0; c < channels; ++c) out.push_back(mean_over(map, c, a[0], a[1], a[2], a[3]));
  }
  return out;
}

LandmarkModel::LandmarkModel(const std::string& path, std::size_t instances)
    : nets_(std::max<std::size_t>(1, instances), [&path] { return read_onnx_network(path); }),
      outputs_(kOutputs) {
  bool has_embedding = false;
  std::string block;
  nets_.for_each([&has_embedding, &block](cv::dnn::Net& net) {
    has_embedding = net.getLayerId(kEmbeddingLayer) >= 0;
    if (has_embedding) block = last_block_before(net, kEmbeddingLayer);
  });
  if (has_embedding) outputs_.push_back(kEmbeddingLayer);
  if (!block.empty()) outputs_.push_back(block);
  // Fail at start-up, not on the first request, when the file is some other network.
  try {
    embedding_size_ = forward(cv::Mat(std::vector<int>{1, 3, kInputSize, kInputSize}, CV_32F, 0.5f))
                          .embedding.size();
  } catch (const Error& e) {
    throw Error(ErrorCode::kInvalidInput,
                path + " is not a 224x224 hand landmark model: " + e.what());
  }
  // The other copies run once too, so the first requests do not allocate their buffers.
  nets_.for_each([this](cv::dnn::Net& net) {
    std::vector<cv::Mat> outs;
    net.setInput(cv::Mat(std::vector<int>{1, 3, kInputSize, kInputSize}, CV_32F, 0.5f));
    net.forward(outs, outputs_);
  });
}

CropLandmarks LandmarkModel::run(const cv::Mat& crop) const {
  if (crop.cols != kInputSize || crop.rows != kInputSize || crop.type() != CV_8UC3) {
    throw Error(ErrorCode::kInternal, "the landmark model takes a 224x224 BGR crop");
  }
  return forward(to_rgb_unit_blob(crop));
}

CropLandmarks LandmarkModel::forward(const cv::Mat& blob) const {
  if (blob.dims != 4 || blob.size[1] != 3 || blob.size[2] != kInputSize ||
      blob.size[3] != kInputSize || blob.type() != CV_32F) {
    throw Error(ErrorCode::kInternal, "the landmark model takes a 1x3x224x224 float blob");
  }
  std::vector<cv::Mat> outs;
  {
    auto lease = nets_.borrow();
    try {
      lease.net().setInput(blob);
      lease.net().forward(outs, outputs_);
    } catch (const cv::Exception& e) {
      throw opencv_failure("the landmark model", e);
    }
  }
  if (outs.size() != outputs_.size() || outs[0].total() != 3 * kLandmarks || outs[1].total() != 1 ||
      outs[2].total() != 1 || outs[3].total() != 3 * kLandmarks) {
    throw Error(ErrorCode::kInternal,
                "expected landmarks 1x63, hand_flag 1x1, handedness 1x1, world_landmarks 1x63");
  }
  CropLandmarks result;
  const float* screen = outs[0].ptr<float>();
  const float* world = outs[3].ptr<float>();
  for (int i = 0; i < kLandmarks; ++i) {
    result.points.emplace_back(screen[3 * i], screen[3 * i + 1], screen[3 * i + 2]);
    result.world.push_back({world[3 * i], world[3 * i + 1], world[3 * i + 2]});
  }
  result.presence = outs[1].ptr<float>()[0];
  result.right_score = outs[2].ptr<float>()[0];
  if (outs.size() > kOutputs.size()) {
    const cv::Mat& pooled = outs[kOutputs.size()];
    const float* values = pooled.ptr<float>();
    result.embedding.assign(values, values + pooled.total());
  }
  if (outs.size() > kOutputs.size() + 1) {
    const std::vector<float> block = pool_whole_and_quadrants(outs[kOutputs.size() + 1]);
    result.embedding.insert(result.embedding.end(), block.begin(), block.end());
  }
  return result;
}

}  // namespace grasp
