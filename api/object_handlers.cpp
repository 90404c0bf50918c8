#include <algorithm>
#include <cstdint>
#include <vector>

#include "error.h"
#include "handlers.h"
#include "http_util.h"

namespace grasp::api {
namespace {

// The {name} of /v1/objects/{name}..., URL-decoded by httplib before matching.
std::string object_name(const httplib::Request& request) { return request.matches[1].str(); }
// The {task} of /v1/objects/{name}/tasks/{task}...
std::string task_name(const httplib::Request& request) { return request.matches[2].str(); }

AffordanceKind kind_of(const httplib::Request& request) {
  const std::string text = query_or(request, "affordance", "varied");
  if (auto kind = parse_affordance_kind(text)) return *kind;
  throw Error(ErrorCode::kInvalidInput, "affordance must be \"varied\" or \"uniform\"");
}

void send_object(httplib::Response& response, int status, const ObjectAffordance& object) {
  response.set_header("ETag", etag(object.revision));
  send_json(response, status, encode_object(object));
}

void send_write(httplib::Response& response, const WriteResult& result) {
  if (result.created)
    response.set_header("Location", "/v1/objects/" + encode_path_segment(result.object.name));
  send_object(response, result.created ? 201 : 200, result.object);
}

void send_task(httplib::Response& response, int status, const ObjectAffordance& object,
               const TaskAffordance& task) {
  response.set_header("ETag", etag(task.revision));
  send_json(response, status, encode_task(object, task));
}

void send_task_write(httplib::Response& response, const TaskWriteResult& result) {
  if (result.created) {
    response.set_header("Location", "/v1/objects/" + encode_path_segment(result.object.name) +
                                        "/tasks/" + encode_path_segment(result.task.name));
  }
  send_task(response, result.created ? 201 : 200, result.object, result.task);
}

}  // namespace

void list_objects(Context& context, const httplib::Request& request, httplib::Response& response) {
  const std::int64_t revision = context.affordances.revision();
  if (none_match(request, revision)) {
    response.status = 304;
    response.set_header("ETag", etag(revision));
    return;
  }
  // Every object unless a page is asked for (a table of many thousands is better read in pages).
  const std::vector<ObjectAffordance> all = context.affordances.list();
  const auto limit = query_count(request, "limit");
  const std::uint64_t asked_offset = query_count(request, "offset").value_or(0);
  const std::size_t offset = std::min<std::uint64_t>(asked_offset, all.size());
  const std::size_t end =
      limit ? offset + std::min<std::uint64_t>(*limit, all.size() - offset) : all.size();
  Json objects = Json::array();
  for (std::size_t i = offset; i < end; ++i) objects.push_back(encode_object_summary(all[i]));
  response.set_header("ETag", etag(revision));
  Json body = {{"revision", revision}, {"count", all.size()}, {"objects", std::move(objects)}};
  if (limit) body["limit"] = *limit;
  if (limit || asked_offset > 0) body["offset"] = asked_offset;
  send_json(response, 200, body);
}

void get_object(Context& context, const httplib::Request& request, httplib::Response& response) {
  const ObjectAffordance object = context.affordances.get(object_name(request));
  if (none_match(request, object.revision)) {
    response.status = 304;
    response.set_header("ETag", etag(object.revision));
    return;
  }
  send_object(response, 200, object);
}

void put_object(Context& context, const httplib::Request& request, httplib::Response& response) {
  const ObjectEdit edit = decode_object_edit(object_name(request), parse_json_object(request.body));
  send_write(response, context.affordances.put(edit, precondition_of(request)));
}

void delete_object(Context& context, const httplib::Request& request, httplib::Response& response) {
  context.affordances.remove(object_name(request), precondition_of(request));
  response.status = 204;
}

void post_observations(Context& context, const httplib::Request& request,
                       httplib::Response& response) {
  const auto observations = decode_observations(parse_json_object(request.body));
  send_write(response, context.affordances.add_observations(object_name(request), observations,
                                                            precondition_of(request)));
}

void get_affordance_csv(Context& context, const httplib::Request& request,
                        httplib::Response& response) {
  // Decoded first: an error must not go out with the download's headers.
  const AffordanceKind kind = kind_of(request);
  const std::string layout = query_choice(request, "layout");
  const std::int64_t revision = context.affordances.revision();
  response.set_header("ETag", etag(revision));
  if (none_match(request, revision)) {
    response.status = 304;
    return;
  }
  response.status = 200;
  response.set_header("Content-Disposition", "attachment; filename=\"affordances.csv\"");
  response.set_content(context.affordances.export_csv(kind, layout == "tasks"), "text/csv");
}

void put_affordance_csv(Context& context, const httplib::Request& request,
                        httplib::Response& response) {
  // Text of any kind is read as CSV (curl's --data-binary sends a form type by default); a JSON,
  // form or image body is not a CSV file sent by mistake for one.
  const std::string type = request.get_header_value("Content-Type");
  for (const char* other : {"application/json", "multipart/", "image/", "video/"}) {
    if (type.rfind(other, 0) == 0) {
      throw Error(ErrorCode::kUnsupportedMedia,
                  content_type_phrase(request) + " is not a CSV file; send it as text/csv");
    }
  }
  const std::string replace = query_choice(request, "replace");
  const ImportSummary summary =
      context.affordances.import_csv(request.body, replace == "true", precondition_of(request));
  send_json(response, 200,
            {{"imported_objects", summary.objects},
             {"imported_tasks", summary.tasks},
             {"grasp_types", summary.grasp_types},
             {"replaced", replace == "true"},
             {"revision", summary.revision}});
}

void get_task(Context& context, const httplib::Request& request, httplib::Response& response) {
  const auto [object, task] =
      context.affordances.get_task(object_name(request), task_name(request));
  if (none_match(request, task.revision)) {
    response.status = 304;
    response.set_header("ETag", etag(task.revision));
    return;
  }
  send_task(response, 200, object, task);
}

void put_task(Context& context, const httplib::Request& request, httplib::Response& response) {
  const TaskEdit edit =
      decode_task_edit(object_name(request), task_name(request), parse_json_object(request.body));
  send_task_write(response, context.affordances.put_task(edit, precondition_of(request)));
}

void delete_task(Context& context, const httplib::Request& request, httplib::Response& response) {
  context.affordances.remove_task(object_name(request), task_name(request),
                                  precondition_of(request));
  response.status = 204;
}

void post_task_observations(Context& context, const httplib::Request& request,
                            httplib::Response& response) {
  const auto observations = decode_observations(parse_json_object(request.body));
  send_task_write(
      response, context.affordances.add_task_observations(object_name(request), task_name(request),
                                                          observations, precondition_of(request)));
}

}  // namespace grasp::api
