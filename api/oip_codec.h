#pragma once

#include <cstddef>
#include <optional>
#include <string>
#include <string_view>
#include <vector>

#include "json_codec.h"
#include "recognition_service.h"

namespace grasp::api {

// The Open Inference Protocol v2 (KServe / Triton REST) for the grasp recognizer: the inputs
// IMAGE (BYTES, one encoded image per element) and OBJECT (BYTES, one name, or one per image),
// the outputs FUSED, CLASSIFIER and AFFORDANCE (FP32 [batch, labels] in the model's label order).

inline constexpr const char* kOipImage = "IMAGE";
inline constexpr const char* kOipObject = "OBJECT";
inline constexpr const char* kOipOutputs[] = {"FUSED", "CLASSIFIER", "AFFORDANCE"};

struct OipRequestedOutput {
  std::string name;
  std::size_t classification = 0;  // 0: the tensor itself; k: the top k as "p:index:label"
  bool binary = false;             // returned as binary tensor data after the JSON
};

struct OipInferRequest {
  std::string id;
  std::vector<std::string> images;          // encoded bytes, one per batch element
  std::vector<std::string> objects;         // empty, one for every image, or one per image
  std::vector<OipRequestedOutput> outputs;  // every output, as JSON, when the request names none
};

// Decodes an inference request body. `header_length` is Inference-Header-Content-Length: the JSON
// is the body's first header_length bytes and the binary tensors follow in input order; without
// it the whole body is JSON. invalid_input naming the problem.
OipInferRequest decode_oip_infer(std::string_view body, std::optional<std::size_t> header_length,
                                 std::size_t max_batch);

struct OipBody {
  std::string bytes;
  std::optional<std::size_t> header_length;  // set when binary tensors follow the JSON
};

// The inference response for one recognition per image, in order.
OipBody encode_oip_infer(const ModelInfo& model, const OipInferRequest& request,
                         const std::vector<Recognition>& results);

// GET /v2/models/{name}: inputs, outputs and, in parameters.labels, the label order.
Json encode_oip_model_metadata(const ModelInfo& model);

// Elements of a BYTES tensor in the binary form: each a 4-byte little-endian length, then bytes.
std::string encode_oip_bytes(const std::vector<std::string>& elements);
// Reads at most `most` + 1 elements: one past the shape's count is enough to refuse the tensor,
// and 32 MiB of empty elements would otherwise be 8 million strings.
std::vector<std::string> decode_oip_bytes(std::string_view data,
                                          std::size_t most = static_cast<std::size_t>(-1) - 1);

}  // namespace grasp::api
