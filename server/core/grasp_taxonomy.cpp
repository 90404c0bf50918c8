#include "grasp_taxonomy.h"

#include <unordered_map>

#include "error.h"

namespace grasp {
namespace {

using P = PowerLevel;
using O = Opposition;
using T = ThumbPosition;

// Feix et al. 2016, Table / Fig. 2: power level, opposition type and thumb position per type.
const std::vector<GraspType> kTaxonomy = {
    {"large_diameter", "Large Diameter", 1, P::kPower, O::kPalm, T::kAbducted},
    {"small_diameter", "Small Diameter", 2, P::kPower, O::kPalm, T::kAbducted},
    {"medium_wrap", "Medium Wrap", 3, P::kPower, O::kPalm, T::kAbducted},
    {"adducted_thumb", "Adducted Thumb", 4, P::kPower, O::kPalm, T::kAdducted},
    {"light_tool", "Light Tool", 5, P::kPower, O::kPalm, T::kAdducted},
    {"prismatic_4_finger", "Prismatic 4 Finger", 6, P::kPrecision, O::kPad, T::kAbducted},
    {"prismatic_3_finger", "Prismatic 3 Finger", 7, P::kPrecision, O::kPad, T::kAbducted},
    {"prismatic_2_finger", "Prismatic 2 Finger", 8, P::kPrecision, O::kPad, T::kAbducted},
    {"palmar_pinch", "Palmar Pinch", 9, P::kPrecision, O::kPad, T::kAbducted},
    {"power_disk", "Power Disk", 10, P::kPower, O::kPalm, T::kAbducted},
    {"power_sphere", "Power Sphere", 11, P::kPower, O::kPalm, T::kAbducted},
    {"precision_disk", "Precision Disk", 12, P::kPrecision, O::kPad, T::kAbducted},
    {"precision_sphere", "Precision Sphere", 13, P::kPrecision, O::kPad, T::kAbducted},
    {"tripod", "Tripod", 14, P::kPrecision, O::kPad, T::kAbducted},
    {"fixed_hook", "Fixed Hook", 15, P::kPower, O::kPalm, T::kAdducted},
    {"lateral", "Lateral", 16, P::kIntermediate, O::kSide, T::kAdducted},
    {"index_finger_extension", "Index Finger Extension", 17, P::kPower, O::kPalm, T::kAdducted},
    {"extension_type", "Extension Type", 18, P::kPower, O::kPad, T::kAbducted},
    {"distal_type", "Distal Type", 19, P::kPower, O::kPad, T::kAbducted},
    {"writing_tripod", "Writing Tripod", 20, P::kPrecision, O::kSide, T::kAbducted},
    {"tripod_variation", "Tripod Variation", 21, P::kIntermediate, O::kSide, T::kAbducted},
    {"parallel_extension", "Parallel Extension", 22, P::kPrecision, O::kPad, T::kAdducted},
    {"adduction_grip", "Adduction Grip", 23, P::kIntermediate, O::kSide, T::kAbducted},
    {"tip_pinch", "Tip Pinch", 24, P::kPrecision, O::kPad, T::kAbducted},
    {"lateral_tripod", "Lateral Tripod", 25, P::kIntermediate, O::kSide, T::kAdducted},
    {"sphere_4_finger", "Sphere 4 Finger", 26, P::kPower, O::kPad, T::kAbducted},
    {"quadpod", "Quadpod", 27, P::kPrecision, O::kPad, T::kAbducted},
    {"sphere_3_finger", "Sphere 3 Finger", 28, P::kPower, O::kPad, T::kAbducted},
    {"stick", "Stick", 29, P::kIntermediate, O::kSide, T::kAdducted},
    {"palmar", "Palmar", 30, P::kPower, O::kPalm, T::kAdducted},
    {"ring", "Ring", 31, P::kPower, O::kPad, T::kAbducted},
    {"ventral", "Ventral", 32, P::kIntermediate, O::kSide, T::kAdducted},
    {"inferior_pincer", "Inferior Pincer", 33, P::kPrecision, O::kPad, T::kAbducted},
};

// Names other datasets and papers use that do not fold onto an id or display name. The
// reference implementation's names ("MediumWrap", "Prismatic_2-finger") fold without help.
struct Alias {
  std::string_view alias;
  std::string_view id;
};
const std::vector<Alias> kAliases = {
    {"Thumb-2 finger", "prismatic_2_finger"},  // Wake et al.'s name for the two-finger pinch
    {"Thumb-3 finger", "prismatic_3_finger"},
    {"Thumb-4 finger", "prismatic_4_finger"},
    {"Thumb-index finger", "prismatic_2_finger"},
    {"Lateral pinch", "lateral"},
    {"Key pinch", "lateral"},
    {"Hook", "fixed_hook"},
};

const std::unordered_map<std::string, const GraspType*>& name_index() {
  static const std::unordered_map<std::string, const GraspType*> index = [] {
    std::unordered_map<std::string, const GraspType*> map;
    for (const auto& type : kTaxonomy) {
      map[name_key(type.id)] = &type;
      map[name_key(type.display_name)] = &type;
    }
    for (const auto& alias : kAliases) {
      for (const auto& type : kTaxonomy) {
        if (type.id == alias.id) map[name_key(alias.alias)] = &type;
      }
    }
    return map;
  }();
  return index;
}

}  // namespace

const char* to_string(PowerLevel level) {
  switch (level) {
    case PowerLevel::kPower:
      return "power";
    case PowerLevel::kIntermediate:
      return "intermediate";
    case PowerLevel::kPrecision:
      return "precision";
  }
  return "";
}

const char* to_string(Opposition opposition) {
  switch (opposition) {
    case Opposition::kPalm:
      return "palm";
    case Opposition::kPad:
      return "pad";
    case Opposition::kSide:
      return "side";
  }
  return "";
}

const char* to_string(ThumbPosition thumb) {
  return thumb == ThumbPosition::kAbducted ? "abducted" : "adducted";
}

const std::vector<GraspType>& grasp_taxonomy() { return kTaxonomy; }

const GraspType* find_grasp_type(std::string_view name) {
  const auto& index = name_index();
  auto it = index.find(name_key(name));
  return it == index.end() ? nullptr : it->second;
}

const GraspType& resolve_grasp_type(std::string_view name) {
  check_name(name, "grasp type");  // the message below echoes the name
  if (const GraspType* type = find_grasp_type(name)) return *type;
  std::vector<std::string> names;
  for (const auto& type : grasp_taxonomy()) {
    names.emplace_back(type.id);
    names.emplace_back(type.display_name);
    for (auto alias : grasp_aliases(type)) names.emplace_back(alias);
  }
  const auto near = nearest_name(name, names);
  const GraspType* meant = near ? find_grasp_type(*near) : nullptr;
  throw Error(ErrorCode::kInvalidInput,
              "unknown grasp type '" + std::string(name) + "'" +
                  (meant ? ": did you mean '" + std::string(meant->id) + "'?" : "") +
                  " (GET /v1/grasp-types lists them)");
}

std::vector<std::string_view> grasp_aliases(const GraspType& type) {
  std::vector<std::string_view> aliases;
  for (const auto& alias : kAliases) {
    if (alias.id == type.id) aliases.push_back(alias.alias);
  }
  return aliases;
}

}  // namespace grasp
