#include "openapi.h"

#include <algorithm>
#include <map>
#include <stdexcept>
#include <string>
#include <vector>

#include "handlers.h"
#include "http_util.h"

namespace grasp::api {
namespace {

// What an operation takes in its body.
enum class Body {
  kNone,
  kJson,
  kOptionalJson,
  kRecognize,
  kAnnotate,
  kCsv,
  kOipInfer,
  kVideo,
  kVideoLabel
};

// One operation of the document. `json_in` and `json_out` name schemas under components;
// `errors` and `query` are comma-separated lists; `others` lists further non-error answers as
// "status:Schema" ("304:" for one without a body). Who may call it (the security, and 401) and,
// where the server checks it, the query come from the route table, so the two cannot disagree;
// `query` names the query fields of a handler that checks its own (a form's, a protocol's).
struct Operation {
  const char* id;  // operationId
  const char* method;
  const char* path;
  const char* tag;
  const char* summary;
  Body body;
  const char* json_in;   // schema of a JSON body, when there is one
  const char* ok;        // the success status
  const char* json_out;  // schema of the success body; "csv" for text/csv, "" for none
  const char* errors;    // error statuses, in the error shape of the path
  const char* query;     // query parameters
  const char* others = "";
};

constexpr const char* kOip = "open inference protocol";
constexpr const char* kLs = "label studio";

const Operation kOperations[] = {
    {"getHealth", "GET", "/health", "operations", "503 until the model is loaded, then 200",
     Body::kNone, "", "200", "Health", "", "", "503:HealthOrError"},
    {"getMetrics", "GET", "/metrics", "operations", "Prometheus metrics (text exposition format)",
     Body::kNone, "", "200", "text", "", ""},
    {"getOpenapi", "GET", "/openapi.json", "operations", "This document", Body::kNone, "", "200",
     "Object", "", ""},
    {"listGraspTypes", "GET", "/v1/grasp-types", "taxonomy",
     "The 33 grasp types of the Feix taxonomy", Body::kNone, "", "200", "GraspTypes", "", ""},
    {"listModels", "GET", "/v1/models", "models", "The loaded model", Body::kNone, "", "200",
     "Models", "", ""},
    {"recognize", "POST", "/v1/recognize", "recognition",
     "p(g|i,o): the image classified, the object's affordance fused in (several images: "
     "{\"results\": [...]})",
     Body::kRecognize, "", "200", "RecognitionAnswer", "400,413,415,503",
     "object,task,instruction,roi,affordance,smoothing"},
    {"recognizeVideo", "POST", "/v1/recognize/video", "recognition",
     "A demonstration on video: each sampled frame (hand tracked from the previous one) and "
     "the grasp segments; with Accept: application/x-ndjson, a line per frame as it is done",
     Body::kVideo, "", "200", "VideoAnswer", "400,413,415,503",
     "object,objects,roi,affordance,smoothing,fps,frames_fps,switch_cost", "200:ndjson"},
    {"listObjects", "GET", "/v1/objects", "affordances",
     "Every object with its affordance (with the table's ETag; 304 for a matching "
     "If-None-Match)",
     Body::kNone, "", "200", "ObjectList", "", "", "304:"},
    {"getObject", "GET", "/v1/objects/{name}", "affordances",
     "One object (with an ETag; 304 for a matching If-None-Match)", Body::kNone, "", "200",
     "AffordanceObject", "400,404", "", "304:"},
    {"putObject", "PUT", "/v1/objects/{name}", "affordances",
     "Edit an object (200) or create it (201); If-Match honoured; a \"name\" renames it",
     Body::kJson, "ObjectEdit", "200", "AffordanceObject", "400,404,409,412,415", "",
     "201:AffordanceObject"},
    {"deleteObject", "DELETE", "/v1/objects/{name}", "affordances", "Delete an object", Body::kNone,
     "", "204", "", "400,404,409,412", ""},
    {"addObservations", "POST", "/v1/objects/{name}/observations", "affordances",
     "Add observed grasps to an object's counts (201 when that creates the object)", Body::kJson,
     "Observations", "200", "AffordanceObject", "400,409,412,415", "", "201:AffordanceObject"},
    {"getTask", "GET", "/v1/objects/{name}/tasks/{task}", "affordances",
     "One task of an object, p(g|o,t) (with an ETag; 304 for a matching If-None-Match)",
     Body::kNone, "", "200", "TaskAffordance", "400,404", "", "304:"},
    {"putTask", "PUT", "/v1/objects/{name}/tasks/{task}", "affordances",
     "Create or replace a task's counts or explicit distribution (If-Match, If-None-Match: *)",
     Body::kJson, "TaskEdit", "200", "TaskAffordance", "400,404,409,412,415", "",
     "201:TaskAffordance"},
    {"deleteTask", "DELETE", "/v1/objects/{name}/tasks/{task}", "affordances",
     "Delete a task of an object (If-Match)", Body::kNone, "", "204", "", "400,404,409,412", ""},
    {"addTaskObservations", "POST", "/v1/objects/{name}/tasks/{task}/observations", "affordances",
     "Add observations of grasps for the task (the task is created if new)", Body::kJson,
     "Observations", "200", "TaskAffordance", "400,404,409,412,415", "", "201:TaskAffordance"},
    {"parseInstruction", "POST", "/v1/instructions/parse", "recognition",
     "The object and the task an English instruction names, with the words and rules behind "
     "each choice",
     Body::kJson, "InstructionRequest", "200", "InstructionParse", "400,415", ""},
    {"exportAffordances", "GET", "/v1/affordances.csv", "affordances",
     "Export in the reference CSV layout, or with layout=tasks a column per task too (with the "
     "table's ETag; 304 for a matching If-None-Match)",
     Body::kNone, "", "200", "csv", "400", "", "304:"},
    {"importAffordances", "PUT", "/v1/affordances.csv", "affordances",
     "Import the reference CSV layout or the task layout (If-Match on the table's ETag)",
     Body::kCsv, "", "200", "CsvImport", "400,404,409,412,413,415", ""},
    {"rebuildObject", "POST", "/v1/objects/{name}/rebuild", "annotations",
     "Replace an object's counts by its annotations' histogram (If-Match)", Body::kOptionalJson,
     "RebuildFilter", "200", "AffordanceObject", "400,404,409,412", ""},
    {"addAnnotation", "POST", "/v1/annotations", "annotations",
     "Label an image with the grasp seen: multipart, JSON (base64 image) or the image itself "
     "with the fields in the query",
     Body::kAnnotate, "", "201", "AnnotationCreated", "400,413,415,503",
     "object,task,grasp,subject,source,purpose,replace"},
    {"labelVideoSegment", "POST", "/v1/annotations/video", "annotations",
     "Label a segment of a video: each frame sampled from \"from\" to \"to\" seconds becomes "
     "an annotation (source \"<source>#<frame index>\"; sent again, it relabels them)",
     Body::kVideoLabel, "", "201", "SegmentLabelled", "400,413,415,503",
     "object,objects,roi,affordance,smoothing,fps,frames_fps,switch_cost,grasp,from,to,subject,"
     "source,purpose"},
    {"listAnnotations", "GET", "/v1/annotations", "annotations", "Annotations, newest first",
     Body::kNone, "", "200", "AnnotationList", "400", ""},
    {"getAnnotation", "GET", "/v1/annotations/{id}", "annotations", "One annotation", Body::kNone,
     "", "200", "Annotation", "404", ""},
    {"deleteAnnotation", "DELETE", "/v1/annotations/{id}", "annotations",
     "Delete an annotation (and its count)", Body::kNone, "", "204", "", "404", ""},
    {"getPrior", "GET", "/v1/models/prior", "models", "p(g) used in the fusion", Body::kNone, "",
     "200", "Prior", "503", ""},
    {"putPrior", "PUT", "/v1/models/prior", "models", "Set p(g) explicitly or from annotations",
     Body::kJson, "PriorEdit", "200", "Prior", "400,415,503", ""},
    {"deletePrior", "DELETE", "/v1/models/prior", "models", "Back to the model's own p(g)",
     Body::kNone, "", "200", "Prior", "503", ""},
    {"startTraining", "POST", "/v1/models/train", "models",
     "Train a learned head on the annotations", Body::kOptionalJson, "TrainingRequest", "202",
     "Training", "400,409,415,503", ""},
    {"getTraining", "GET", "/v1/models/train", "models", "The training job's state", Body::kNone,
     "", "200", "Training", "", ""},
    {"retireHead", "DELETE", "/v1/models/head", "models",
     "Stop serving the learned head: the one before it, or the model as shipped, is served",
     Body::kNone, "", "200", "RetiredHead", "404,409,503", ""},
    {"evaluate", "POST", "/v1/evaluate", "models", "The paper's Table I on the annotations",
     Body::kOptionalJson, "AnnotationFilter", "200", "Evaluation", "400,415,503", "", "200:text"},
    {"oipServerMetadata", "GET", "/v2", kOip, "Server metadata", Body::kNone, "", "200",
     "OipServerMetadata", "", ""},
    {"oipServerMetadataSlash", "GET", "/v2/", kOip, "Server metadata, as at /v2", Body::kNone, "",
     "200", "OipServerMetadata", "", ""},
    {"oipLive", "GET", "/v2/health/live", kOip, "200 while the server runs", Body::kNone, "", "200",
     "OipLive", "", ""},
    {"oipReady", "GET", "/v2/health/ready", kOip,
     "200 {\"ready\": true} once the model is loaded; 400 {\"ready\": false} before", Body::kNone,
     "", "200", "OipReady", "", "", "400:OipReady"},
    {"oipModelMetadata", "GET", "/v2/models/{name}", kOip,
     "Model metadata: inputs, outputs and the label order", Body::kNone, "", "200",
     "OipModelMetadata", "404,503", ""},
    {"oipModelReady", "GET", "/v2/models/{name}/ready", kOip,
     "200 {\"ready\": true} when the model is ready; 400 {\"ready\": false} while it loads",
     Body::kNone, "", "200", "OipReady", "404", "", "400:OipReady"},
    {"oipInfer", "POST", "/v2/models/{name}/infer", kOip,
     "Inference: IMAGE and OBJECT BYTES in, FUSED, CLASSIFIER and AFFORDANCE FP32 out",
     Body::kOipInfer, "OipInferenceRequest", "200", "OipInferenceResponse", "400,404,413,415,503",
     ""},
    {"oipModelVersionMetadata", "GET", "/v2/models/{name}/versions/{version}", kOip,
     "Model metadata of the one version served (the metadata's versions)", Body::kNone, "", "200",
     "OipModelMetadata", "404,503", ""},
    {"oipModelVersionReady", "GET", "/v2/models/{name}/versions/{version}/ready", kOip,
     "Readiness of the version served", Body::kNone, "", "200", "OipReady", "404", "",
     "400:OipReady"},
    {"oipModelVersionInfer", "POST", "/v2/models/{name}/versions/{version}/infer", kOip,
     "Inference by the version served", Body::kOipInfer, "OipInferenceRequest", "200",
     "OipInferenceResponse", "400,404,413,415,503", ""},
    {"lsHealth", "GET", "/ls/health", kLs,
     "Label Studio ML backend: health ({\"status\": \"LOADING\"} and 503 until the model is "
     "loaded)",
     Body::kNone, "", "200", "LsHealth", "", "", "503:LsHealth"},
    {"lsRoot", "GET", "/ls/", kLs, "Label Studio ML backend: health, where the SDK answers it",
     Body::kNone, "", "200", "LsHealth", "", "", "503:LsHealth"},
    {"lsSetup", "POST", "/ls/setup", kLs,
     "Label Studio ML backend: model_version, and the config's choices no grasp type matches",
     Body::kJson, "Object", "200", "LsSetup", "400,415,503", ""},
    {"lsPredict", "POST", "/ls/predict", kLs,
     "Label Studio ML backend: per task, in order, the best grasp the config offers (an empty "
     "result when its image cannot be had)",
     Body::kJson, "Object", "200", "LsPredictions", "400,413,415,503", ""},
    {"lsWebhook", "POST", "/ls/webhook", kLs,
     "Label Studio webhook: ANNOTATION(S)_CREATED / UPDATED / DELETED become annotations; "
     "START_TRAINING trains (201)",
     Body::kJson, "Object", "200", "LsEvent", "400,409,415,503", "", "201:LsTraining"},
    {"lsTrain", "POST", "/ls/train", kLs,
     "Label Studio ML backend train hook: starts the server's training (POST /v1/models/train)",
     Body::kOptionalJson, "Object", "201", "LsTraining", "400,409,415,503", ""},
};

std::vector<std::string> split(const char* list) {
  std::vector<std::string> out;
  for (std::string_view item : split_names(list)) out.emplace_back(item);
  return out;
}

Json ref(const std::string& schema) { return {{"$ref", "#/components/schemas/" + schema}}; }

Json json_content(const std::string& schema) {
  return {{"application/json", {{"schema", ref(schema)}}}};
}

bool is_oip(const Operation& op) { return std::string(op.path).rfind("/v2", 0) == 0; }

Json purpose_schema() {
  return {{"type", "string"},
          {"enum", {"affordance", "training", "evaluation"}},
          {"description",
           "affordance (the default): one observation of the grasp on the object, and a "
           "training example; training: a training example only; evaluation: held out, "
           "changes nothing and is never trained on"}};
}

Json multipart_form(bool annotation) {
  const Json binary = {{"type", "string"}, {"format", "binary"}};
  Json properties = {{"image", binary}, {"object", {{"type", "string"}}}};
  if (!annotation) {
    properties["task"] = {{"type", "string"}};
    properties["instruction"] = {{"type", "string"}};
  }
  if (annotation) {
    properties["grasp"] = {{"type", "string"}};
    properties["subject"] = {{"type", "string"}};
    properties["source"] = {{"type", "string"}};
    properties["purpose"] = purpose_schema();
    properties["task"] = {{"type", "string"}};
    properties["replace"] = {{"type", "string"},
                             {"enum", {"true", "false"}},
                             {"description",
                              "true: replace the annotation already stored with this source "
                              "(one per image), in one transaction"}};
  } else {
    properties["roi"] = {{"type", "string"}, {"description", "x,y,w,h in pixels"}};
    properties["affordance"] = {{"type", "string"}, {"enum", {"varied", "uniform"}}};
    properties["smoothing"] = {{"type", "string"}};
  }
  Json required = annotation ? Json{"image", "grasp"} : Json{"image"};
  return {{"type", "object"},
          {"required", required},
          {"properties", properties},
          {"additionalProperties", false}};
}

Json request_body(const Operation& op) {
  const Json binary = {{"type", "string"}, {"format", "binary"}};
  switch (op.body) {
    case Body::kNone:
      return nullptr;
    case Body::kJson:
    case Body::kOptionalJson:
      return {{"required", op.body == Body::kJson}, {"content", json_content(op.json_in)}};
    case Body::kCsv:
      return {{"required", true}, {"content", {{"text/csv", {{"schema", {{"type", "string"}}}}}}}};
    case Body::kRecognize:
    case Body::kAnnotate: {
      const bool annotation = op.body == Body::kAnnotate;
      return {
          {"required", true},
          {"description",
           annotation ? "the fields in the form, the JSON, or (with a raw image) the query"
                      : "the options in the form, the JSON, or (with a raw image) the query"},
          {"content",
           {{"multipart/form-data", {{"schema", multipart_form(annotation)}}},
            {"application/json", {{"schema", ref(annotation ? "AnnotationJson" : "ImageJson")}}},
            {"image/*", {{"schema", binary}}},
            {"application/octet-stream", {{"schema", binary}}}}}};
    }
    case Body::kVideo:
    case Body::kVideoLabel: {
      Json properties = {
          {"video", {{"type", "string"}, {"format", "binary"}}},
          {"frame",
           {{"type", "array"},
            {"items", {{"type", "string"}, {"format", "binary"}}},
            {"description", "images taken as the frames, in order, instead of a video"}}},
          {"object", {{"type", "string"}}},
          {"objects",
           {{"type", "string"},
            {"description",
             "JSON list of {\"from\": s, \"to\": s, \"object\": name}: the object held over "
             "each time range (the later wins where they overlap; \"object\" elsewhere)"}}},
          {"roi", {{"type", "string"}, {"description", "x,y,w,h: where a lost hand is searched"}}},
          {"affordance", {{"type", "string"}, {"enum", {"varied", "uniform"}}}},
          {"smoothing", {{"type", "string"}}},
          {"fps", {{"type", "string"}, {"description", "frames analysed per second, or \"all\""}}},
          {"frames_fps",
           {{"type", "string"}, {"description", "the rate \"frame\" parts were taken at"}}},
          {"switch_cost",
           {{"type", "string"}, {"description", "nats the temporal model pays per change (4)"}}}};
      if (op.body == Body::kVideoLabel) {
        properties["grasp"] = {{"type", "string"}, {"description", "the segment's grasp type"}};
        properties["from"] = {{"type", "string"}, {"description", "the segment's start, seconds"}};
        properties["to"] = {{"type", "string"}, {"description", "the segment's end, seconds"}};
        properties["subject"] = {{"type", "string"}};
        properties["source"] = {
            {"type", "string"},
            {"description", "video:<the first 16 hex digits of its SHA-256> unless given"}};
        properties["purpose"] = {{"type", "string"},
                                 {"enum", {"affordance", "training", "evaluation"}}};
      }
      return {{"required", true},
              {"description",
               "multipart with a \"video\" part or \"frame\" parts, or the video itself as the "
               "body (MP4/H.264, WebM, AVI/MJPEG, Ogg, MPEG) with the options in the query"},
              {"content",
               {{"multipart/form-data",
                 {{"schema",
                   {{"type", "object"},
                    {"properties", std::move(properties)},
                    {"additionalProperties", false}}}}},
                {"video/*", {{"schema", binary}}}}}};
    }
    case Body::kOipInfer:
      return {{"required", true},
              {"description",
               "JSON, or with the binary tensor data extension: the JSON header "
               "(Inference-Header-Content-Length bytes) followed by the binary tensors"},
              {"content",
               {{"application/json", {{"schema", ref(op.json_in)}}},
                {"application/octet-stream", {{"schema", binary}}}}}};
  }
  return nullptr;
}

// The content of an answer with the body `out`: a schema's name, "csv", "text", or "" for none.
Json answer(const std::string& out, const std::string& description) {
  Json response = {{"description", description}};
  if (out == "csv" || out == "text" || out == "ndjson") {
    const char* type = out == "csv"      ? "text/csv"
                       : out == "ndjson" ? "application/x-ndjson"
                                         : "text/plain";
    response["content"] = {{type, {{"schema", {{"type", "string"}}}}}};
  } else if (!out.empty()) {
    response["content"] = json_content(out);
  }
  return response;
}

// The operation's route in the table (every operation has one: the OpenAPI tests check it).
const RouteInfo* route_of(const Operation& op, const std::vector<RouteInfo>& routes) {
  for (const RouteInfo& route : routes) {
    if (route.method == op.method && path_template(route.pattern) == op.path) return &route;
  }
  return nullptr;
}

// Who may call the operation, from the route table: nobody needs a key for a public route; a
// read needs one only when the server has --read-key; a write needs --api-key's when set. The
// Label Studio routes also take HTTP Basic (--label-studio-basic-auth) and "Token <key>".
Json security(const Operation& op, const std::vector<RouteInfo>& routes) {
  const RouteInfo* route = route_of(op, routes);
  if (route == nullptr || route->is_public) return Json::array();
  Json schemes = Json::array({{{"bearer", Json::array()}}});
  if (std::string(op.path).rfind("/ls/", 0) == 0) {
    schemes.push_back({{"basic", Json::array()}});
    schemes.push_back({{"token", Json::array()}});
  }
  if (!route->needs_key) schemes.push_back(Json::object());  // open unless --read-key is set
  return schemes;
}

// Whether the operation answers `status` other than with an error: its success or one of
// `others` ("201:Schema", "304:").
bool answers(const Operation& op, const std::string& status) {
  if (op.ok == status) return true;
  for (const auto& other : split(op.others)) {
    if (other.substr(0, other.find(':')) == status) return true;
  }
  return false;
}

constexpr const char* kETag = "#/components/headers/ETag";

// An object's, a task's or the table's answer carries the revision it shows as an ETag.
bool sends_etag(const Operation& op) {
  const std::string out = op.json_out;
  return out == "AffordanceObject" || out == "TaskAffordance" || out == "ObjectList" ||
         (out == "csv" && std::string(op.method) == "GET");
}

Json operation(const Operation& op, const std::vector<RouteInfo>& routes) {
  Json out = {{"operationId", op.id}, {"tags", {op.tag}}, {"summary", op.summary}};
  Json parameters = Json::array();
  const std::string path = op.path;
  for (const char* name : {"name", "task", "id", "version"}) {
    if (path.find(std::string("{") + name + "}") == std::string::npos) continue;
    const bool text = std::string(name) == "name" || std::string(name) == "task";
    Json schema =
        text ? Json{{"type", "string"}} : Json{{"type", "string"}, {"pattern", "^[0-9]+$"}};
    parameters.push_back({{"name", name}, {"in", "path"}, {"required", true}, {"schema", schema}});
  }
  // The query a route checks is the table's; a handler that reads its fields from the query, a
  // form or JSON alike says which in the operation.
  const RouteInfo* route = route_of(op, routes);
  const bool checked = route != nullptr && route->checks_query;
  if (checked && *op.query != '\0') {
    throw std::logic_error(std::string(op.id) + " lists a query its route's table entry holds");
  }
  const std::string declared = checked ? route->query : std::string(op.query);
  for (const DeclaredParameter& parameter : declared_parameters(declared)) {
    const std::string name(parameter.name);
    if (parameter.whole_number) {
      parameters.push_back(
          {{"name", name},
           {"in", "query"},
           {"required", false},
           {"schema",
            {{"type", "integer"}, {"minimum", parameter.least}, {"maximum", parameter.most}}}});
      continue;
    }
    if (!parameter.choices.empty()) {
      Json words = Json::array();
      for (std::string_view word : parameter.choices) words.push_back(std::string(word));
      parameters.push_back({{"name", name},
                            {"in", "query"},
                            {"required", false},
                            {"description", "when absent: " + words.front().get<std::string>()},
                            {"schema", {{"type", "string"}, {"enum", words}}}});
      continue;
    }
    if (parameter.list) {
      parameters.push_back({{"name", name},
                            {"in", "query"},
                            {"required", false},
                            {"style", "form"},
                            {"explode", true},
                            {"description", "repeatable; each value may be a comma list"},
                            {"schema", {{"type", "array"}, {"items", {{"type", "string"}}}}}});
      continue;
    }
    parameters.push_back(
        {{"name", name}, {"in", "query"}, {"required", false}, {"schema", {{"type", "string"}}}});
  }
  const bool conditional = route != nullptr && route->conditional;
  if (conditional) {
    parameters.push_back({{"name", "If-Match"},
                          {"in", "header"},
                          {"required", false},
                          {"description",
                           "the ETag last read (\"r7\") or *: the write is 412 when it no longer "
                           "holds"},
                          {"schema", {{"type", "string"}}}});
    // Only where a write may create: elsewhere (a delete, the table's import) it cannot hold.
    if (answers(op, "201")) {
      parameters.push_back({{"name", "If-None-Match"},
                            {"in", "header"},
                            {"required", false},
                            {"description", "*: the write is made only where nothing exists yet"},
                            {"schema", {{"type", "string"}, {"enum", {"*"}}}}});
    }
  }
  if (answers(op, "304")) {
    parameters.push_back({{"name", "If-None-Match"},
                          {"in", "header"},
                          {"required", false},
                          {"description", "ETags (a list, weak or strong) or *: 304 on a match"},
                          {"schema", {{"type", "string"}}}});
  }
  if (op.body == Body::kOipInfer) {
    parameters.push_back({{"name", "Inference-Header-Content-Length"},
                          {"in", "header"},
                          {"required", false},
                          {"description", "the length of the JSON header before binary tensors"},
                          {"schema", {{"type", "integer"}}}});
  }
  if (!parameters.empty()) out["parameters"] = parameters;
  Json body = request_body(op);
  if (!body.is_null()) out["requestBody"] = body;
  Json responses = Json::object();
  responses[op.ok] = answer(op.json_out, "success");
  if (op.body == Body::kOipInfer) {
    responses[op.ok]["content"]["application/octet-stream"] = {
        {"schema", {{"type", "string"}, {"format", "binary"}}}};
    responses[op.ok]["description"] =
        "JSON, or with binary outputs: the JSON header (Inference-Header-Content-Length bytes) "
        "and the binary tensors";
  }
  for (const auto& other : split(op.others)) {
    const std::string status = other.substr(0, other.find(':'));
    const std::string schema = other.substr(other.find(':') + 1);
    const Json more = answer(schema, status == "304" ? "not modified" : "see the summary");
    if (responses.contains(status) && more.contains("content")) {
      responses[status]["content"].update(more["content"]);  // another media type
    } else {
      responses[status] = more;
    }
  }
  if (sends_etag(op)) {
    for (const char* status : {op.ok, "201", "304"}) {
      if (responses.contains(status)) responses[status]["headers"]["ETag"] = {{"$ref", kETag}};
    }
  }
  if (responses.contains("201") && (sends_etag(op) || std::string(op.id) == "addAnnotation")) {
    responses["201"]["headers"]["Location"] = {{"description", "the path of what was made"},
                                               {"required", true},
                                               {"schema", {{"type", "string"}}}};
  }
  if (std::string(op.id) == "startTraining") {
    responses["202"]["headers"]["Location"] = {{"description", "where the job is followed"},
                                               {"required", true},
                                               {"schema", {{"type", "string"}}}};
  }
  for (auto& [status, response] : responses.items()) {
    response["headers"]["X-Request-Id"] = {{"$ref", "#/components/headers/X-Request-Id"}};
  }
  const std::string error =
      is_oip(op) ? "#/components/responses/OipError" : "#/components/responses/Error";
  const Json who = security(op, routes);
  out["security"] = who;
  std::vector<std::string> errors = split(op.errors);
  if (!who.empty()) errors.push_back("401");
  // A query parameter the route does not read is refused.
  if (checked && std::find(errors.begin(), errors.end(), "400") == errors.end()) {
    errors.push_back("400");
  }
  // A write without an ETag refuses an If-Match that names one.
  if (route != nullptr && !conditional && std::string(op.method) != "GET" &&
      std::find(errors.begin(), errors.end(), "412") == errors.end()) {
    errors.push_back("412");
  }
  // Every body may be malformed or over --max-body-mb (or the JSON field limit).
  for (const char* status : {"400", "413"}) {
    if (op.body != Body::kNone && std::find(errors.begin(), errors.end(), status) == errors.end()) {
      errors.push_back(status);
    }
  }
  // Every route: a compressed body (Content-Encoding) is refused from the head, and a multipart
  // form by every route but the four that read one.
  if (std::find(errors.begin(), errors.end(), "415") == errors.end()) errors.push_back("415");
  // Every route: a draining server refuses new requests, the model may still be loading.
  if (std::find(errors.begin(), errors.end(), "503") == errors.end() && !responses.count("503")) {
    errors.push_back("503");
  }
  for (const auto& status : errors) responses[status] = {{"$ref", error}};
  responses["default"] = {{"$ref", error}};
  out["responses"] = responses;
  return out;
}

Json tensor_schema() {
  return {{"type", "object"},
          {"required", {"name", "shape", "datatype"}},
          {"properties",
           {{"name", {{"type", "string"}}},
            {"shape", {{"type", "array"}, {"items", {{"type", "integer"}}}}},
            {"datatype", {{"type", "string"}}},
            {"parameters", {{"type", "object"}}},
            {"data", {{"type", "array"}, {"items", Json::object()}}}}}};
}

// An object schema: `properties` by name, the ones in `required` always present.
Json object_of(Json properties, Json required = Json::array()) {
  Json out = {{"type", "object"}, {"properties", std::move(properties)}};
  if (!required.empty()) out["required"] = std::move(required);
  return out;
}

Json array_of(Json items) { return {{"type", "array"}, {"items", std::move(items)}}; }

// An object the server refuses any other key of.
Json closed(Json schema) {
  schema["additionalProperties"] = false;
  return schema;
}

Json nullable(Json schema) {
  schema["nullable"] = true;
  return schema;
}

Json schemas() {
  const Json object = {{"type", "object"}};
  const Json string = {{"type", "string"}};
  const Json number = {{"type", "number"}};
  const Json integer = {{"type", "integer"}};
  const Json boolean = {{"type", "boolean"}};
  const Json strings = array_of(string);
  const Json probability = {{"type", "number"}, {"minimum", 0}, {"maximum", 1}};
  const Json distribution = {{"type", "object"},
                             {"additionalProperties", probability},
                             {"description", "grasp id to probability"}};
  const Json counts = {{"type", "object"},
                       {"additionalProperties", {{"type", "number"}, {"minimum", 0}}},
                       {"description", "grasp id to count"}};
  Json out;
  out["Object"] = object;
  out["ErrorDetail"] =
      object_of({{"code",
                  {{"type", "string"},
                   {"enum",
                    {"invalid_input", "unauthorized", "not_found", "method_not_allowed", "conflict",
                     "precondition_failed", "too_large", "unsupported_media_type", "timeout",
                     "unavailable", "internal"}}}},
                 {"message", string},
                 {"status", integer}},
                {"code", "message", "status"});
  out["ErrorDetail"]["additionalProperties"] = false;
  out["Error"] = object_of({{"error", ref("ErrorDetail")}}, {"error"});
  out["Error"]["additionalProperties"] = false;
  out["OipError"] = object_of({{"error", string}}, {"error"});
  out["HealthOrError"] = {{"oneOf", {ref("Health"), ref("Error")}},
                          {"description", "loading or failed; or, while draining, the error"}};
  out["Health"] =
      object_of({{"status", {{"type", "string"}, {"enum", {"ok", "loading", "failed"}}}},
                 {"detail", string},
                 {"model", string},
                 {"error", ref("ErrorDetail")}},
                {"status", "detail"});
  out["GraspTypes"] =
      object_of({{"count", integer},
                 {"grasp_types", array_of(object_of({{"id", string},
                                                     {"name", string},
                                                     {"feix_number", integer},
                                                     {"power", string},
                                                     {"opposition", string},
                                                     {"thumb", string},
                                                     {"aliases", strings}},
                                                    {"id", "name", "feix_number", "aliases"}))}},
                {"count", "grasp_types"});
  out["Model"] = object_of({{"name", string},
                            {"kind", string},
                            {"version", string},
                            {"description", string},
                            {"licence", string},
                            {"labels", strings},
                            {"prior", distribution},
                            {"details", object},
                            {"fingerprint", string}},
                           {"name", "kind", "version", "labels", "prior"});
  out["Models"] = object_of({{"active", nullable(string)}, {"models", array_of(ref("Model"))}},
                            {"active", "models"});
  out["ImageJson"] =
      object_of({{"image", {{"type", "string"}, {"format", "byte"}}},
                 {"images", strings},
                 {"object", string},
                 {"task", string},
                 {"instruction", string},
                 {"roi",
                  {{"oneOf",
                    {{{"type", "string"}, {"description", "x,y,w,h in pixels"}},
                     closed(object_of(
                         {{"x", integer}, {"y", integer}, {"width", integer}, {"height", integer}},
                         {"x", "y", "width", "height"}))}}}},
                 {"affordance", string},
                 {"smoothing", number}});
  out["AnnotationJson"] = object_of({{"image", {{"type", "string"}, {"format", "byte"}}},
                                     {"object", string},
                                     {"grasp", string},
                                     {"subject", string},
                                     {"source", string},
                                     {"purpose", purpose_schema()},
                                     {"task", string},
                                     {"replace", boolean}},
                                    {"image", "grasp"});
  const Json hand = object_of({{"box", object},
                               {"score", number},
                               {"quality", nullable(probability)},
                               {"handedness", string},
                               {"landmarks", {{"type", "array"}}},
                               {"world_landmarks", {{"type", "array"}}},
                               {"grasp", string},
                               {"probability", probability},
                               {"classifier", distribution},
                               {"fused", distribution}},
                              {"box"});
  const Json mention = object_of({{"name", nullable(string)},
                                  {"phrase", string},
                                  {"words", string},
                                  {"role", string},
                                  {"method", string},
                                  {"path", strings},
                                  {"reason", string}},
                                 {"name", "phrase", "words", "role", "method"});
  const Json instruction_parse =
      object_of({{"instruction", string},
                 {"object", nullable(mention)},
                 {"task", nullable(string)},
                 {"task_words", nullable(string)},
                 {"task_path", strings},
                 {"alternatives", array_of(mention)},
                 {"evidence", strings}},
                {"instruction", "object", "task", "alternatives", "evidence"});
  out["InstructionParse"] = instruction_parse;
  out["InstructionRequest"] = object_of({{"instruction", string}}, {"instruction"});
  // OpenAPI 3.0 ignores a $ref's siblings, so the nullable hand is written out in place.
  out["Hand"] = hand;
  out["Recognition"] = object_of(
      {{"grasp", string},
       {"grasp_name", string},
       {"probability", probability},
       {"fused", distribution},
       {"classifier", distribution},
       {"affordance", distribution},
       {"prior", distribution},
       {"object",
        object_of(
            {{"query", string}, {"name", nullable(string)}, {"known", boolean}, {"method", string}},
            {"known"})},
       {"task", nullable(string)},
       {"affordance_source",
        object_of({{"object", nullable(string)}, {"task", nullable(string)}}, {"object", "task"})},
       {"instruction", nullable(instruction_parse)},
       {"affordance_used", boolean},
       {"affordance_conflict", boolean},
       {"notes", strings},
       {"hand", nullable(hand)},
       {"other_hands",
        {{"type", "array"},
         {"description",
          "every other hand found, likeliest first, each with its own box, landmarks, "
          "classifier, fused, grasp and probability"},
         {"items", ref("Hand")}}},
       {"model", object_of({{"name", string}, {"kind", string}, {"version", string}})},
       {"timings_ms", object},
       {"network_runs", {{"type", "object"}, {"additionalProperties", integer}}}},
      {"grasp", "probability", "fused", "classifier", "affordance", "prior", "object", "hand",
       "model"});
  out["RecognitionAnswer"] = {
      {"oneOf",
       {ref("Recognition"), object_of({{"results", array_of(ref("Recognition"))}}, {"results"})}},
      {"description", "one image: its recognition; several: {\"results\": [...]} in order"}};
  const Json probabilities = array_of(probability);
  const Json compact_hand = object_of(
      {{"box", object_of({{"x", number}, {"y", number}, {"width", number}, {"height", number}})},
       {"quality", nullable(number)},
       {"handedness", string},
       {"landmarks", array_of(array_of(number))},
       {"selection", string},
       {"grasp", string},
       {"fused", probabilities}},
      {"box", "landmarks"});
  out["VideoFrame"] = object_of(
      {{"type", string},
       {"index", integer},
       {"time", number},
       {"grasp", nullable(string)},
       {"probability", probability},
       {"object", string},
       {"hand", nullable(compact_hand)},
       {"other_hands", array_of(compact_hand)},
       {"classifier", probabilities},
       {"affordance", probabilities},
       {"fused", probabilities},
       {"network_runs", {{"type", "object"}, {"additionalProperties", integer}}},
       {"notes", strings}},
      {"index", "time", "grasp", "hand", "classifier", "affordance", "fused", "network_runs"});
  out["VideoSegment"] =
      object_of({{"start", number},
                 {"end", number},
                 {"first_frame", integer},
                 {"last_frame", integer},
                 {"grasp", string},
                 {"grasp_name", string},
                 {"object", string},
                 {"mean_probability", probability}},
                {"start", "end", "first_frame", "last_frame", "grasp", "mean_probability"});
  out["VideoAnswer"] =
      object_of({{"model", object_of({{"name", string}, {"kind", string}, {"version", string}})},
                 {"labels", strings},
                 {"video", object_of({{"fps", number},
                                      {"frames", integer},
                                      {"sampled_frames", integer},
                                      {"seconds", number},
                                      {"width", integer},
                                      {"height", integer}})},
                 {"frames", array_of(ref("VideoFrame"))},
                 {"frames_analysed", integer},
                 {"network_runs", {{"type", "object"}, {"additionalProperties", integer}}},
                 {"segments", array_of(ref("VideoSegment"))},
                 {"notes", strings}},
                {"labels", "video", "frames", "network_runs", "segments", "notes"});
  const Json task_affordance = object_of({{"task", string},
                                          {"affordance", distribution},
                                          {"uniform", distribution},
                                          {"source", string},
                                          {"counts", counts},
                                          {"observations", number},
                                          {"distribution", nullable(distribution)},
                                          {"revision", integer}},
                                         {"task", "affordance", "counts", "revision"});
  out["ObjectSummary"] = object_of({{"name", string},
                                    {"aliases", strings},
                                    {"affordance", distribution},
                                    {"source", string},
                                    {"revision", integer},
                                    {"tasks", strings}},
                                   {"name", "aliases", "affordance", "revision"});
  out["ObjectList"] = object_of({{"revision", integer},
                                 {"count", integer},
                                 {"limit", integer},
                                 {"offset", integer},
                                 {"objects", array_of(ref("ObjectSummary"))}},
                                {"revision", "count", "objects"});
  out["AffordanceObject"] = object_of({{"name", string},
                                       {"aliases", strings},
                                       {"affordance", distribution},
                                       {"uniform", distribution},
                                       {"source", string},
                                       {"counts", counts},
                                       {"observations", number},
                                       {"distribution", nullable(distribution)},
                                       {"revision", integer},
                                       {"tasks", strings},
                                       {"task_affordances", array_of(task_affordance)}},
                                      {"name", "aliases", "affordance", "counts", "revision"});
  out["TaskAffordance"] = task_affordance;
  out["TaskAffordance"]["properties"]["object"] = string;
  out["TaskAffordance"]["required"].push_back("object");
  // What an edit sends as its affordance: weights the server normalizes; null clears it.
  const Json weights = nullable({{"type", "object"},
                                 {"additionalProperties", {{"type", "number"}, {"minimum", 0}}},
                                 {"description", "grasp id to weight, normalized by the server"}});
  out["TaskEdit"] = object_of({{"counts", counts}, {"affordance", weights}});
  out["TaskEdit"]["additionalProperties"] = false;
  out["ObjectEdit"] = object_of(
      {{"counts", counts}, {"affordance", weights}, {"aliases", strings}, {"name", string}});
  // Every request body the server reads refuses a key it does not know.
  for (const char* name : {"ObjectEdit", "ImageJson", "AnnotationJson", "InstructionRequest"}) {
    out[name]["additionalProperties"] = false;
  }
  // The annotations a rebuild, a training or an evaluation reads (api/annotation_filter.h).
  const Json lists = {{"subjects", strings},
                      {"exclude_subjects", strings},
                      {"sources", strings},
                      {"purposes", array_of(purpose_schema())}};
  out["RebuildFilter"] = object_of(lists);
  out["RebuildFilter"]["additionalProperties"] = false;
  out["AnnotationFilter"] = out["RebuildFilter"];
  out["AnnotationFilter"]["properties"]["object"] = string;
  out["TrainingRequest"] = out["AnnotationFilter"];
  out["TrainingRequest"]["properties"]["held_out"] = {
      {"type", "number"},
      {"minimum", 0},
      {"exclusiveMinimum", true},
      {"maximum", 1},
      {"exclusiveMaximum", true},
      {"description", "the part held out to judge the new head, strictly between 0 and 1"}};
  out["TrainingRequest"]["properties"]["seed"] = {{"type", "integer"}, {"minimum", 0}};
  // p(g) itself ({"prior": {...}}), or {"from": "annotations"} with a filter of the labels.
  out["PriorEdit"] = object_of(
      {{"prior",
        {{"type", "object"},
         {"additionalProperties", {{"type", "number"}, {"minimum", 0}}},
         {"description", "grasp id to weight for every type the model answers, normalized"}}},
       {"from", {{"type", "string"}, {"enum", {"annotations"}}}},
       {"filter", ref("AnnotationFilter")}});
  out["PriorEdit"]["additionalProperties"] = false;
  const Json observation = closed(object_of({{"grasp", string}, {"count", number}}, {"grasp"}));
  out["Observations"] = closed(
      object_of({{"grasp", string}, {"count", number}, {"observations", array_of(observation)}}));
  out["Annotation"] = object_of({{"id", integer},
                                 {"object", string},
                                 {"grasp", string},
                                 {"subject", string},
                                 {"source", string},
                                 {"purpose", purpose_schema()},
                                 {"task", nullable(string)},
                                 {"image_stored", boolean},
                                 {"created_at", string},
                                 {"feature_model", string},
                                 {"features", integer},
                                 {"mirrored", boolean},
                                 {"classifier", distribution}},
                                {"id", "object", "grasp", "purpose", "created_at"});
  out["AnnotationCreated"] = out["Annotation"];
  out["AnnotationCreated"]["properties"]["recognition"] = ref("Recognition");
  out["SegmentLabelled"] =
      object_of({{"frames", integer}, {"annotations", array_of(ref("Annotation"))}},
                {"frames", "annotations"});
  out["AnnotationList"] = object_of({{"count", integer},
                                     {"limit", integer},
                                     {"offset", integer},
                                     {"annotations", array_of(ref("Annotation"))}},
                                    {"count", "annotations"});
  out["Prior"] = object_of({{"model", string},
                            {"source", string},
                            {"annotations", integer},
                            {"prior", distribution},
                            {"model_prior", distribution}},
                           {"model", "source", "prior", "model_prior"});
  out["RetiredHead"] = object_of({{"retired", integer}, {"active", string}}, {"retired", "active"});
  out["Training"] =
      object_of({{"state", {{"type", "string"}, {"enum", {"idle", "running", "done", "failed"}}}},
                 {"stage", string},
                 {"progress", number},
                 {"started_at", string},
                 {"error", nullable(string)},
                 {"result", nullable(object_of({{"accepted", boolean},
                                                {"reason", string},
                                                {"version", nullable(integer)},
                                                {"labels", strings},
                                                {"examples", integer},
                                                {"mirrored_examples", integer},
                                                {"served_examples", nullable(integer)}},
                                               {"accepted"}))}},
                {"state", "result"});
  const Json method = object_of({{"accuracy", nullable(number)},
                                 {"per_grasp", array_of(object)},
                                 {"confusion", array_of(array_of(number))}},
                                {"accuracy"});
  out["Evaluation"] = object_of({{"samples", integer},
                                 {"without_affordance", integer},
                                 {"labels", strings},
                                 {"classifier", method},
                                 {"affordance", method},
                                 {"fused", method},
                                 {"table", string},
                                 {"notes", strings}},
                                {"samples", "classifier", "affordance", "fused"});
  out["CsvImport"] = object_of({{"imported_objects", integer},
                                {"imported_tasks", integer},
                                {"grasp_types", integer},
                                {"replaced", boolean},
                                {"revision", integer}},
                               {"imported_objects", "revision"});
  out["OipTensor"] = tensor_schema();
  out["OipLive"] = object_of({{"live", boolean}}, {"live"});
  out["OipReady"] = object_of({{"ready", boolean}}, {"ready"});
  out["OipServerMetadata"] =
      object_of({{"name", string}, {"version", string}, {"extensions", strings}},
                {"name", "version", "extensions"});
  out["OipModelMetadata"] = object_of({{"name", string},
                                       {"versions", strings},
                                       {"platform", string},
                                       {"inputs", array_of(object)},
                                       {"outputs", array_of(object)},
                                       {"parameters", object_of({{"labels", strings}})}},
                                      {"name", "platform", "inputs", "outputs"});
  out["OipInferenceRequest"] = object_of({{"id", string},
                                          {"parameters", object},
                                          {"inputs", array_of(ref("OipTensor"))},
                                          {"outputs", array_of(object)}},
                                         {"inputs"});
  out["OipInferenceResponse"] = object_of({{"model_name", string},
                                           {"model_version", string},
                                           {"id", string},
                                           {"outputs", array_of(ref("OipTensor"))}},
                                          {"model_name", "outputs"});
  out["LsHealth"] = object_of(
      {{"status", {{"type", "string"}, {"enum", {"UP", "LOADING"}}}}, {"model_class", string}},
      {"status"});
  out["LsSetup"] =
      object_of({{"model_version", string}, {"unknown_choices", strings}}, {"model_version"});
  out["LsPredictions"] = object_of(
      {{"model_version", string},
       {"results", array_of(object_of(
                       {{"model_version", string},
                        {"score", number},
                        {"result", array_of(object_of({{"from_name", string},
                                                       {"to_name", string},
                                                       {"type", string},
                                                       {"value", object},
                                                       {"score", number}},
                                                      {"from_name", "to_name", "type", "value"}))}},
                       {"result"}))}},
      {"results"});
  out["LsTraining"] = object_of(
      {{"status", string}, {"job", string}, {"training", ref("Training")}}, {"status", "job"});
  out["LsEvent"] = object_of(
      {{"action", string}, {"status", string}, {"results", array_of(object)}}, {"status"});
  return out;
}

}  // namespace

std::string path_template(const std::string& pattern) {
  // Segment by segment: a group is {id} when it is digits, {version} after "versions", else
  // {name}; literal segments stay as they are.
  std::string out;
  std::string previous;
  std::size_t start = 1;
  while (start <= pattern.size()) {
    // A group's "[^/]" holds a slash: a group segment ends at its closing parenthesis.
    std::size_t end =
        pattern.compare(start, 1, "(") == 0 ? pattern.find(')', start) : std::string::npos;
    end = pattern.find('/', end == std::string::npos ? start : end);
    if (end == std::string::npos) end = pattern.size();
    std::string segment = pattern.substr(start, end - start);
    if (segment == "([^/]+)" || segment == "(\\d+)") {
      const bool digits = segment == "(\\d+)";
      segment = previous == "versions" ? "{version}"
                : previous == "tasks"  ? "{task}"
                : digits               ? "{id}"
                                       : "{name}";
    }
    out += "/" + segment;
    previous = segment;
    start = end + 1;
  }
  return out.empty() ? pattern : out;
}

Json openapi_document(const std::string& version) {
  const std::vector<RouteInfo> routes = registered_routes();
  Json paths = Json::object();
  for (const Operation& op : kOperations) {
    std::string method = op.method;
    for (auto& c : method) c = static_cast<char>(std::tolower(static_cast<unsigned char>(c)));
    paths[op.path][method] = operation(op, routes);
  }
  // The headers an error may carry: the id, when to come back (503), the scheme to answer (401).
  const auto error_headers = [](const char* schemes) {
    return Json{{"X-Request-Id", {{"$ref", "#/components/headers/X-Request-Id"}}},
                {"Retry-After", {{"$ref", "#/components/headers/Retry-After"}}},
                {"WWW-Authenticate",
                 {{"description", std::string("with 401: the scheme to answer (") + schemes + ")"},
                  {"schema", {{"type", "string"}}}}}};
  };
  Json error_headers_v1 = error_headers("Basic on /ls, else Bearer");
  error_headers_v1["Allow"] = {{"description", "with 405: the methods the path takes"},
                               {"schema", {{"type", "string"}}}};
  const Json error_response = {{"description", "an error, in the one error shape"},
                               {"headers", error_headers_v1},
                               {"content", json_content("Error")}};
  const Json oip_error_response = {{"description", "an Open Inference Protocol error"},
                                   {"headers", error_headers("Bearer")},
                                   {"content", json_content("OipError")}};
  return {{"openapi", "3.0.3"},
          {"info",
           {{"title", "grasp-server"},
            {"version", version},
            {"description",
             "Grasp-type recognition leveraging object affordance: p(g|i,o) ∝ "
             "p(g|i)·p(g|o)/p(g)."}}},
          {"servers", {{{"url", "/"}, {"description", "the server that served this document"}}}},
          {"paths", paths},
          {"components",
           {{"schemas", schemas()},
            {"responses", {{"Error", error_response}, {"OipError", oip_error_response}}},
            {"headers",
             {{"ETag",
               {{"description",
                 "the revision answered, as a strong ETag (\"r7\"): send it "
                 "back as If-Match to write only that revision"},
                {"required", true},
                {"schema", {{"type", "string"}, {"pattern", "^\"r[0-9]+\"$"}}}}},
              {"Retry-After",
               {{"description", "with 503: seconds to wait before trying again"},
                {"schema", {{"type", "integer"}, {"minimum", 1}}}}},
              {"X-Request-Id",
               {{"description",
                 "the request's id, the client's own when it sent a sane one; "
                 "the log line names it"},
                {"required", true},
                {"schema", {{"type", "string"}}}}}}},
            {"securitySchemes",
             {{"bearer",
               {{"type", "http"},
                {"scheme", "bearer"},
                {"description", "--api-key (writes and reads) or --read-key (reads)"}}},
              {"basic",
               {{"type", "http"},
                {"scheme", "basic"},
                {"description", "the Label Studio routes: --label-studio-basic-auth"}}},
              {"token",
               {{"type", "apiKey"},
                {"in", "header"},
                {"name", "Authorization"},
                {"description",
                 "the Label Studio routes: \"Token <key>\", as Label Studio sends its "
                 "token"}}}}}}}};
}

void get_openapi(Context&, const httplib::Request&, httplib::Response& response) {
  static const std::string document = dump(openapi_document(GRASP_SERVER_VERSION));
  response.status = 200;
  response.set_content(document, "application/json");
}

}  // namespace grasp::api
