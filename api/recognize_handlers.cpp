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

}  // namespace grasp::api
