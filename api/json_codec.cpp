#include "json_codec.h"

#include <cmath>
#include <set>
#include <string>
#include <string_view>
#include <vector>

#include "error.h"
#include "grasp_taxonomy.h"

namespace grasp::api {
namespace {

using nlohmann::json;

Json distribution(const std::vector<std::string>& labels, const Probabilities& p) {
  Json out = Json::object();
  for (std::size_t i = 0; i < labels.size(); ++i) out[labels[i]] = p[i];
  return out;
}

Json distribution(const GraspDistribution& values) {
  Json out = Json::object();
  // Taxonomy order, the same for every object, so tables line up.
  for (const auto& type : grasp_taxonomy()) {
    auto it = values.find(std::string(type.id));
    if (it != values.end()) out[it->first] = it->second;
  }
  return out;
}

Json timings(const StageTimings& stages) {
  Json out = Json::object();
  for (const auto& [stage, ms] : stages) out[stage] = ms;
  return out;
}

Json points(const std::vector<Point3>& points) {
  Json out = Json::array();
  for (const auto& p : points) out.push_back({p.x, p.y, p.z});
  return out;
}

Json encode_hand(const HandObservation& hand) {
  return {
      {"box",
       {{"x", hand.box.x},
        {"y", hand.box.y},
        {"width", hand.box.width},
        {"height", hand.box.height}}},
      {"score", hand.score},
      {"quality", hand.quality ? Json(*hand.quality) : Json(nullptr)},
      {"handedness", hand.handedness},
      {"handedness_score", hand.handedness_score},
      {"landmarks", points(hand.landmarks)},
      {"world_landmarks", points(hand.world_landmarks)},
      {"hands_found", hand.hands_found},
      {"selection", hand.selection},
  };
}

[[noreturn]] void bad(const std::string& message) {
  throw Error(ErrorCode::kInvalidInput, message);
}

NamedValues named_values(const json& value, const std::string& field) {
  if (!value.is_object()) bad("\"" + field + "\" must be an object mapping grasp type to number");
  NamedValues out;
  for (const auto& [grasp, number] : value.items()) {
    if (!number.is_number()) bad("\"" + field + "\"." + grasp + " must be a number");
    out.emplace_back(grasp, number.get<double>());
  }
  return out;
}

std::string text_field(const json& value, const std::string& field) {
  if (!value.is_string()) bad("\"" + field + "\" must be a string");
  return value.get<std::string>();
}

Observation observation(const json& value) {
  if (!value.is_object()) bad("an observation must be an object {\"grasp\": ..., \"count\": ...}");
  for (const auto& [key, unused] : value.items()) {
    if (key != "grasp" && key != "count") bad("unknown field \"" + key + "\" in an observation");
  }
  if (!value.contains("grasp")) bad("an observation needs \"grasp\"");
  Observation out;
  out.grasp = text_field(value["grasp"], "grasp");
  if (value.contains("count")) {
    if (!value["count"].is_number()) bad("\"count\" must be a number");
    out.count = value["count"].get<double>();
  }
  return out;
}

}  // namespace

std::string dump(const Json& json) {
  return json.dump(-1, ' ', false, nlohmann::json::error_handler_t::replace);
}

Json encode_recognition(const Recognition& r) {
  const ModelInfo& info = r.model->info();
  const std::string& best = info.labels[r.best];
  const GraspType* type = find_grasp_type(best);
  Json out;
  out["grasp"] = best;
  out["grasp_name"] = type ? std::string(type->display_name) : best;
  out["probability"] = r.fused[r.best];
  out["fused"] = distribution(info.labels, r.fused);
  out["classifier"] = distribution(info.labels, r.classifier);
  out["affordance"] = distribution(info.labels, r.affordance);
  out["prior"] = distribution(info.labels, r.prior);
  out["object"] = {{"query", r.object.query},
                   {"name", r.object.name ? Json(*r.object.name) : Json(nullptr)},
                   {"known", r.object.known},
                   {"method", to_string(r.object.method)},
                   {"path", r.object.path},
                   {"distance", r.object.distance},
                   {"alternatives", r.object.alternatives},
                   {"reason", r.object.reason}};
  out["task"] = r.task.empty() ? Json(nullptr) : Json(r.task);
  out["affordance_source"] = {
      {"object", r.affordance_used && r.object.name ? Json(*r.object.name) : Json(nullptr)},
      {"task", r.affordance_task ? Json(*r.affordance_task) : Json(nullptr)}};
  out["instruction"] = r.instruction ? encode_instruction(*r.instruction) : Json(nullptr);
  out["affordance_used"] = r.affordance_used;
  out["affordance_conflict"] = r.affordance_conflict;
  out["notes"] = r.notes;
  out["hand"] = r.hand ? encode_hand(*r.hand) : Json(nullptr);
  Json others = Json::array();
  for (const OtherHandRecognition& other : r.other_hands) {
    Json hand = encode_hand(other.hand);
    hand["grasp"] = info.labels[other.best];
    hand["probability"] = other.fused[other.best];
    hand["classifier"] = distribution(info.labels, other.classifier);
    hand["fused"] = distribution(info.labels, other.fused);
    others.push_back(std::move(hand));
  }
  out["other_hands"] = std::move(others);
  out["model"] = {{"name", info.name}, {"kind", info.kind}, {"version", info.version}};
  out["timings_ms"] = timings(r.timings);
  Json runs = Json::object();
  for (const auto& [network, count] : r.network_runs) runs[network] = count;
  out["network_runs"] = runs;
  return out;
}

double total(const GraspDistribution& counts) {
  double sum = 0.0;
  for (const auto& [grasp, count] : counts) sum += count;
  return sum;
}

namespace {

Json encode_mention(const InstructionObject& mention) {
  const ObjectResolution& r = mention.resolved;
  return {{"name", r.name ? Json(*r.name) : Json(nullptr)},
          {"phrase", mention.phrase},
          {"words", mention.words},
          {"role", mention.role},
          {"method", to_string(r.method)},
          {"path", r.path},
          {"reason", r.reason}};
}

}  // namespace

Json encode_instruction(const InstructionParse& parse) {
  Json alternatives = Json::array();
  for (const auto& other : parse.alternatives) alternatives.push_back(encode_mention(other));
  return {{"instruction", parse.instruction},
          {"object", parse.object ? encode_mention(*parse.object) : Json(nullptr)},
          {"task", parse.task ? Json(*parse.task) : Json(nullptr)},
          {"task_words", parse.task ? Json(parse.task_words) : Json(nullptr)},
          {"task_path", parse.task_path},
          {"alternatives", alternatives},
          {"evidence", parse.evidence}};
}

Json encode_object_summary(const ObjectAffordance& object) {
  Json tasks = Json::array();
  for (const TaskAffordance& task : object.tasks) tasks.push_back(task.name);
  return {{"name", object.name},
          {"aliases", object.aliases},
          {"affordance", distribution(affordance_of(object, AffordanceKind::kVaried))},
          {"source", affordance_source(object)},
          {"revision", object.revision},
          {"tasks", tasks}};
}

namespace {

Json task_body(const TaskAffordance& task) {
  return {{"task", task.name},
          {"affordance", distribution(affordance_of(task, AffordanceKind::kVaried))},
          {"uniform", distribution(affordance_of(task, AffordanceKind::kUniform))},
          {"source", affordance_source(task)},
          {"counts", distribution(task.counts)},
          {"observations", total(task.counts)},
          {"distribution", task.distribution ? distribution(*task.distribution) : Json(nullptr)},
          {"revision", task.revision}};
}

}  // namespace

Json encode_task(const ObjectAffordance& object, const TaskAffordance& task) {
  Json out = {{"object", object.name}};
  out.update(task_body(task));
  return out;
}

Json encode_object(const ObjectAffordance& object) {
  Json out = encode_object_summary(object);
  out["uniform"] = distribution(affordance_of(object, AffordanceKind::kUniform));
  out["counts"] = distribution(object.counts);
  out["observations"] = total(object.counts);
  out["distribution"] = object.distribution ? distribution(*object.distribution) : Json(nullptr);
  Json tasks = Json::array();
  for (const TaskAffordance& task : object.tasks) tasks.push_back(task_body(task));
  out["task_affordances"] = tasks;
  return out;
}

Json encode_grasp_types() {
  Json types = Json::array();
  for (const auto& type : grasp_taxonomy()) {
    Json aliases = Json::array();
    for (auto alias : grasp_aliases(type)) aliases.push_back(std::string(alias));
    types.push_back({{"id", std::string(type.id)},
                     {"name", std::string(type.display_name)},
                     {"feix_number", type.feix_number},
                     {"power", to_string(type.power)},
                     {"opposition", to_string(type.opposition)},
                     {"thumb", to_string(type.thumb)},
                     {"aliases", aliases}});
  }
  return {{"count", types.size()}, {"grasp_types", types}};
}

Json encode_model(const ServingModel& model) {
  Json out = encode_model(model.info());
  out["fingerprint"] = model.fingerprint;
  return out;
}

Json encode_model(const ModelInfo& info) {
  Json details = Json::object();
  for (const auto& [key, value] : info.details) details[key] = value;
  return {{"name", info.name},
          {"kind", info.kind},
          {"version", info.version},
          {"description", info.description},
          {"licence", info.licence},
          {"labels", info.labels},
          {"prior", distribution(info.labels, info.prior)},
          {"details", details}};
}

Json encode_annotation(const Annotation& a) {
  return {{"id", a.id},
          {"object", a.object},
          {"grasp", a.grasp},
          {"subject", a.subject},
          {"source", a.source},
          {"purpose", to_string(a.purpose)},
          {"task", a.task.empty() ? Json(nullptr) : Json(a.task)},
          {"image_sha256", a.image_sha256},
          {"image_stored", a.image.has_value()},
          {"created_at", a.created_at},
          {"feature_model", a.feature_model},
          {"features", a.features.size()},
          {"mirrored", !a.mirrored_features.empty()},
          {"classifier", distribution(a.classifier)}};
}

Json encode_training_status(const TrainingStatus& status) {
  Json out = {{"state", to_string(status.state)},
              {"stage", status.stage},
              {"progress", status.progress},
              {"started_at", status.started_at},
              {"error", status.error.empty() ? Json(nullptr) : Json(status.error)}};
  if (status.result) {
    const TrainingResult& r = *status.result;
    out["result"] = {{"accepted", r.accepted},
                     {"reason", r.reason},
                     {"version", r.accepted ? Json(r.version) : Json(nullptr)},
                     {"labels", r.labels},
                     {"examples", r.examples},
                     {"mirrored_examples", r.mirrored_examples},
                     {"held_out", r.held_out},
                     {"served_examples", r.accepted ? Json(r.served_examples) : Json(nullptr)},
                     {"l2", r.l2},
                     {"cv_accuracy", r.cv_accuracy},
                     {"cv_log_loss", r.cv_log_loss},
                     {"temperature", r.temperature},
                     {"held_out_accuracy", r.held_out_accuracy},
                     {"current_accuracy", r.current_accuracy}};
  } else {
    out["result"] = nullptr;
  }
  return out;
}

namespace {

// JSON has no NaN: an undefined precision or recall is null (the table prints NaN).
Json number_or_null(double value) { return std::isnan(value) ? Json(nullptr) : Json(value); }

Json encode_method(const MethodReport& method) {
  Json per_label = Json::array();
  for (const auto& stats : method.per_label) {
    per_label.push_back({{"grasp", stats.label},
                         {"precision", number_or_null(stats.precision)},
                         {"recall", number_or_null(stats.recall)},
                         {"support", stats.support},
                         {"predicted", stats.predicted}});
  }
  return {{"accuracy", method.accuracy}, {"per_grasp", per_label}, {"confusion", method.confusion}};
}

}  // namespace

Json encode_evaluation(const EvaluationReport& report) {
  return {{"samples", report.samples},
          {"without_affordance", report.without_affordance},
          {"labels", report.labels},
          {"classifier", encode_method(report.classifier)},
          {"affordance", encode_method(report.affordance)},
          {"fused", encode_method(report.fused)},
          {"table", format_report(report)},
          {"notes", report.notes}};
}

namespace {

const char* prior_source_name(PriorSource source) {
  switch (source) {
    case PriorSource::kModel:
      return "model";
    case PriorSource::kExplicit:
      return "explicit";
    case PriorSource::kAnnotations:
      return "annotations";
  }
  return "model";
}

}  // namespace

Json encode_prior(const PriorView& prior) {
  return {{"model", prior.model},
          {"source", prior_source_name(prior.source)},
          {"annotations", prior.annotations},
          {"prior", distribution(prior.labels, prior.prior)},
          {"model_prior", distribution(prior.labels, prior.model_prior)}};
}

NamedValues decode_prior(const json& body) {
  if (!body.contains("prior")) bad("send {\"prior\": {\"grasp\": p, ...}}");
  return named_values(body["prior"], "prior");
}

std::string json_error_reason(const nlohmann::json::exception& e) {
  // The reason names the line and column, or the type met; the "[json.exception.parse_error.101] "
  // before it is for the library's own readers, not ours.
  std::string_view reason = e.what();
  if (!reason.empty() && reason.front() == '[') {
    const std::size_t end = reason.find("] ");
    if (end != std::string_view::npos) reason.remove_prefix(end + 2);
  }
  return std::string(reason);
}

nlohmann::json parse_json_limited(const std::string& text, const std::string& what) {
  try {
    std::size_t fields = 0;
    std::vector<std::set<std::string>> keys;  // of each object open, the innermost last
    // Refused while parsing, before a hostile body is built: nesting, the number of values, and
    // a repeated key (the library would keep the last silently).
    const json::parser_callback_t limit = [&](int depth, json::parse_event_t event, json& parsed) {
      // `depth` is the containers open around the event, the one it opens not yet counted.
      if (depth >= static_cast<int>(kMaxJsonDepth)) {
        throw Error(ErrorCode::kInvalidInput,
                    "the JSON nests deeper than " + std::to_string(kMaxJsonDepth) + " levels");
      }
      switch (event) {
        case json::parse_event_t::value:
          if (++fields > kMaxJsonFields) {
            throw Error(ErrorCode::kTooLarge,
                        "the JSON has more than " + std::to_string(kMaxJsonFields) + " values");
          }
          break;
        case json::parse_event_t::object_start:
          keys.emplace_back();
          break;
        case json::parse_event_t::object_end:
          keys.pop_back();
          break;
        case json::parse_event_t::key:
          if (!keys.back().insert(parsed.get<std::string>()).second) {
            bad(what + " gives \"" + parsed.get<std::string>() +
                "\" twice in one object; give each key once");
          }
          break;
        default:
          break;
      }
      return true;
    };
    return json::parse(text, limit);
  } catch (const json::exception& e) {  // parse_error, or out_of_range for 1e999
    bad(what + " is not valid JSON: " + json_error_reason(e));
  }
}

nlohmann::json parse_json_object(const std::string& body) {
  if (body.empty()) bad("the request body is empty; send a JSON object");
  json value = parse_json_limited(body, "the body");
  if (!value.is_object()) bad("the body must be a JSON object");
  return value;
}

ObjectEdit decode_object_edit(const std::string& name, const json& body) {
  static const std::set<std::string> kFields = {"name", "aliases", "counts", "affordance"};
  for (const auto& [key, unused] : body.items()) {
    if (kFields.count(key) == 0) {
      bad("unknown field \"" + key + "\" (known: name, aliases, counts, affordance)");
    }
  }
  ObjectEdit edit;
  edit.name = name;
  if (body.contains("name")) edit.rename_to = text_field(body["name"], "name");
  if (body.contains("aliases")) {
    if (!body["aliases"].is_array()) bad("\"aliases\" must be a list of strings");
    edit.aliases.emplace();
    for (const auto& alias : body["aliases"]) edit.aliases->push_back(text_field(alias, "aliases"));
  }
  if (body.contains("counts")) edit.counts = named_values(body["counts"], "counts");
  if (body.contains("affordance")) {
    edit.distribution.emplace();
    if (!body["affordance"].is_null()) {
      *edit.distribution = named_values(body["affordance"], "affordance");
    }
  }
  if (!edit.rename_to && !edit.aliases && !edit.counts && !edit.distribution) {
    bad("nothing to change: send \"counts\", \"affordance\", \"aliases\" or \"name\"");
  }
  return edit;
}

TaskEdit decode_task_edit(const std::string& object, const std::string& task, const json& body) {
  for (const auto& [key, unused] : body.items()) {
    if (key != "counts" && key != "affordance") {
      bad("unknown field \"" + key + "\" (known: counts, affordance)");
    }
  }
  TaskEdit edit;
  edit.object = object;
  edit.task = task;
  if (body.contains("counts")) edit.counts = named_values(body["counts"], "counts");
  if (body.contains("affordance")) {
    edit.distribution.emplace();
    if (!body["affordance"].is_null()) {
      *edit.distribution = named_values(body["affordance"], "affordance");
    }
  }
  if (!edit.counts && !edit.distribution)
    bad("nothing to change: send \"counts\" or \"affordance\"");
  return edit;
}

std::vector<Observation> decode_observations(const json& body) {
  std::vector<Observation> out;
  if (body.contains("observations")) {
    if (body.size() != 1) bad("send either \"observations\" or one \"grasp\" with \"count\"");
    if (!body["observations"].is_array()) bad("\"observations\" must be a list");
    for (const auto& item : body["observations"]) out.push_back(observation(item));
  } else {
    out.push_back(observation(body));
  }
  return out;
}

}  // namespace grasp::api
