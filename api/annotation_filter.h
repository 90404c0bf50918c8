#pragma once

#include <httplib.h>

#include <initializer_list>
#include <nlohmann/json.hpp>
#include <string_view>

#include "annotation.h"

namespace grasp::api {

// From query parameters: object, subject (repeatable or comma-separated), exclude_subject,
// source, limit, offset.
AnnotationFilter filter_from_query(const httplib::Request& request);

// From a JSON body's optional fields: "object", "subjects", "exclude_subjects", "sources",
// "purposes". Any other key is refused (invalid_input, naming the known ones) unless it is one of
// `also`, the keys the caller reads itself: a misspelt filter must not widen to every label.
// kFromPath: the route's path names the object, so "object" is no field here (the caller refuses
// it first, saying why; a refusal lists the known fields without it).
enum class FilterObject { kField, kFromPath };
AnnotationFilter filter_from_json(const nlohmann::json& body,
                                  std::initializer_list<std::string_view> also = {},
                                  FilterObject object = FilterObject::kField);

}  // namespace grasp::api
