#include "annotation.h"

#include <algorithm>

#include "error.h"
#include "name_key.h"

namespace grasp {

const char* to_string(AnnotationPurpose purpose) {
  switch (purpose) {
    case AnnotationPurpose::kAffordance:
      return "affordance";
    case AnnotationPurpose::kTraining:
      return "training";
    case AnnotationPurpose::kEvaluation:
      return "evaluation";
  }
  return "affordance";
}

std::optional<AnnotationPurpose> parse_annotation_purpose(std::string_view text) {
  const std::string key = name_key(text);
  if (key == "affordance") return AnnotationPurpose::kAffordance;
  if (key == "training" || key == "train") return AnnotationPurpose::kTraining;
  if (key == "evaluation" || key == "test" || key == "heldout" || key == "holdout") {
    return AnnotationPurpose::kEvaluation;
  }
  return std::nullopt;
}

std::vector<AnnotationPurpose> trainable_purposes(const std::vector<AnnotationPurpose>& asked) {
  std::vector<AnnotationPurpose> out;
  const std::vector<AnnotationPurpose> all = {AnnotationPurpose::kAffordance,
                                              AnnotationPurpose::kTraining};
  for (AnnotationPurpose purpose : asked.empty() ? all : asked) {
    if (purpose != AnnotationPurpose::kEvaluation &&
        std::find(out.begin(), out.end(), purpose) == out.end()) {
      out.push_back(purpose);
    }
  }
  if (out.empty()) {
    throw Error(ErrorCode::kInvalidInput,
                "annotations held out for evaluation are never trained on or counted into a "
                "prior: name \"affordance\" or \"training\" annotations");
  }
  return out;
}

}  // namespace grasp
