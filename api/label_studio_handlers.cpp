// Label Studio's ML backend protocol under /ls: decode its JSON, call
// LabelStudioService, encode its answer. Where the grasp goes comes from the
// project's label config (label_config.h).
#include "handlers.h"
#include "http_util.h"
#include "label_studio_codec.h"

namespace grasp::api {

void ls_health(Context& context, const httplib::Request&, httplib::Response& response) {
  const bool ready = context.readiness().first == Readiness::kReady && context.serving.current();
  if (!ready) response.set_header("Retry-After", "1");  // as every 503 says when to come back
  send_json(response, ready ? 200 : 503,
            {{"status", ready ? "UP" : "LOADING"}, {"model_class", "grasp-server"}});
}

void ls_setup(Context& context, const httplib::Request& request, httplib::Response& response) {
  const LabelConfig config = decode_ls_config(parse_json_object(request.body));
  send_json(response, 200, encode_ls_setup(context.label_studio.setup(config)));
}

void ls_predict(Context& context, const httplib::Request& request, httplib::Response& response) {
  const LabelStudioPredict predict =
      decode_ls_predict(parse_json_object(request.body), context.options.label_studio.object_field);
  const PredictionBatch batch =
      context.label_studio.predict(predict.config, predict.tasks, abandonment_check());
  send_json(response, 200, encode_ls_predictions(predict.config, batch));
}

void ls_webhook(Context& context, const httplib::Request& request, httplib::Response& response) {
  const Json body = parse_json_object(request.body);
  const LabelStudioEvent event = decode_ls_webhook(body, context.options.label_studio.object_field);
  const EventOutcome outcome = context.label_studio.handle(event, abandonment_check());
  // A training started is a job created, as label-studio-ml-backend answers it.
  send_json(response, event.kind == LabelStudioEvent::Kind::kTrain ? 201 : 200,
            encode_ls_event(body.value("action", ""), event, outcome));
}

void ls_train(Context& context, const httplib::Request& request, httplib::Response& response) {
  parse_json_object(request.body.empty() ? "{}" : request.body);
  send_json(response, 201, encode_ls_training(context.label_studio.train()));
}

}  // namespace grasp::api
