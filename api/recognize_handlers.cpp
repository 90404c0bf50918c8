#include "error.h"
#include "handlers.h"
#include "http_util.h"
#include "recognize_request.h"

namespace grasp::api {

void post_recognize(Context& context, const httplib::Request& request,
                    httplib::Response& response) {
  const DecodedRecognize decoded = decode_recognize(request);
  Json results = Json::array();
  for (const Recognition& recognition : context.recognition.recognize_all(decoded.requests)) {
    for (const auto& [stage, ms] : recognition.timings)
      context.metrics.record_stage(stage, ms / 1e3);
    results.push_back(encode_recognition(recognition));
  }
  send_json(response, 200, decoded.batch ? Json{{"results", results}} : results.at(0));
}

void post_parse_instruction(Context& context, const httplib::Request& request,
                            httplib::Response& response) {
  const nlohmann::json body = parse_json_object(request.body);
  for (const auto& [key, unused] : body.items()) {
    if (key != "instruction")
      throw Error(ErrorCode::kInvalidInput, "unknown field \"" + key + "\" (known: instruction)");
  }
  if (!body.contains("instruction") || !body["instruction"].is_string()) {
    throw Error(ErrorCode::kInvalidInput, "send {\"instruction\": \"English text\"}");
  }
  const std::string instruction = body["instruction"].get<std::string>();
  if (instruction.find_first_not_of(" \t\r\n") == std::string::npos) {
    throw Error(ErrorCode::kInvalidInput, "instruction is empty");
  }
  send_json(response, 200, encode_instruction(context.recognition.parse(instruction)));
}

}  // namespace grasp::api
