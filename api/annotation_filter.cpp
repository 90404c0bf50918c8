#include "annotation_filter.h"

#include <algorithm>
#include <cstdlib>
#include <sstream>
#include <utility>

#include "error.h"
#include "http_util.h"
#include "name_key.h"

namespace grasp::api {
namespace {

[[noreturn]] void bad(const std::string& message) {
  throw Error(ErrorCode::kInvalidInput, message);
}

// A list's items: given, it names at least one, since "?subject=" read as no filter would list
// every label where the client asked for few.
std::vector<std::string> values(const httplib::Request& request, const char* key) {
  std::vector<std::string> out;
  const std::vector<std::string> given = query_values(request, key);
  for (const std::string& list : given) {
    std::istringstream items(list);
    std::string item;
    while (std::getline(items, item, ',')) {
      if (!item.empty()) out.push_back(item);
    }
  }
  if (!given.empty() && out.empty()) {
    bad(std::string(key) + "= names no value: leave it out to match every one");
  }
  return out;
}

std::vector<std::string> strings(const nlohmann::json& body, const char* key) {
  std::vector<std::string> out;
  if (!body.contains(key)) return out;
  if (!body[key].is_array()) bad(std::string("\"") + key + "\" must be a list of strings");
  for (const auto& item : body[key]) {
    if (!item.is_string()) bad(std::string("\"") + key + "\" must be a list of strings");
    out.push_back(item.get<std::string>());
  }
  // [] read as no filter would match every label where the client asked for few.
  if (out.empty()) bad(std::string("\"") + key + "\" is empty: leave it out to match every one");
  return out;
}

std::vector<AnnotationPurpose> purposes(const std::vector<std::string>& names) {
  std::vector<AnnotationPurpose> out;
  for (const auto& name : names) {
    const auto purpose = parse_annotation_purpose(name);
    if (!purpose) {
      bad("a purpose is \"affordance\", \"training\" or \"evaluation\", not '" + name + "'");
    }
    out.push_back(*purpose);
  }
  return out;
}

// The names a filter matches are checked as the names it matches were on their way in: a control
// character, which name_key drops, would otherwise make "mu\0g" select the mug's labels.
AnnotationFilter checked(AnnotationFilter filter) {
  // A value of only spaces names nothing, as an empty one does.
  const auto named = [](const std::string& value, const char* field) {
    if (name_key(value).empty()) {
      bad(std::string(field) + " '" + value + "' names nothing: leave it out to match every one");
    }
    check_name(value, field);
  };
  if (filter.object) {
    if (filter.object->empty()) bad("object is empty: leave it out to match every object");
    named(*filter.object, "object");
  }
  for (const auto& subject : filter.subjects) named(subject, "subject");
  for (const auto& subject : filter.exclude_subjects) named(subject, "exclude_subject");
  for (const auto& source : filter.sources) named(source, "source");
  return filter;
}

}  // namespace

AnnotationFilter filter_from_query(const httplib::Request& request) {
  AnnotationFilter filter;
  filter.object = query_param(request, "object");
  filter.subjects = values(request, "subject");
  filter.exclude_subjects = values(request, "exclude_subject");
  filter.sources = values(request, "source");
  filter.purposes = purposes(values(request, "purpose"));
  // A limit of 0 would be the repository's "no limit": the whole table, past the page's cap.
  filter.limit = query_count(request, "limit").value_or(100);
  filter.offset = query_count(request, "offset").value_or(0);
  return checked(std::move(filter));
}

AnnotationFilter filter_from_json(const nlohmann::json& body,
                                  std::initializer_list<std::string_view> also,
                                  FilterObject object) {
  std::vector<std::string_view> known = {"subjects", "exclude_subjects", "sources", "purposes"};
  if (object == FilterObject::kField) known.insert(known.begin(), "object");
  known.insert(known.end(), also);
  for (const auto& [key, unused] : body.items()) refuse_unknown_field(key, known);
  AnnotationFilter filter;
  if (body.contains("object")) {
    if (!body["object"].is_string()) bad("\"object\" must be a string");
    filter.object = body["object"].get<std::string>();
  }
  filter.subjects = strings(body, "subjects");
  filter.exclude_subjects = strings(body, "exclude_subjects");
  filter.sources = strings(body, "sources");
  filter.purposes = purposes(strings(body, "purposes"));
  return checked(std::move(filter));
}

}  // namespace grasp::api
