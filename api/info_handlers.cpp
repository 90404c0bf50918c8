#include "error.h"
#include "handlers.h"
#include "http_util.h"

namespace grasp::api {

void get_health(Context& context, const httplib::Request&, httplib::Response& response) {
  const auto [state, detail] = context.readiness();
  const char* status = state == Readiness::kReady     ? "ok"
                       : state == Readiness::kLoading ? "loading"
                                                      : "failed";
  Json body = {{"status", status}, {"detail", detail}};
  if (auto model = context.serving.current()) body["model"] = model->info().name;
  if (state != Readiness::kReady) {
    // Not ready is a failure of the request too: it carries the one error shape as well.
    body["error"] = {
        {"code", error_code_name(ErrorCode::kUnavailable)},
        {"message", state == Readiness::kLoading ? "the model is still loading" : detail},
        {"status", 503}};
    response.set_header("Retry-After", "1");
  }
  send_json(response, state == Readiness::kReady ? 200 : 503, body);
}

void get_grasp_types(Context&, const httplib::Request&, httplib::Response& response) {
  send_json(response, 200, encode_grasp_types());
}

void get_models(Context& context, const httplib::Request&, httplib::Response& response) {
  Json models = Json::array();
  auto model = context.serving.current();
  if (model) models.push_back(encode_model(*model));
  send_json(response, 200,
            {{"active", model ? Json(model->info().name) : Json(nullptr)}, {"models", models}});
}

}  // namespace grasp::api
