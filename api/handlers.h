#pragma once

#include <httplib.h>

#include <functional>
#include <string>
#include <utility>

#include "affordance_service.h"
#include "annotation_service.h"
#include "http_server.h"
#include "label_studio_service.h"
#include "metrics.h"
#include "prior_service.h"
#include "recognition_service.h"
#include "training_service.h"
#include "video_recognition.h"

namespace grasp::api {

// What every handler may use: the services, and what the server itself knows. Handlers decode
// the request, call a service, encode the result; they never catch: errors propagate to the one
// exception handler in http_server.cpp.
struct Context : Services {
  const ServerOptions& options;
  std::function<std::pair<Readiness, std::string>()> readiness;
  Metrics& metrics;
  std::function<Metrics::Gauges()> gauges;  // read at scrape time
};

using Handler = void (*)(Context&, const httplib::Request&, httplib::Response&);

// Whether the request this thread answers is abandoned (its client went away, or a drain passed
// its deadline), as a check that any thread may call while the request is in progress; empty
// outside a request. For handlers whose work is long: a video stops at its next frame.
std::function<bool()> abandonment_check();

void get_health(Context&, const httplib::Request&, httplib::Response&);
void get_grasp_types(Context&, const httplib::Request&, httplib::Response&);
void get_models(Context&, const httplib::Request&, httplib::Response&);
void post_recognize(Context&, const httplib::Request&, httplib::Response&);
void post_recognize_video(Context&, const httplib::Request&, httplib::Response&);
void post_annotation_video(Context&, const httplib::Request&, httplib::Response&);
void list_objects(Context&, const httplib::Request&, httplib::Response&);
void get_object(Context&, const httplib::Request&, httplib::Response&);
void put_object(Context&, const httplib::Request&, httplib::Response&);
void delete_object(Context&, const httplib::Request&, httplib::Response&);
void post_observations(Context&, const httplib::Request&, httplib::Response&);
void get_task(Context&, const httplib::Request&, httplib::Response&);
void put_task(Context&, const httplib::Request&, httplib::Response&);
void delete_task(Context&, const httplib::Request&, httplib::Response&);
void post_task_observations(Context&, const httplib::Request&, httplib::Response&);
void post_parse_instruction(Context&, const httplib::Request&, httplib::Response&);
void get_affordance_csv(Context&, const httplib::Request&, httplib::Response&);
void put_affordance_csv(Context&, const httplib::Request&, httplib::Response&);
void post_annotation(Context&, const httplib::Request&, httplib::Response&);
void list_annotations(Context&, const httplib::Request&, httplib::Response&);
void get_annotation(Context&, const httplib::Request&, httplib::Response&);
void delete_annotation(Context&, const httplib::Request&, httplib::Response&);
void post_rebuild(Context&, const httplib::Request&, httplib::Response&);
void get_prior(Context&, const httplib::Request&, httplib::Response&);
void put_prior(Context&, const httplib::Request&, httplib::Response&);
void delete_prior(Context&, const httplib::Request&, httplib::Response&);
void post_train(Context&, const httplib::Request&, httplib::Response&);
void get_train(Context&, const httplib::Request&, httplib::Response&);
void delete_head(Context&, const httplib::Request&, httplib::Response&);
void post_evaluate(Context&, const httplib::Request&, httplib::Response&);
void get_metrics(Context&, const httplib::Request&, httplib::Response&);
void get_openapi(Context&, const httplib::Request&, httplib::Response&);

// The Open Inference Protocol v2 (oip_handlers.cpp).
void oip_server_metadata(Context&, const httplib::Request&, httplib::Response&);
void oip_live(Context&, const httplib::Request&, httplib::Response&);
void oip_ready(Context&, const httplib::Request&, httplib::Response&);
void oip_model_metadata(Context&, const httplib::Request&, httplib::Response&);
void oip_model_ready(Context&, const httplib::Request&, httplib::Response&);
void oip_infer(Context&, const httplib::Request&, httplib::Response&);

// The Label Studio ML backend (label_studio_handlers.cpp).
void ls_health(Context&, const httplib::Request&, httplib::Response&);
void ls_setup(Context&, const httplib::Request&, httplib::Response&);
void ls_predict(Context&, const httplib::Request&, httplib::Response&);
void ls_webhook(Context&, const httplib::Request&, httplib::Response&);
void ls_train(Context&, const httplib::Request&, httplib::Response&);

}  // namespace grasp::api
