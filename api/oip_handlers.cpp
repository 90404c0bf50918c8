#include <algorithm>
#include <cstdlib>
#include <memory>

#include "error.h"
#include "handlers.h"
#include "http_util.h"
#include "oip_codec.h"
#include "recognize_request.h"

namespace grasp::api {
namespace {

// The model as the protocol names it: by its base model's name, which training does not change
// (a Triton or KServe client is configured with it), at the version of the head it serves, or
// the base's own version when it serves none.
ModelInfo protocol_info(const ServingModel& model) {
  ModelInfo info = model.info();
  info.name = model.base->info().name;
  info.version = model.head ? std::to_string(model.head->version) : model.base->info().version;
  return info;
}

// The serving model when the route names it (by its protocol name, or the name GET /v1/models
// gives) and, on a /versions/{v} route, its version: the server serves one version at a time,
// the one its metadata lists. not_found for another; unavailable while loading.
std::shared_ptr<const ServingModel> model_addressed(const Context& context,
                                                    const httplib::Request& request) {
  auto model = context.serving.require();
  const ModelInfo info = protocol_info(*model);
  const std::string name = request.matches[1];
  if (name != info.name && name != model->info().name) {
    throw Error(ErrorCode::kNotFound,
                "no model '" + name + "'; this server serves '" + info.name + "'");
  }
  if (request.matches.size() > 2) {
    const std::string version = request.matches[2];
    if (version != info.version) {
      throw Error(ErrorCode::kNotFound, "model '" + info.name + "' has no version " + version +
                                            "; it serves version " + info.version);
    }
  }
  return model;
}

bool ready(const Context& context) {
  return context.readiness().first == Readiness::kReady && context.serving.current();
}

// The protocol answers health with the status alone: 200 for true, a 4xx for false.
void send_flag(httplib::Response& response, const char* key, bool value) {
  send_json(response, value ? 200 : 400, {{key, value}});
}

std::optional<std::size_t> header_length(const httplib::Request& request) {
  if (!request.has_header("Inference-Header-Content-Length")) return std::nullopt;
  // Sent twice, which of the two lengths was meant cannot be told.
  if (request.get_header_value_count("Inference-Header-Content-Length") > 1) {
    throw Error(ErrorCode::kInvalidInput,
                "Inference-Header-Content-Length is sent more than once; send it once");
  }
  const std::string text = request.get_header_value("Inference-Header-Content-Length");
  const auto count = text.size() <= 18 ? digits_value(text) : std::nullopt;
  if (!count) {
    throw Error(ErrorCode::kInvalidInput,
                "Inference-Header-Content-Length must be a byte count, not '" + text + "'");
  }
  return static_cast<std::size_t>(*count);
}

}  // namespace

void oip_server_metadata(Context&, const httplib::Request&, httplib::Response& response) {
  send_json(response, 200,
            {{"name", "grasp-server"},
             {"version", GRASP_SERVER_VERSION},
             {"extensions", {"binary_tensor_data", "classification"}}});
}

void oip_live(Context&, const httplib::Request&, httplib::Response& response) {
  send_flag(response, "live", true);
}

void oip_ready(Context& context, const httplib::Request&, httplib::Response& response) {
  send_flag(response, "ready", ready(context));
}

void oip_model_metadata(Context& context, const httplib::Request& request,
                        httplib::Response& response) {
  send_json(response, 200,
            encode_oip_model_metadata(protocol_info(*model_addressed(context, request))));
}

void oip_model_ready(Context& context, const httplib::Request& request,
                     httplib::Response& response) {
  // While loading there is no model to name: the answer is not ready, whatever the name.
  if (context.serving.current()) model_addressed(context, request);
  send_flag(response, "ready", ready(context));
}

void oip_infer(Context& context, const httplib::Request& request, httplib::Response& response) {
  const auto model = model_addressed(context, request);
  const OipInferRequest decoded = decode_oip_infer(request.body, header_length(request), kMaxBatch);
  std::vector<RecognitionRequest> requests(decoded.images.size());
  for (std::size_t i = 0; i < decoded.images.size(); ++i) {
    requests[i].image = decoded.images[i];
    if (!decoded.objects.empty()) {
      requests[i].object = decoded.objects.size() == 1 ? decoded.objects[0] : decoded.objects[i];
    }
  }
  // The snapshot addressed answers, whatever is swapped in meanwhile.
  const std::vector<Recognition> results = context.recognition.recognize_all(model, requests);
  for (const Recognition& recognition : results) {
    for (const auto& [stage, ms] : recognition.timings)
      context.metrics.record_stage(stage, ms / 1e3);
  }
  const OipBody body = encode_oip_infer(protocol_info(*model), decoded, results);
  response.status = 200;
  if (body.header_length) {
    response.set_header("Inference-Header-Content-Length", std::to_string(*body.header_length));
    response.set_content(body.bytes, "application/octet-stream");
  } else {
    response.set_content(body.bytes, "application/json");
  }
}

}  // namespace grasp::api
