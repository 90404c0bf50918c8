#pragma once

#include <functional>

#include "annotation.h"
#include "evaluation.h"
#include "recognition_service.h"

namespace grasp {

// Table I over stored annotations, without their images: p(g|i) is what `model` says
// of the stored features (a learned head), or what it said when the label arrived (any other
// model; annotations from other models are skipped); p(g|o) is the database's now. To keep test
// labels out of the affordance, as the paper did, rebuild the objects' counts from other subjects
// first. invalid_input when no annotation qualifies; unavailable when `model` is nullptr.
EvaluationReport evaluate_annotations(
    const RecognitionService& recognition, const std::shared_ptr<const ServingModel>& model,
    const AnnotationRepository& annotations, const AnnotationFilter& filter,
    const std::function<void(std::size_t, std::size_t)>& progress);

}  // namespace grasp
