#include "annotation_service.h"

#include <map>

#include "affordance_service.h"
#include "error.h"
#include "grasp_taxonomy.h"
#include "name_key.h"
#include "sha256.h"

namespace grasp {

std::string validate_label_text(std::string_view text, std::string_view what) {
  check_name(text, what);
  return std::string(text);
}

Annotation AnnotationService::labelled(const AnnotationRequest& request) const {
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
  return annotation;
}

void AnnotationService::take_recognition(Annotation& annotation, const Recognition& recognition) {
  annotation.feature_model = recognition.model->base->info().name;
  annotation.features = recognition.features;
  const auto& labels = recognition.model->info().labels;
  for (std::size_t i = 0; i < labels.size(); ++i) {
    annotation.classifier[labels[i]] = recognition.classifier[i];
  }
}

std::pair<Annotation, Recognition> AnnotationService::prepare(
    const AnnotationRequest& request) const {
  Annotation annotation = labelled(request);
  RecognitionRequest recognize;
  recognize.image = request.image;
  recognize.object = annotation.object;
  recognize.task = annotation.task;
  Recognition recognition = recognition_.recognize(recognize);

  annotation.image_sha256 = sha256_hex(request.image);
  take_recognition(annotation, recognition);
  if (!annotation.features.empty() && annotation.purpose != AnnotationPurpose::kEvaluation) {
    // On the inference workers, as the recognition ran: they bound what the networks run at once.
    std::vector<float> mirrored;
    recognition_.run_on_workers(
        [&] { mirrored = recognition.model->base->mirrored_features(request.image); });
    if (mirrored.size() == annotation.features.size()) {
      annotation.mirrored_features = std::move(mirrored);
    }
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

std::vector<Annotation> AnnotationService::add_frames(const AnnotationRequest& request,
                                                      const std::vector<FrameRecognition>& frames,
                                                      const std::vector<std::string>& objects,
                                                      const std::string& video_sha256) {
  if (frames.empty()) throw Error(ErrorCode::kInvalidInput, "there are no frames to label");
  if (objects.size() != frames.size()) {
    throw Error(ErrorCode::kInternal, "add_frames needs one object per frame");
  }
  std::vector<Annotation> prepared;
  std::map<std::string, Annotation> labels;  // one check of the label per object
  for (std::size_t i = 0; i < frames.size(); ++i) {
    auto label = labels.find(objects[i]);
    if (label == labels.end()) {
      AnnotationRequest of_object = request;
      of_object.object = objects[i];
      label = labels.emplace(objects[i], labelled(of_object)).first;
    }
    Annotation annotation = label->second;
    annotation.source = validate_label_text(
        label->second.source + "#" + std::to_string(frames[i].index), "source and frame index");
    annotation.image_sha256 = video_sha256;
    take_recognition(annotation, frames[i].recognition);
    prepared.push_back(std::move(annotation));
  }
  return repository_.replace_sources(prepared);
}

AnnotationResult AnnotationService::replace_source(const AnnotationRequest& request) {
  auto [annotation, recognition] = prepare(request);
  return {repository_.replace_source(annotation), std::move(recognition)};
}

std::vector<Annotation> AnnotationService::replace_sources(
    const std::vector<AnnotationRequest>& requests, const std::vector<std::string>& removed,
    const std::function<void()>& before_each) {
  std::vector<Annotation> prepared;
  for (const AnnotationRequest& request : requests) {
    if (before_each) before_each();
    prepared.push_back(prepare(request).first);
  }
  std::vector<std::string> checked;
  for (const std::string& source : removed) {
    checked.push_back(validate_label_text(source, "source"));
  }
  return repository_.replace_sources(prepared, checked);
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
                                            const AnnotationFilter& filter,
                                            const Precondition& precondition) {
  return repository_.rebuild_counts(validate_object_name(object), filter, precondition);
}

}  // namespace grasp
