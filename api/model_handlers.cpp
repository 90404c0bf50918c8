#include "annotation_evaluation.h"
#include "annotation_filter.h"
#include "error.h"
#include "handlers.h"
#include "http_util.h"

namespace grasp::api {
namespace {

nlohmann::json optional_body(const httplib::Request& request) {
  return request.body.empty() ? nlohmann::json::object() : parse_json_object(request.body);
}

}  // namespace

void get_prior(Context& context, const httplib::Request&, httplib::Response& response) {
  send_json(response, 200, encode_prior(context.priors.get()));
}

void put_prior(Context& context, const httplib::Request& request, httplib::Response& response) {
  const nlohmann::json body = parse_json_object(request.body);
  if (body.contains("from")) {
    if (body["from"] != "annotations") {
      throw Error(ErrorCode::kInvalidInput, "\"from\" can only be \"annotations\"");
    }
    for (const auto& [key, unused] : body.items()) {
      if (key != "from" && key != "filter") {
        throw Error(ErrorCode::kInvalidInput,
                    "a prior from annotations takes \"filter\" besides \"from\", not \"" + key +
                        "\" (send a prior itself without \"from\")");
      }
    }
    send_json(response, 200,
              encode_prior(context.priors.set_from_annotations(
                  filter_from_json(body.value("filter", nlohmann::json::object())))));
    return;
  }
  send_json(response, 200, encode_prior(context.priors.set_explicit(decode_prior(body))));
}

void delete_prior(Context& context, const httplib::Request&, httplib::Response& response) {
  send_json(response, 200, encode_prior(context.priors.reset()));
}

void post_train(Context& context, const httplib::Request& request, httplib::Response& response) {
  const nlohmann::json body = optional_body(request);
  TrainingRequest training;
  training.filter = filter_from_json(body, {"held_out", "seed"});
  if (body.contains("held_out")) {
    if (!body["held_out"].is_number()) {
      throw Error(ErrorCode::kInvalidInput, "held_out must be a number between 0 and 1");
    }
    training.held_out = body["held_out"].get<double>();
  }
  if (!(training.held_out > 0.0 && training.held_out < 1.0)) {
    throw Error(ErrorCode::kInvalidInput, "held_out must be between 0 and 1");
  }
  if (body.contains("seed")) {
    // An integer as JSON writes it: a float such as 1e30 would not convert to one.
    if (!body["seed"].is_number_unsigned()) {
      throw Error(ErrorCode::kInvalidInput, "seed must be a whole number from 0 to 2^64 - 1");
    }
    training.seed = body["seed"].get<std::uint64_t>();
  }
  response.set_header("Location", "/v1/models/train");
  send_json(response, 202, encode_training_status(context.training.start(training)));
}

void get_train(Context& context, const httplib::Request&, httplib::Response& response) {
  send_json(response, 200, encode_training_status(context.training.status()));
}

void delete_head(Context& context, const httplib::Request&, httplib::Response& response) {
  const auto [version, model] = context.training.retire_head();
  send_json(response, 200, {{"retired", version}, {"active", model->info().name}});
}

void post_evaluate(Context& context, const httplib::Request& request, httplib::Response& response) {
  const AnnotationFilter filter = filter_from_json(optional_body(request));
  const std::string format = query_choice(request, "format");
  const EvaluationReport report = evaluate_annotations(
      context.recognition, context.serving.current(), context.annotations.repository(), filter, {});
  if (format == "text") {
    response.status = 200;
    response.set_content(format_report(report) + "\n" + format_confusion(report), "text/plain");
    return;
  }
  send_json(response, 200, encode_evaluation(report));
}

}  // namespace grasp::api
