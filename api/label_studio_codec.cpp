#include "label_studio_codec.h"

#include <cstdint>

#include "error.h"
#include "http_errors.h"
#include "label_config.h"

namespace grasp::api {
namespace {

[[noreturn]] void bad(const std::string& message) {
  throw Error(ErrorCode::kInvalidInput, message);
}

// The task data's text `field`, empty when absent; when it is not text, empty and `problem` says
// so (unless it already holds a problem).
std::string text_of(const Json& data, const std::string& field, std::string& problem) {
  if (!data.is_object() || !data.contains(field) || data[field].is_null()) return "";
  if (!data[field].is_string()) {
    if (problem.empty()) problem = "task data \"" + field + "\" must be a string";
    return "";
  }
  return data[field].get<std::string>();
}

// A Label Studio id: a whole number that fits in 64 signed bits (2^63 would wrap to a negative
// one, which would then name another task in a URL); invalid_input naming `what` otherwise.
std::int64_t id_value(const Json& id, const std::string& what) {
  if (!id.is_number_integer() ||
      (id.is_number_unsigned() &&
       id.get<std::uint64_t>() > static_cast<std::uint64_t>(INT64_MAX))) {
    bad(what + " needs an integer \"id\" below 2^63");
  }
  return id.get<std::int64_t>();
}

// A task as far as it can be read: what is wrong with its data is its `problem`, so that one
// task of a batch cannot cost the others their predictions.
LabelStudioTask task_of(const Json& task, const LabelConfig& config,
                        const std::string& object_field) {
  LabelStudioTask out;
  if (!task.is_object()) {
    out.problem = "a task must be a JSON object";
    return out;
  }
  if (task.contains("id") && task["id"].is_number_integer()) {
    try {
      out.id = id_value(task["id"], "a task");
    } catch (const Error& e) {
      out.problem = e.what();
    }
  }
  const Json data = task.value("data", Json::object());
  out.image_url = text_of(data, config.image_field, out.problem);
  out.object = text_of(data, object_field, out.problem);
  return out;
}

std::int64_t id_of(const Json& annotation) {
  if (!annotation.is_object() || !annotation.contains("id")) {
    bad("the webhook's annotation needs an integer \"id\"");
  }
  return id_value(annotation["id"], "the webhook's annotation");
}

// The first choice of the config's <Choices> result, else of the first choices result.
std::optional<std::string> chosen(const Json& annotation, const LabelConfig& config) {
  std::optional<std::string> first;
  for (const auto& result : annotation.value("result", Json::array())) {
    if (!result.is_object() || result.value("type", "") != "choices") continue;
    const Json choices = result.value("value", Json::object()).value("choices", Json::array());
    if (choices.empty() || !choices[0].is_string()) continue;
    if (result.value("from_name", "") == config.from_name) return choices[0].get<std::string>();
    if (!first) first = choices[0].get<std::string>();
  }
  return first;
}

std::string subject_of(const Json& annotation) {
  const Json by = annotation.value("completed_by", Json());
  if (by.is_number_integer()) return "label-studio-user-" + std::to_string(by.get<long long>());
  if (by.is_object() && by.contains("email") && by["email"].is_string()) {
    return by["email"].get<std::string>().substr(0, 100);
  }
  return "label-studio";
}

LabelStudioAnnotation annotation_of(const Json& annotation, const Json& task,
                                    const LabelConfig& config, const std::string& object_field) {
  LabelStudioAnnotation out;
  out.id = id_of(annotation);
  if (!annotation.value("was_cancelled", false)) out.choice = chosen(annotation, config);
  out.subject = subject_of(annotation);
  out.task = task_of(task.is_object() ? task : Json::object(), config, object_field);
  if (!out.task.problem.empty()) bad(out.task.problem);  // a webhook's event is taken whole
  return out;
}

// The task an annotation of a bulk delivery belongs to: by its "task" id, else by position.
Json task_for(const Json& annotation, const Json& tasks, std::size_t index) {
  if (annotation.contains("task") && annotation["task"].is_number_integer()) {
    for (const auto& task : tasks) {
      if (task.is_object() && task.value("id", Json()) == annotation["task"]) return task;
    }
  }
  return index < tasks.size() ? tasks[index] : Json::object();
}

}  // namespace

LabelConfig decode_ls_config(const Json& body) {
  const Json project = body.value("project", Json());
  std::string config;
  for (const char* key : {"label_config", "schema"}) {
    if (body.contains(key) && !body[key].is_string() && !body[key].is_null()) {
      bad(std::string("\"") + key + "\" must be the label config's XML, as text");
    }
    if (body.contains(key) && body[key].is_string()) config = body[key].get<std::string>();
    if (!config.empty()) break;
  }
  if (config.empty() && project.is_object() && project.contains("label_config") &&
      project["label_config"].is_string()) {
    config = project["label_config"].get<std::string>();
  }
  return parse_label_config(config);
}

LabelStudioPredict decode_ls_predict(const Json& body, const std::string& object_field) {
  const Json tasks = body.value("tasks", Json());
  if (!tasks.is_array() && !tasks.is_object()) bad("send {\"tasks\": [...]}");
  LabelStudioPredict out{decode_ls_config(body), {}};
  if (tasks.is_object()) {
    out.tasks.push_back(task_of(tasks, out.config, object_field));
  } else {
    for (const auto& task : tasks) out.tasks.push_back(task_of(task, out.config, object_field));
  }
  return out;
}

LabelStudioEvent decode_ls_webhook(const Json& body, const std::string& object_field) {
  const std::string action = body.value("action", "");
  LabelStudioEvent out;
  if (action == "ANNOTATION_CREATED" || action == "ANNOTATION_UPDATED" ||
      action == "ANNOTATIONS_CREATED") {
    const LabelConfig config = decode_ls_config(body);
    out.kind = LabelStudioEvent::Kind::kUpsert;
    const Json annotations = body.value("annotation", Json());
    const Json tasks = body.value("task", Json());
    if (annotations.is_array()) {
      const Json task_list = tasks.is_array() ? tasks : Json::array({tasks});
      for (std::size_t i = 0; i < annotations.size(); ++i) {
        const Json task = task_for(annotations[i], task_list, i);
        out.annotations.push_back(annotation_of(annotations[i], task, config, object_field));
      }
    } else {
      out.annotations.push_back(annotation_of(annotations, tasks, config, object_field));
    }
  } else if (action == "ANNOTATION_DELETED" || action == "ANNOTATIONS_DELETED") {
    out.kind = LabelStudioEvent::Kind::kRemove;
    for (const char* key : {"annotation", "annotations"}) {
      if (!body.contains(key)) continue;
      if (body[key].is_array()) {
        for (const auto& a : body[key]) out.removed.push_back(id_of(a));
      } else {
        out.removed.push_back(id_of(body[key]));
      }
    }
  } else if (action == "START_TRAINING") {
    out.kind = LabelStudioEvent::Kind::kTrain;
  }
  return out;
}

Json encode_ls_setup(const SetupResult& setup) {
  return {{"model_version", setup.model_version}, {"unknown_choices", setup.unknown_choices}};
}

Json encode_ls_predictions(const LabelConfig& config, const PredictionBatch& batch) {
  Json results = Json::array();
  for (const auto& task : batch.tasks) {
    Json result = Json::array();
    if (task.choice) {
      result.push_back({{"from_name", config.from_name},
                        {"to_name", config.to_name},
                        {"type", "choices"},
                        {"value", {{"choices", {*task.choice}}}},
                        {"score", task.score}});
    }
    results.push_back(
        {{"model_version", batch.model_version}, {"score", task.score}, {"result", result}});
  }
  return {{"results", results}, {"model_version", batch.model_version}};
}

Json encode_ls_training(const TrainingStatus& status) {
  return {
      {"status", "ok"}, {"job", status.started_at}, {"training", encode_training_status(status)}};
}

Json encode_ls_event(const std::string& action, const LabelStudioEvent& event,
                     const EventOutcome& outcome) {
  Json out;
  switch (event.kind) {
    case LabelStudioEvent::Kind::kUpsert: {
      Json each = Json::array();
      std::string status;
      for (std::size_t i = 0; i < outcome.synced.size(); ++i) {
        const SyncOutcome& synced = outcome.synced[i];
        const std::string name = to_string(synced.status);
        status = i == 0 || status == name ? name : "mixed";
        each.push_back({{"label_studio_annotation", event.annotations[i].id},
                        {"status", name},
                        {"annotation", synced.annotation ? Json(*synced.annotation) : Json()}});
      }
      out = {{"status", status.empty() ? "unchanged" : status}, {"results", each}};
      if (outcome.synced.size() == 1) out["annotation"] = each[0]["annotation"];
      break;
    }
    case LabelStudioEvent::Kind::kRemove:
      out = {{"status", outcome.removed ? "deleted" : "unchanged"}, {"removed", outcome.removed}};
      break;
    case LabelStudioEvent::Kind::kTrain:
      out = encode_ls_training(*outcome.training);
      break;
    case LabelStudioEvent::Kind::kIgnored:
      out = {{"status", "ignored"}};
      break;
  }
  out["action"] = bounded_message(action);  // the client's own text, echoed
  return out;
}

}  // namespace grasp::api
