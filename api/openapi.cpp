#include "openapi.h"

#include <map>
#include <regex>
#include <sstream>
#include <vector>

#include "handlers.h"
#include "http_util.h"

namespace grasp::api {
namespace {

// What an operation takes in its body.
enum class Body { kNone, kJson, kOptionalJson, kRecognize, kCsv, kOipInfer };

// One operation of the document. `json_in` and `json_out` name schemas under components;
// `errors` and `query` are comma-separated lists.
struct Operation {
  const char* method;
  const char* path;
  const char* tag;
  const char* summary;
  Body body;
  const char* json_in;   // schema of a JSON body, when there is one
  const char* ok;        // the success status
  const char* json_out;  // schema of the success body; "csv" for text/csv, "" for none
  const char* errors;    // statuses this operation documents besides the defaults
  const char* query;     // query parameters
};

const Operation kOperations[] = {
    {"GET", "/health", "operations", "503 until the model is loaded, then 200", Body::kNone, "",
     "200", "Health", "503", ""},
    {"GET", "/metrics", "operations", "Prometheus metrics (text exposition format)", Body::kNone,
     "", "200", "text", "401", ""},
    {"GET", "/openapi.json", "operations", "This document", Body::kNone, "", "200", "Object", "",
     ""},
    {"GET", "/v1/grasp-types", "taxonomy", "The 33 grasp types of the Feix taxonomy", Body::kNone,
     "", "200", "Object", "", ""},
    {"GET", "/v1/models", "models", "The loaded model", Body::kNone, "", "200", "Object", "", ""},
    {"POST", "/v1/recognize", "recognition",
     "p(g|i,o): the image classified, the object's affordance fused in", Body::kRecognize, "",
     "200", "Recognition", "400,413,415,503", "object,roi,affordance,smoothing"},
    {"GET", "/v1/objects", "affordances", "Every object with its affordance", Body::kNone, "",
     "200", "Object", "", ""},
    {"GET", "/v1/objects/{name}", "affordances", "One object (with an ETag)", Body::kNone, "",
     "200", "AffordanceObject", "404", ""},
    {"PUT", "/v1/objects/{name}", "affordances", "Create or edit an object (If-Match honoured)",
     Body::kJson, "ObjectEdit", "200", "AffordanceObject", "400,401,409,412", ""},
    {"DELETE", "/v1/objects/{name}", "affordances", "Delete an object", Body::kNone, "", "204", "",
     "401,404,409,412", ""},
    {"POST", "/v1/objects/{name}/observations", "affordances",
     "Add observed grasps to an object's counts", Body::kJson, "Observations", "200",
     "AffordanceObject", "400,401,409", ""},
    {"GET", "/v1/affordances.csv", "affordances", "Export in the reference CSV layout", Body::kNone,
     "", "200", "csv", "", "affordance"},
    {"PUT", "/v1/affordances.csv", "affordances", "Import the reference CSV layout", Body::kCsv, "",
     "200", "Object", "400,401,409", "replace"},
    {"POST", "/v1/objects/{name}/rebuild", "annotations",
     "Replace an object's counts by its annotations' histogram", Body::kOptionalJson, "Object",
     "200", "AffordanceObject", "401,404,409", ""},
    {"POST", "/v1/annotations", "annotations", "Label an image with the grasp seen",
     Body::kRecognize, "", "201", "Object", "400,401,413,415", "object,grasp,subject,source"},
    {"GET", "/v1/annotations", "annotations", "Annotations, newest first", Body::kNone, "", "200",
     "Object", "", "object,subject,source,limit,offset"},
    {"GET", "/v1/annotations/{id}", "annotations", "One annotation", Body::kNone, "", "200",
     "Object", "404", ""},
    {"DELETE", "/v1/annotations/{id}", "annotations", "Delete an annotation", Body::kNone, "",
     "200", "", "401,404", ""},
    {"GET", "/v1/models/prior", "models", "p(g) used in the fusion", Body::kNone, "", "200",
     "Object", "", ""},
    {"PUT", "/v1/models/prior", "models", "Set p(g) explicitly or from annotations", Body::kJson,
     "Object", "200", "Object", "400,401", ""},
    {"DELETE", "/v1/models/prior", "models", "Back to the model's own p(g)", Body::kNone, "", "200",
     "Object", "401", ""},
    {"POST", "/v1/models/train", "models", "Train a learned head on the annotations",
     Body::kOptionalJson, "Object", "202", "Object", "400,401,409", ""},
    {"GET", "/v1/models/train", "models", "The training job's state", Body::kNone, "", "200",
     "Object", "", ""},
    {"POST", "/v1/evaluate", "models", "The paper's Table I on the annotations",
     Body::kOptionalJson, "Object", "200", "Object", "400", "format"},
    {"GET", "/v2", "open inference protocol", "Server metadata", Body::kNone, "", "200",
     "OipServerMetadata", "", ""},
    {"GET", "/v2/health/live", "open inference protocol", "200 while the server runs", Body::kNone,
     "", "200", "Object", "", ""},
    {"GET", "/v2/health/ready", "open inference protocol", "200 when a model is loaded, else 400",
     Body::kNone, "", "200", "Object", "400", ""},
    {"GET", "/v2/models/{name}", "open inference protocol",
     "Model metadata: inputs, outputs and the label order", Body::kNone, "", "200",
     "OipModelMetadata", "404,503", ""},
    {"GET", "/v2/models/{name}/ready", "open inference protocol", "200 when the model is ready",
     Body::kNone, "", "200", "Object", "400,404", ""},
    {"POST", "/v2/models/{name}/infer", "open inference protocol",
     "Inference: IMAGE and OBJECT BYTES in, FUSED, CLASSIFIER and AFFORDANCE FP32 out",
     Body::kOipInfer, "OipInferenceRequest", "200", "OipInferenceResponse", "400,404,413,503", ""},
    {"GET", "/ls/health", "label studio", "Label Studio ML backend: health", Body::kNone, "", "200",
     "Object", "503", ""},
    {"GET", "/ls/", "label studio", "Label Studio ML backend: health, where the SDK answers it",
     Body::kNone, "", "200", "Object", "503", ""},
    {"POST", "/ls/setup", "label studio",
     "Label Studio ML backend: model_version, and the config's choices no grasp type matches",
     Body::kJson, "Object", "200", "Object", "400,401,503", ""},
    {"POST", "/ls/predict", "label studio",
     "Label Studio ML backend: per task, in order, the best grasp the config offers (an empty "
     "result when its image cannot be had)",
     Body::kJson, "Object", "200", "Object", "400,401,503", ""},
    {"POST", "/ls/webhook", "label studio",
     "Label Studio webhook: ANNOTATION(S)_CREATED / UPDATED / DELETED become annotations; "
     "START_TRAINING trains (201)",
     Body::kJson, "Object", "200", "Object", "400,401,409,503", ""},
    {"POST", "/ls/train", "label studio",
     "Label Studio ML backend train hook: starts the server's training (POST /v1/models/train)",
     Body::kOptionalJson, "Object", "201", "Object", "401,409,503", ""},
};

std::vector<std::string> split(const char* list) {
  std::vector<std::string> out;
  std::stringstream stream(list);
  for (std::string item; std::getline(stream, item, ',');) {
    if (!item.empty()) out.push_back(item);
  }
  return out;
}

Json ref(const std::string& schema) { return {{"$ref", "#/components/schemas/" + schema}}; }

Json json_content(const std::string& schema) {
  return {{"application/json", {{"schema", ref(schema)}}}};
}

bool is_oip(const Operation& op) { return std::string(op.path).rfind("/v2", 0) == 0; }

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
    case Body::kRecognize: {
      Json form = {{"type", "object"},
                   {"required", {"image"}},
                   {"properties",
                    {{"image", binary},
                     {"object", {{"type", "string"}}},
                     {"roi", {{"type", "string"}, {"description", "x,y,w,h in pixels"}}},
                     {"affordance", {{"type", "string"}, {"enum", {"varied", "uniform"}}}},
                     {"grasp", {{"type", "string"}}}}}};
      return {{"required", true},
              {"content",
               {{"multipart/form-data", {{"schema", form}}},
                {"application/json", {{"schema", ref("ImageJson")}}},
                {"image/*", {{"schema", binary}}}}}};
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

Json success(const Operation& op) {
  const std::string out = op.json_out;
  Json response = {{"description", "success"}};
  if (out == "csv" || out == "text") {
    const char* type = out == "csv" ? "text/csv" : "text/plain";
    response["content"] = {{type, {{"schema", {{"type", "string"}}}}}};
  } else if (!out.empty()) {
    response["content"] = json_content(out);
  }
  return response;
}

Json operation(const Operation& op) {
  Json out = {{"tags", {op.tag}}, {"summary", op.summary}};
  Json parameters = Json::array();
  const std::string path = op.path;
  for (const char* name : {"name", "id"}) {
    if (path.find(std::string("{") + name + "}") == std::string::npos) continue;
    Json schema = std::string(name) == "id" ? Json{{"type", "integer"}} : Json{{"type", "string"}};
    parameters.push_back({{"name", name}, {"in", "path"}, {"required", true}, {"schema", schema}});
  }
  for (const auto& name : split(op.query)) {
    parameters.push_back(
        {{"name", name}, {"in", "query"}, {"required", false}, {"schema", {{"type", "string"}}}});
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
  responses[op.ok] = success(op);
  const std::string error =
      is_oip(op) ? "#/components/responses/OipError" : "#/components/responses/Error";
  for (const auto& status : split(op.errors)) responses[status] = {{"$ref", error}};
  responses["default"] = {{"$ref", error}};
  out["responses"] = responses;
  if (path.rfind("/ls/", 0) == 0) {
    out["security"] = Json::array({{{"basic", Json::array()}}, Json::object()});
  } else if (std::string(op.method) != "GET" && !is_oip(op) && op.body != Body::kRecognize) {
    out["security"] = Json::array({{{"bearer", Json::array()}}, Json::object()});
  }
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

Json schemas() {
  const Json object = {{"type", "object"}};
  const Json distribution = {{"type", "object"},
                             {"additionalProperties", {{"type", "number"}}},
                             {"description", "grasp id to probability"}};
  Json out;
  out["Object"] = object;
  out["Error"] = {
      {"type", "object"},
      {"required", {"error"}},
      {"properties",
       {{"error",
         {{"type", "object"},
          {"required", {"code", "message", "status"}},
          {"properties",
           {{"code",
             {{"type", "string"},
              {"enum",
               {"invalid_input", "unauthorized", "not_found", "conflict", "precondition_failed",
                "too_large", "unsupported_media_type", "timeout", "unavailable", "internal"}}}},
            {"message", {{"type", "string"}}},
            {"status", {{"type", "integer"}}}}}}}}}};
  out["OipError"] = {{"type", "object"},
                     {"required", {"error"}},
                     {"properties", {{"error", {{"type", "string"}}}}}};
  out["Health"] = {{"type", "object"},
                   {"properties",
                    {{"status", {{"type", "string"}, {"enum", {"ok", "loading", "failed"}}}},
                     {"detail", {{"type", "string"}}},
                     {"model", {{"type", "string"}}}}}};
  out["ImageJson"] = {{"type", "object"},
                      {"properties",
                       {{"image", {{"type", "string"}, {"format", "byte"}}},
                        {"images", {{"type", "array"}, {"items", {{"type", "string"}}}}},
                        {"object", {{"type", "string"}}},
                        {"roi", object},
                        {"affordance", {{"type", "string"}}},
                        {"smoothing", {{"type", "number"}}}}}};
  out["Recognition"] = {{"type", "object"},
                        {"required", {"grasp", "fused", "classifier", "affordance", "prior"}},
                        {"properties",
                         {{"grasp", {{"type", "string"}}},
                          {"probability", {{"type", "number"}}},
                          {"fused", distribution},
                          {"classifier", distribution},
                          {"affordance", distribution},
                          {"prior", distribution},
                          {"object", object},
                          {"hand", {{"type", "object"}, {"nullable", true}}},
                          {"other_hands",
                           {{"type", "array"},
                            {"description",
                             "every other hand found, likeliest first, each with its own box, "
                             "landmarks, classifier, fused, grasp and probability"},
                            {"items", object}}},
                          {"model", object},
                          {"timings_ms", object},
                          {"network_runs", object}}}};
  out["AffordanceObject"] = {{"type", "object"},
                             {"properties",
                              {{"name", {{"type", "string"}}},
                               {"aliases", {{"type", "array"}, {"items", {{"type", "string"}}}}},
                               {"affordance", distribution},
                               {"counts", distribution},
                               {"revision", {{"type", "integer"}}}}}};
  out["ObjectEdit"] = {{"type", "object"},
                       {"properties",
                        {{"counts", distribution},
                         {"affordance", distribution},
                         {"aliases", {{"type", "array"}, {"items", {{"type", "string"}}}}},
                         {"name", {{"type", "string"}}}}}};
  out["Observations"] = {{"type", "object"},
                         {"properties",
                          {{"grasp", {{"type", "string"}}},
                           {"count", {{"type", "number"}}},
                           {"observations", {{"type", "array"}, {"items", object}}}}}};
  out["OipTensor"] = tensor_schema();
  out["OipServerMetadata"] = {
      {"type", "object"},
      {"properties",
       {{"name", {{"type", "string"}}},
        {"version", {{"type", "string"}}},
        {"extensions", {{"type", "array"}, {"items", {{"type", "string"}}}}}}}};
  out["OipModelMetadata"] = {
      {"type", "object"},
      {"properties",
       {{"name", {{"type", "string"}}},
        {"versions", {{"type", "array"}, {"items", {{"type", "string"}}}}},
        {"platform", {{"type", "string"}}},
        {"inputs", {{"type", "array"}, {"items", object}}},
        {"outputs", {{"type", "array"}, {"items", object}}},
        {"parameters",
         {{"type", "object"},
          {"properties", {{"labels", {{"type", "array"}, {"items", {{"type", "string"}}}}}}}}}}}};
  out["OipInferenceRequest"] = {{"type", "object"},
                                {"required", {"inputs"}},
                                {"properties",
                                 {{"id", {{"type", "string"}}},
                                  {"parameters", object},
                                  {"inputs", {{"type", "array"}, {"items", ref("OipTensor")}}},
                                  {"outputs", {{"type", "array"}, {"items", object}}}}}};
  out["OipInferenceResponse"] = {{"type", "object"},
                                 {"properties",
                                  {{"model_name", {{"type", "string"}}},
                                   {"model_version", {{"type", "string"}}},
                                   {"id", {{"type", "string"}}},
                                   {"outputs", {{"type", "array"}, {"items", ref("OipTensor")}}}}}};
  return out;
}

}  // namespace

std::string path_template(const std::string& pattern) {
  static const std::regex kName(R"(\(\[\^/\]\+\))");
  static const std::regex kId(R"(\(\\d\+\))");
  return std::regex_replace(std::regex_replace(pattern, kName, "{name}"), kId, "{id}");
}

Json openapi_document(const std::string& version) {
  Json paths = Json::object();
  for (const Operation& op : kOperations) {
    std::string method = op.method;
    for (auto& c : method) c = static_cast<char>(std::tolower(static_cast<unsigned char>(c)));
    paths[op.path][method] = operation(op);
  }
  const Json error_response = {{"description", "an error, in the one error shape"},
                               {"content", json_content("Error")}};
  const Json oip_error_response = {{"description", "an Open Inference Protocol error"},
                                   {"content", json_content("OipError")}};
  return {{"openapi", "3.0.3"},
          {"info",
           {{"title", "grasp-server"},
            {"version", version},
            {"description",
             "Grasp-type recognition leveraging object affordance: p(g|i,o) ∝ "
             "p(g|i)·p(g|o)/p(g)."}}},
          {"paths", paths},
          {"components",
           {{"schemas", schemas()},
            {"responses", {{"Error", error_response}, {"OipError", oip_error_response}}},
            {"securitySchemes",
             {{"bearer", {{"type", "http"}, {"scheme", "bearer"}}},
              {"basic", {{"type", "http"}, {"scheme", "basic"}}}}}}}};
}

void get_openapi(Context&, const httplib::Request&, httplib::Response& response) {
  static const std::string document = dump(openapi_document(GRASP_SERVER_VERSION));
  response.status = 200;
  response.set_content(document, "application/json");
}

}  // namespace grasp::api
