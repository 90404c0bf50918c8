#include "label_config.h"

#include <cctype>
#include <pugixml.hpp>
#include <string>
#include <unordered_map>
#include <vector>

#include "error.h"

namespace grasp::api {
namespace {

bool is_tag(const pugi::xml_node& node, const char* name) {
  const char* tag = node.name();
  for (; *tag && *name; ++tag, ++name) {
    if (std::tolower(static_cast<unsigned char>(*tag)) !=
        std::tolower(static_cast<unsigned char>(*name))) {
      return false;
    }
  }
  return *tag == '\0' && *name == '\0';
}

// Every element of a kind, in document order; pugixml's traversal keeps its own stack.
std::vector<pugi::xml_node> elements(const pugi::xml_node& root, const char* name) {
  struct Collect : pugi::xml_tree_walker {
    const char* name;
    std::vector<pugi::xml_node> found;
    bool for_each(pugi::xml_node& node) override {
      if (node.type() == pugi::node_element && is_tag(node, name)) found.push_back(node);
      return true;
    }
  } collect;
  collect.name = name;
  pugi::xml_node copy = root;
  copy.traverse(collect);
  return collect.found;
}

// toName may list several names: "image,other".
std::vector<std::string> names_in(const std::string& list) {
  std::vector<std::string> out;
  std::string current;
  for (char c : list + ",") {
    if (c == ',') {
      if (!current.empty()) out.push_back(current);
      current.clear();
    } else if (c != ' ') {
      current += c;
    }
  }
  return out;
}

}  // namespace

LabelConfig parse_label_config(std::string_view xml) {
  LabelConfig out;
  if (xml.empty()) return out;
  pugi::xml_document document;
  const pugi::xml_parse_result parsed = document.load_buffer(xml.data(), xml.size());
  if (!parsed) {
    throw Error(ErrorCode::kInvalidInput, std::string("the label config is not XML: ") +
                                              parsed.description() + " at byte " +
                                              std::to_string(parsed.offset));
  }
  const std::vector<pugi::xml_node> images = elements(document, "Image");
  const std::vector<pugi::xml_node> all_choices = elements(document, "Choices");
  // By name, the first of each: a config of many images and many names to match stays linear.
  std::unordered_map<std::string, const pugi::xml_node*> by_name;
  for (const auto& image : images) by_name.emplace(image.attribute("name").value(), &image);
  const auto image_named = [&](const std::string& name) -> const pugi::xml_node* {
    const auto found = by_name.find(name);
    return found == by_name.end() ? nullptr : found->second;
  };
  const pugi::xml_node* choices = nullptr;
  const pugi::xml_node* image = nullptr;
  for (const auto& candidate : all_choices) {
    for (const auto& name : names_in(candidate.attribute("toName").value())) {
      if ((image = image_named(name))) {
        choices = &candidate;
        out.to_name = name;
        break;
      }
    }
    if (choices) break;
  }
  if (!choices && !all_choices.empty()) {
    choices = &all_choices[0];
    if (const auto to = names_in(choices->attribute("toName").value()); !to.empty()) {
      out.to_name = to[0];
    }
  }
  if (choices) {
    if (const auto name = choices->attribute("name"); !name.empty()) out.from_name = name.value();
    for (const auto& choice : elements(*choices, "Choice")) {
      out.choices.push_back(choice.attribute("value").value());
    }
  }
  if (!image && !images.empty()) image = &images[0];
  if (image) {
    const std::string value = image->attribute("value").value();
    if (value.size() > 1 && value[0] == '$') out.image_field = value.substr(1);
    if (!choices) out.to_name = image->attribute("name").value();
  }
  return out;
}

}  // namespace grasp::api
