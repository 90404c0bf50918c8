// Label Studio's ML backend protocol under /ls: predictions for pre-annotation, and its webhooks
// turning annotations made in Label Studio into ours. Each Label Studio annotation is stored with
// the source "label-studio:<its id>", the map from its id to ours, so a webhook delivered twice
// finds what the first made and changes nothing.
#include <httplib.h>

#include <mutex>
#include <regex>

#include "base64.h"
#include "error.h"
#include "grasp_taxonomy.h"
#include "handlers.h"
#include "http_util.h"

namespace grasp::api {
namespace {

using nlohmann::json;

[[noreturn]] void bad(const std::string& message) {
  throw Error(ErrorCode::kInvalidInput, message);
}

std::string model_version(const Context& context) {
  auto model = context.recognition.model();
  if (!model) throw Error(ErrorCode::kUnavailable, "the model is still loading");
  // The model's files and the affordances both shape a prediction: either changing asks Label
  // Studio for fresh ones.
  return model->info().name + "@" + model->fingerprint() + "-r" +
         std::to_string(context.affordances.revision());
}

// One attribute of the first tag matching `tag` in a Label Studio label config.
std::optional<std::string> attribute(const std::string& config, const std::string& tag,
                                     const std::string& name) {
  std::smatch element;
  if (!std::regex_search(config, element, std::regex("<" + tag + "\\b[^>]*>"))) return std::nullopt;
  std::smatch value;
  const std::string text = element.str();
  if (!std::regex_search(text, value, std::regex("\\b" + name + "=\"([^\"]*)\""))) {
    return std::nullopt;
  }
  return value[1].str();
}

// Where the grasp choice goes: the <Choices> tag's name and toName, and the task field of the
// <Image> it points at. Defaults match the config in README.
struct LabelNames {
  std::string from_name = "grasp";
  std::string to_name = "image";
  std::string image_field = "image";
};

LabelNames label_names(const json& body) {
  LabelNames out;
  std::string config = body.value("label_config", body.value("schema", std::string()));
  // Webhooks carry the project, with its label config.
  const json project = body.value("project", json::object());
  if (config.empty() && project.is_object()) config = project.value("label_config", "");
  if (auto name = attribute(config, "Choices", "name")) out.from_name = *name;
  if (auto to = attribute(config, "Choices", "toName")) out.to_name = *to;
  if (auto value = attribute(config, "Image", "value"); value && value->size() > 1) {
    out.image_field = value->substr(1);  // "$image"
  }
  return out;
}

std::string text_of(const json& data, const std::string& field) {
  if (!data.is_object() || !data.contains(field)) return "";
  if (!data[field].is_string()) bad("task data \"" + field + "\" must be a string");
  return data[field].get<std::string>();
}

// The task's image: a data: URL, an absolute http(s) URL, or a path on Label Studio (/data/...)
// fetched with its token. The token goes only to the configured Label Studio.
std::string fetch_image(const Context& context, const std::string& url) {
  const LabelStudioOptions& ls = context.options.label_studio;
  if (url.rfind("data:", 0) == 0) return decode_base64(url);
  std::string absolute = url;
  if (!url.empty() && url[0] == '/') {
    if (ls.url.empty()) {
      bad("the task's image URL '" + url +
          "' is relative: start the server with "
          "--label-studio-url");
    }
    absolute = (ls.url.back() == '/' ? ls.url.substr(0, ls.url.size() - 1) : ls.url) + url;
  }
  static const std::regex kUrl(R"(^(https?://[^/]+)(/.*)?$)");
  std::smatch parts;
  if (!std::regex_match(absolute, parts, kUrl)) {
    bad("the task's image URL '" + url + "' is not http(s), data: or /data/...");
  }
  const std::string origin = parts[1].str();
  const std::string path = parts[2].matched ? parts[2].str() : "/";
  httplib::Client client(origin);
  client.set_connection_timeout(5);
  client.set_read_timeout(20);
  httplib::Headers headers;
  const std::string ls_origin =
      ls.url.empty()
          ? ""
          : std::string(ls.url).erase(ls.url.back() == '/' ? ls.url.size() - 1 : ls.url.size());
  if (!ls.token.empty() && (origin == ls_origin || ls_origin.rfind(origin + "/", 0) == 0)) {
    headers.emplace("Authorization", "Token " + ls.token);
  }
  auto result = client.Get(path.c_str(), headers);
  if (!result) {
    throw Error(ErrorCode::kUnavailable, "cannot fetch the task's image " + absolute + ": " +
                                             httplib::to_string(result.error()));
  }
  if (result->status != 200) {
    throw Error(ErrorCode::kUnavailable, "fetching the task's image " + absolute + " answered " +
                                             std::to_string(result->status));
  }
  if (result->body.size() > context.options.max_body_bytes) {
    throw Error(ErrorCode::kTooLarge, "the task's image is over the --max-body-mb limit");
  }
  return result->body;
}

std::string source_of(std::int64_t ls_annotation) {
  return "label-studio:" + std::to_string(ls_annotation);
}

std::vector<Annotation> stored(const Context& context, std::int64_t ls_annotation) {
  AnnotationFilter filter;
  filter.sources = {source_of(ls_annotation)};
  return context.annotations.list(filter);
}

std::int64_t id_of(const json& annotation) {
  if (!annotation.is_object() || !annotation.contains("id") ||
      !annotation["id"].is_number_integer()) {
    bad("the webhook's annotation needs an integer \"id\"");
  }
  return annotation["id"].get<std::int64_t>();
}

// The first choice of the first choices result, or nullopt when the annotation has none.
std::optional<std::string> chosen_grasp(const json& annotation) {
  for (const auto& result : annotation.value("result", json::array())) {
    if (result.value("type", "") != "choices") continue;
    const json choices = result.value("value", json::object()).value("choices", json::array());
    if (!choices.empty() && choices[0].is_string()) return choices[0].get<std::string>();
  }
  return std::nullopt;
}

std::string subject_of(const json& annotation) {
  const json by = annotation.value("completed_by", json());
  if (by.is_number_integer()) return "label-studio-user-" + std::to_string(by.get<long long>());
  if (by.is_object() && by.contains("email") && by["email"].is_string()) {
    return by["email"].get<std::string>().substr(0, 100);
  }
  return "label-studio";
}

// Serializes webhooks, so two deliveries of one event cannot both find nothing and both add.
std::mutex webhook_mutex;

json upsert(Context& context, const json& body) {
  const json annotation = body.value("annotation", json::object());
  const std::int64_t ls_id = id_of(annotation);
  const json data = body.value("task", json::object()).value("data", json::object());
  const std::vector<Annotation> existing = stored(context, ls_id);
  const std::optional<std::string> choice = chosen_grasp(annotation);
  const bool cancelled = annotation.value("was_cancelled", false);
  if (!choice || cancelled) {  // nothing chosen (any more): what we had goes
    for (const auto& a : existing) context.annotations.remove(a.id);
    return {{"status", existing.empty() ? "unchanged" : "deleted"}, {"annotation", nullptr}};
  }
  const std::string grasp = std::string(resolve_grasp_type(*choice).id);
  const std::string object = text_of(data, context.options.label_studio.object_field);
  const auto resolved = context.recognition.resolve_object(object).first.name;
  if (existing.size() == 1 && existing[0].grasp == grasp &&
      existing[0].object == resolved.value_or(object)) {
    return {{"status", "unchanged"}, {"annotation", existing[0].id}};
  }
  const std::string image = fetch_image(context, text_of(data, label_names(body).image_field));
  for (const auto& a : existing) context.annotations.remove(a.id);
  AnnotationRequest request;
  request.image = image;
  request.object = object;
  request.grasp = grasp;
  request.subject = subject_of(annotation);
  request.source = source_of(ls_id);
  request.keep_image = context.options.keep_images;
  const AnnotationResult added = context.annotations.add(request);
  return {{"status", existing.empty() ? "created" : "updated"},
          {"annotation", added.annotation.id}};
}

json remove(Context& context, const json& body) {
  std::vector<std::int64_t> ids;
  if (body.contains("annotation")) ids.push_back(id_of(body["annotation"]));
  for (const auto& a : body.value("annotations", json::array())) ids.push_back(id_of(a));
  std::size_t removed = 0;
  for (std::int64_t ls_id : ids) {
    for (const auto& a : stored(context, ls_id)) {
      context.annotations.remove(a.id);
      ++removed;
    }
  }
  return {{"status", removed ? "deleted" : "unchanged"}, {"removed", removed}};
}

}  // namespace

void ls_health(Context& context, const httplib::Request&, httplib::Response& response) {
  const bool ready = context.readiness().first == Readiness::kReady && context.recognition.model();
  send_json(response, ready ? 200 : 503,
            {{"status", ready ? "UP" : "LOADING"}, {"model_class", "grasp-server"}});
}

void ls_setup(Context& context, const httplib::Request&, httplib::Response& response) {
  send_json(response, 200, {{"model_version", model_version(context)}});
}

void ls_predict(Context& context, const httplib::Request& request, httplib::Response& response) {
  const json body = parse_json_object(request.body);
  if (!body.contains("tasks") || !body["tasks"].is_array()) bad("send {\"tasks\": [...]}");
  const LabelNames names = label_names(body);
  const std::string version = model_version(context);
  Json results = Json::array();
  for (const auto& task : body["tasks"]) {
    const json data = task.value("data", json::object());
    const std::string url = text_of(data, names.image_field);
    if (url.empty()) bad("a task has no \"" + names.image_field + "\" image URL in its data");
    const std::string image = fetch_image(context, url);
    RecognitionRequest one;
    one.image = image;
    one.object = text_of(data, context.options.label_studio.object_field);
    const Recognition r = context.recognition.recognize(one);
    const std::string& grasp = r.model->info().labels[r.best];
    results.push_back({{"model_version", version},
                       {"score", r.fused[r.best]},
                       {"result",
                        {{{"from_name", names.from_name},
                          {"to_name", names.to_name},
                          {"type", "choices"},
                          {"value", {{"choices", {grasp}}}},
                          {"score", r.fused[r.best]}}}}});
  }
  send_json(response, 200, {{"results", results}, {"model_version", version}});
}

void ls_webhook(Context& context, const httplib::Request& request, httplib::Response& response) {
  const json body = parse_json_object(request.body);
  const std::string action = body.value("action", "");
  std::lock_guard<std::mutex> lock(webhook_mutex);
  Json answer;
  if (action == "ANNOTATION_CREATED" || action == "ANNOTATION_UPDATED") {
    answer = upsert(context, body);
  } else if (action == "ANNOTATION_DELETED" || action == "ANNOTATIONS_DELETED") {
    answer = remove(context, body);
  } else {
    answer = {{"status", "ignored"}};
  }
  answer["action"] = action;
  send_json(response, 200, answer);
}

}  // namespace grasp::api
