#include "label_studio_service.h"

#include <set>

#include "error.h"
#include "grasp_taxonomy.h"
#include "log.h"

namespace grasp {
namespace {

std::string source_of(std::int64_t ls_annotation) {
  return "label-studio:" + std::to_string(ls_annotation);
}

std::string task_name(const LabelStudioTask& task) {
  return task.id ? std::to_string(*task.id) : "(no id)";
}

// unavailable once the client has gone or the server is stopping: the rest would be for no one.
void stop_if(const std::function<bool()>& abandoned, const char* what) {
  if (abandoned && abandoned()) {
    throw Error(ErrorCode::kUnavailable, std::string(what) +
                                             " stopped: the client went away or the server is "
                                             "stopping");
  }
}

}  // namespace

ChoiceMap map_choices(const std::vector<std::string>& choices) {
  ChoiceMap out;
  for (const auto& value : choices) {
    const GraspType* type = find_grasp_type(value);
    if (!type) {
      out.unknown.push_back(value);
      continue;
    }
    bool taken = false;
    for (const auto& offered : out.offered) taken = taken || offered.first == type->id;
    if (!taken) out.offered.emplace_back(std::string(type->id), value);
  }
  return out;
}

std::optional<TaskPrediction> choose(const Recognition& recognition, const ChoiceMap& map) {
  const std::vector<std::string>& labels = recognition.model->info().labels;
  if (map.offered.empty() && map.unknown.empty()) {
    return TaskPrediction{labels[recognition.best], recognition.fused[recognition.best]};
  }
  std::optional<TaskPrediction> best;
  for (const auto& [grasp, value] : map.offered) {
    for (std::size_t i = 0; i < labels.size(); ++i) {
      if (labels[i] != grasp) continue;
      if (!best || recognition.fused[i] > best->score) {
        best = TaskPrediction{value, recognition.fused[i]};
      }
    }
  }
  return best;
}

std::string LabelStudioService::model_version() const { return version_of(*serving_.require()); }

std::string LabelStudioService::version_of(const ServingModel& model) const {
  // The model's files and the affordances both shape a prediction: either changing asks Label
  // Studio for fresh ones.
  return model.info().name + "@" + model.fingerprint + "-r" +
         std::to_string(affordances_.revision());
}

SetupResult LabelStudioService::setup(const LabelConfig& config) const {
  SetupResult out{model_version(), map_choices(config.choices).unknown};
  if (!out.unknown_choices.empty()) {
    // One line a request, however many choices it sends: the answer lists them all.
    log_event(LogLevel::kWarning, "label studio choices match no grasp type",
              {{"count", std::to_string(out.unknown_choices.size())},
               {"first", out.unknown_choices.front()},
               {"choices", config.from_name}});
  }
  return out;
}

PredictionBatch LabelStudioService::predict(const LabelConfig& config,
                                            const std::vector<LabelStudioTask>& tasks,
                                            const std::function<bool()>& abandoned) {
  if (tasks.size() > kMaxPredictTasks) {
    throw Error(ErrorCode::kTooLarge,
                std::to_string(tasks.size()) + " tasks in one request; at most " +
                    std::to_string(kMaxPredictTasks) +
                    " (each is a recognition, and Label Studio waits 100 s for the answer): ask "
                    "for fewer tasks at a time");
  }
  // Every task is answered by the snapshot the version names.
  const auto model = serving_.require();
  PredictionBatch out{version_of(*model), {}};
  const ChoiceMap map = map_choices(config.choices);
  // The tasks' images are one request's, as a /v1/recognize batch's are: their declared pixels,
  // summed, stay under --max-image-pixels, or a 32 MiB body of small PNGs declaring 6000x6000
  // each would buy minutes of work.
  const std::size_t most = model->classifier->max_pixels();
  unsigned long long pixels = 0;
  std::size_t unanswered = 0;
  std::pair<std::string, std::string> first;  // the first task unanswered, and why
  for (const auto& task : tasks) {
    stop_if(abandoned, "the predictions");
    TaskPrediction prediction;
    std::string why;  // a fetch's reason, for the one log line
    try {
      if (!task.problem.empty()) throw Error(ErrorCode::kInvalidInput, task.problem);
      if (task.image_url.empty()) {
        throw Error(ErrorCode::kInvalidInput,
                    "the task has no \"" + config.image_field + "\" image in its data");
      }
      const std::string image = fetcher_.fetch(task.image_url, task.id, &why);
      if (const auto size = model->classifier->declared_size(image);
          size && size->width > 0 && size->height > 0) {
        pixels += static_cast<unsigned long long>(size->width) *
                  static_cast<unsigned long long>(size->height);
      }
      if (most > 0 && pixels > most) break;
      RecognitionRequest request;
      request.image = image;
      request.object = task.object;
      const auto chosen = choose(recognition_.recognize_all(model, {request}).front(), map);
      if (!chosen)
        throw Error(ErrorCode::kInvalidInput, "no choice of the config is a model label");
      prediction = *chosen;
    } catch (const Error& e) {
      // A full queue (unavailable, with a time to come back) is the server's state, not the
      // task's: Label Studio is to ask again. An image that could not be fetched is the task's.
      if (e.code() == ErrorCode::kUnavailable && e.retry_after_seconds() > 0) throw;
      // One task's image must not cost the others their predictions.
      if (unanswered++ == 0) {
        first = {task_name(task), e.what() + (why.empty() ? "" : ": " + why)};
      }
    }
    out.tasks.push_back(prediction);
  }
  if (unanswered > 0) {
    // One line a request, however many tasks it sends.
    log_event(LogLevel::kWarning, "label studio tasks left without a prediction",
              {{"count", std::to_string(unanswered)},
               {"of", std::to_string(tasks.size())},
               {"first_task", first.first},
               {"reason", first.second}});
  }
  if (most > 0 && pixels > most) {
    throw Error(ErrorCode::kTooLarge,
                "the tasks' images declare over " + std::to_string(most) +
                    " pixels in all, the limit of one request (--max-image-pixels): ask for "
                    "fewer tasks at a time");
  }
  return out;
}

const char* to_string(SyncStatus status) {
  switch (status) {
    case SyncStatus::kCreated:
      return "created";
    case SyncStatus::kUpdated:
      return "updated";
    case SyncStatus::kUnchanged:
      return "unchanged";
    case SyncStatus::kDeleted:
      return "deleted";
  }
  return "unchanged";
}

LabelStudioService::Planned LabelStudioService::plan(const LabelStudioAnnotation& annotation) {
  Planned out;
  out.source = source_of(annotation.id);
  AnnotationFilter filter;
  filter.sources = {out.source};
  const std::vector<Annotation> existing = annotations_.list(filter);
  if (!annotation.choice) {  // nothing chosen (any more): what we had goes
    out.status = existing.empty() ? SyncStatus::kUnchanged : SyncStatus::kDeleted;
    return out;
  }
  const std::string grasp = std::string(resolve_grasp_type(*annotation.choice).id);
  const auto resolved = objects_.resolve(annotation.task.object).first.name;
  if (existing.size() == 1 && existing[0].grasp == grasp &&
      existing[0].object == resolved.value_or(annotation.task.object)) {
    out.status = SyncStatus::kUnchanged;
    out.annotation = existing[0].id;
    return out;
  }
  if (annotation.task.image_url.empty()) {
    throw Error(ErrorCode::kInvalidInput, "the annotation's task has no image in its data");
  }
  out.status = existing.empty() ? SyncStatus::kCreated : SyncStatus::kUpdated;
  out.image = fetcher_.fetch(annotation.task.image_url, annotation.task.id, nullptr);
  out.request.object = annotation.task.object;
  out.request.grasp = grasp;
  out.request.subject = annotation.subject;
  out.request.source = out.source;
  out.request.keep_image = keep_images_;
  annotations_.check_label(out.request);
  return out;
}

std::vector<SyncOutcome> LabelStudioService::upsert(
    const std::vector<LabelStudioAnnotation>& annotations, const std::function<bool()>& abandoned) {
  // Two entries for one annotation would be two writes of one source in a transaction: the
  // second replaces the first, and the answer would name an annotation that is not stored.
  std::set<std::int64_t> ids;
  for (const auto& annotation : annotations) {
    if (!ids.insert(annotation.id).second) {
      throw Error(ErrorCode::kInvalidInput, "the event names annotation " +
                                                std::to_string(annotation.id) +
                                                " twice; send each annotation once");
    }
  }
  std::vector<Planned> plans;
  plans.reserve(annotations.size());
  for (const auto& annotation : annotations) {
    stop_if(abandoned, "the event's annotations");
    plans.push_back(plan(annotation));
  }
  std::vector<AnnotationRequest> writes;
  std::vector<std::string> removed;
  for (Planned& planned : plans) {
    if (planned.status == SyncStatus::kDeleted) removed.push_back(planned.source);
    if (!planned.writes()) continue;
    planned.request.image = planned.image;
    writes.push_back(planned.request);
  }
  // The event's writes and removals in one transaction: taken whole or not at all.
  const std::vector<Annotation> written = annotations_.replace_sources(
      writes, removed, [&abandoned] { stop_if(abandoned, "the event's annotations"); });
  std::vector<SyncOutcome> out;
  std::size_t next = 0;
  for (const Planned& planned : plans) {
    out.push_back({planned.status, planned.writes() ? written[next++].id : planned.annotation});
  }
  return out;
}

EventOutcome LabelStudioService::handle(const LabelStudioEvent& event,
                                        const std::function<bool()>& abandoned) {
  EventOutcome out;
  switch (event.kind) {
    case LabelStudioEvent::Kind::kUpsert:
      out.synced = upsert(event.annotations, abandoned);
      break;
    case LabelStudioEvent::Kind::kRemove:
      for (std::int64_t id : event.removed)
        out.removed += annotations_.remove_source(source_of(id));
      break;
    case LabelStudioEvent::Kind::kTrain:
      out.training = train();
      break;
    case LabelStudioEvent::Kind::kIgnored:
      break;
  }
  return out;
}

TrainingStatus LabelStudioService::train() { return training_.start(TrainingRequest{}); }

}  // namespace grasp
