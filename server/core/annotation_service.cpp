#include "annotation_service.h"

#include "affordance_service.h"
#include "error.h"
#include "grasp_taxonomy.h"
#include "name_key.h"
#include "sha256.h"

namespace grasp {

std::string validate_label_text(std::string_view text, std::string_view what) {
  check_name_length(text, what);
  for (unsigned char c : text) {
    if (c < 0x20 || c == 0x7f) {
      throw Error(ErrorCode::kInvalidInput, std::string(what) + " has a control character");
    }
  }
  return std::string(text);
}

std::pair<Annotation, Recognition> AnnotationService::prepare(
    const AnnotationRequest& request) const {
  Annotation annotation;
  annotation.purpose = request.purpose;
  // Only an observation needs its object; a training or held-out label may not know it.
  const bool blank = request.object.find_first_not_of(" \t") == std::string::npos;
  annotation.object = blank && request.purpose != AnnotationPurpose::kAffordance
                          ? std::string()
                          : validate_object_name(request.object, "object");
  annotation.grasp = std::string(resolve_grasp_type(request.grasp).id);
  annotation.subject = validate_label_text(request.subject, "subject");
  annotation.source = validate_label_text(request.source, "source");
  if (request.task.find_first_not_of(" \t") != std::string::npos) {
    annotation.task = validate_task_name(request.task);
  }

  RecognitionRequest recognize;
  recognize.image = request.image;
  recognize.object = annotation.object;
  recognize.task = annotation.task;
  Recognition recognition = recognition_.recognize(recognize);

  annotation.image_sha256 = sha256_hex(request.image);
  annotation.feature_model = recognition.model->base->info().name;
  annotation.features = recognition.features;
  const auto& labels = recognition.model->info().labels;
  for (std::size_t i = 0; i < labels.size(); ++i) {
    annotation.classifier[labels[i]] = recognition.classifier[i];
  }
  if (request.keep_image) annotation.image = std::string(request.image);
  return {std::move(annotation), std::move(recognition)};
}

AnnotationResult AnnotationService::add(const AnnotationRequest& request) {
  if (request.replace) {
    if (request.source.empty()) {
      throw Error(ErrorCode::kInvalidInput,
                  "replace needs a source: the annotation of that source is the one replaced");
    }
    return replace_source(request);
  }
  auto [annotation, recognition] = prepare(request);
  return {repository_.add(annotation), std::move(recognition)};
}

AnnotationResult AnnotationService::replace_source(const AnnotationRequest& request) {
  auto [annotation, recognition] = prepare(request);
  return {repository_.replace_source(annotation), std::move(recognition)};
}

std::size_t AnnotationService::remove_source(const std::string& source) {
  return repository_.remove_source(validate_label_text(source, "source"));
}

Annotation AnnotationService::get(std::int64_t id) const {
  if (auto annotation = repository_.get(id)) return *annotation;
  throw Error(ErrorCode::kNotFound, "no annotation " + std::to_string(id));
}

std::vector<Annotation> AnnotationService::list(const AnnotationFilter& filter) const {
  return repository_.list(filter);
}

std::size_t AnnotationService::count(const AnnotationFilter& filter) const {
  return repository_.count(filter);
}

void AnnotationService::remove(std::int64_t id) {
  if (!repository_.remove(id)) {
    throw Error(ErrorCode::kNotFound, "no annotation " + std::to_string(id));
  }
}

ObjectAffordance AnnotationService::rebuild(const std::string& object,
                                            const AnnotationFilter& filter) {
  return repository_.rebuild_counts(validate_object_name(object), filter);
}

}  // namespace grasp
