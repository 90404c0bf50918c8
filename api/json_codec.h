#pragma once

#include <nlohmann/json.hpp>
#include <string>
#include <vector>

#include "affordance_service.h"
#include "annotation.h"
#include "evaluation.h"
#include "prior_service.h"
#include "recognition_service.h"
#include "training_service.h"

namespace grasp::api {

using Json = nlohmann::ordered_json;

Json encode_recognition(const Recognition& recognition);
Json encode_object(const ObjectAffordance& object);          // the full object
Json encode_object_summary(const ObjectAffordance& object);  // a row of the list
// One task of an object: GET/PUT /v1/objects/{name}/tasks/{task}.
Json encode_task(const ObjectAffordance& object, const TaskAffordance& task);
// What an instruction names: POST /v1/instructions/parse, and a recognition's "instruction".
Json encode_instruction(const InstructionParse& parse);
Json encode_grasp_types();
Json encode_model(const ModelInfo& info);
Json encode_model(const ServingModel& model);  // with its fingerprint
Json encode_annotation(const Annotation& annotation);
Json encode_training_status(const TrainingStatus& status);
Json encode_evaluation(const EvaluationReport& report);
Json encode_prior(const PriorView& prior);

constexpr std::size_t kMaxJsonDepth = 32;      // nesting of objects and arrays
constexpr std::size_t kMaxJsonFields = 10000;  // values in the whole body

// Parses JSON text from a client, refused while parsing: invalid_input naming the problem, for
// nesting deeper than kMaxJsonDepth, or for a key given twice in one object (which of the two was
// meant cannot be told); too_large for more than kMaxJsonFields values. `what` names the text in
// the messages ("the body").
nlohmann::json parse_json_limited(const std::string& text, const std::string& what);
// parse_json_limited for a request body, which must be an object.
nlohmann::json parse_json_object(const std::string& body);
// The library's reason for `e` (line and column, or the type it met), without its error id.
std::string json_error_reason(const nlohmann::json::exception& e);

// PUT /v1/objects/{name}: {"counts": {...}} and/or {"affordance": {...} | null}, "aliases",
// "name" (a rename). Unknown fields are an error, so a typo never passes silently.
ObjectEdit decode_object_edit(const std::string& name, const nlohmann::json& body);

// PUT /v1/objects/{name}/tasks/{task}: {"counts": {...}} and/or {"affordance": {...} | null};
// unknown fields are an error.
TaskEdit decode_task_edit(const std::string& object, const std::string& task,
                          const nlohmann::json& body);

// {"prior": {"grasp": p, ...}}: the values of an explicit p(g).
NamedValues decode_prior(const nlohmann::json& body);

// POST .../observations: {"grasp": "...", "count": N} or {"observations": [...]}.
std::vector<Observation> decode_observations(const nlohmann::json& body);

// The response body as UTF-8 text, replacing invalid sequences from client input.
std::string dump(const Json& json);

}  // namespace grasp::api
