#pragma once

#include <optional>
#include <string>
#include <string_view>
#include <vector>

#include "name_key.h"  // grasp-type names are compared by name_key

namespace grasp {

// The attributes Feix et al. ("The GRASP Taxonomy of Human Grasp Types", 2016) publish per type.
enum class PowerLevel { kPower, kIntermediate, kPrecision };
enum class Opposition { kPalm, kPad, kSide };
enum class ThumbPosition { kAbducted, kAdducted };

struct GraspType {
  std::string_view id;  // stable snake_case id used in every API
  std::string_view display_name;
  int feix_number;  // 1..33, the numbering of the taxonomy paper
  PowerLevel power;
  Opposition opposition;
  ThumbPosition thumb;
};

const char* to_string(PowerLevel level);
const char* to_string(Opposition opposition);
const char* to_string(ThumbPosition thumb);

// All 33 types, ordered by Feix number.
const std::vector<GraspType>& grasp_taxonomy();

// Resolves an id, display name or a known alias from other datasets ("MediumWrap",
// "Thumb-2 finger"); nullptr when nothing matches.
const GraspType* find_grasp_type(std::string_view name);

// Like find_grasp_type, but an unknown name is an invalid_input error that names it, and so is
// one longer than kMaxNameBytes.
const GraspType& resolve_grasp_type(std::string_view name);

// The aliases that resolve to this type besides its id and display name.
std::vector<std::string_view> grasp_aliases(const GraspType& type);

}  // namespace grasp
