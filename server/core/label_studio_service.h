#pragma once

#include <cstddef>
#include <cstdint>
#include <functional>
#include <optional>
#include <string>
#include <utility>
#include <vector>

#include "affordance_service.h"
#include "annotation_service.h"
#include "recognition_service.h"
#include "training_service.h"

namespace grasp {

// Where a Label Studio project puts the grasp, as its label config says (api/label_config.h).
struct LabelConfig {
  std::string from_name = "grasp";    // the <Choices> tag's name
  std::string to_name = "image";      // the <Image> it labels
  std::string image_field = "image";  // that image's task data field ("$image" -> "image")
  std::vector<std::string> choices;   // its <Choice> values as written; empty: any grasp id
};

// A task as a prediction or an annotation needs it.
struct LabelStudioTask {
  std::optional<std::int64_t> id;
  std::string image_url;  // empty when the task's data has no image
  std::string object;
  std::string problem = {};  // why the task cannot be read (its data's image is not text), or empty
};

// One annotation a webhook delivered.
struct LabelStudioAnnotation {
  std::int64_t id = 0;
  std::optional<std::string> choice;  // nullopt: nothing chosen, or the annotation was cancelled
  std::string subject;
  LabelStudioTask task;
};

// What a webhook asks for.
struct LabelStudioEvent {
  enum class Kind { kUpsert, kRemove, kTrain, kIgnored };
  Kind kind = Kind::kIgnored;
  std::vector<LabelStudioAnnotation> annotations;  // kUpsert
  std::vector<std::int64_t> removed;               // kRemove: Label Studio's annotation ids
};

struct TaskPrediction {
  std::optional<std::string> choice;  // the config's own value; nullopt: no result (reason logged)
  double score = 0.0;
};

struct PredictionBatch {
  std::string model_version;
  std::vector<TaskPrediction> tasks;  // in the order of the tasks asked for
};

// What an annotation's delivery did to ours.
enum class SyncStatus { kCreated, kUpdated, kUnchanged, kDeleted };
const char* to_string(SyncStatus status);  // "created", "updated", "unchanged", "deleted"

struct SyncOutcome {
  SyncStatus status = SyncStatus::kUnchanged;
  std::optional<std::int64_t> annotation;  // ours, when one stands for it now
};

struct EventOutcome {
  std::vector<SyncOutcome> synced;         // kUpsert: one per annotation, in order
  std::size_t removed = 0;                 // kRemove
  std::optional<TrainingStatus> training;  // kTrain
};

struct SetupResult {
  std::string model_version;
  std::vector<std::string> unknown_choices;  // config choices no grasp type of ours matches
};

// Fetches a task's image. The HTTP implementation is api/label_studio_fetcher.h.
class ImageFetcher {
 public:
  virtual ~ImageFetcher() = default;
  // The bytes at a task image URL; `task_id` presigns cloud URIs. Throws unavailable ("could not
  // fetch the task's image") or too_large; never names what answered. Why it failed, for the
  // server's log only, goes to `why` when given, else is logged.
  virtual std::string fetch(const std::string& url, std::optional<std::int64_t> task_id,
                            std::string* why) = 0;
};

// A config's choices against our taxonomy (grasp::find_grasp_type): the grasp id each value
// stands for, in config order (the first value of a type wins), and the values we do not know.
struct ChoiceMap {
  std::vector<std::pair<std::string, std::string>> offered;  // grasp id, the config's value
  std::vector<std::string> unknown;
};
ChoiceMap map_choices(const std::vector<std::string>& choices);

// The choice for a recognition: the best fused type the map offers (any label of the model when
// it offers none), or nullopt when no offered type is one the model knows.
std::optional<TaskPrediction> choose(const Recognition& recognition, const ChoiceMap& map);

// Tasks one predict request may ask for: each costs a recognition, one after another, and Label
// Studio stops waiting for the answer after 100 s (ML_TIMEOUT_PREDICT).
constexpr std::size_t kMaxPredictTasks = 100;

// Label Studio's ML backend protocol, as the domain sees it: predictions for tasks, annotations
// kept in step with Label Studio's, and its train hook. Each Label Studio annotation is stored
// with the source "label-studio:<its id>": a repeated delivery finds it and changes nothing, and
// a replacement is one transaction, so concurrent deliveries leave one annotation.
class LabelStudioService {
 public:
  LabelStudioService(const ServingModelSlot& serving, RecognitionService& recognition,
                     const ObjectLookup& objects, AffordanceService& affordances,
                     AnnotationService& annotations, TrainingService& training,
                     ImageFetcher& fetcher, bool keep_images)
      : serving_(serving),
        recognition_(recognition),
        objects_(objects),
        affordances_(affordances),
        annotations_(annotations),
        training_(training),
        fetcher_(fetcher),
        keep_images_(keep_images) {}

  // "<model>@<fingerprint>-r<affordance revision>"; unavailable while the model loads.
  std::string model_version() const;
  // Logs the unknown choices, in one line.
  SetupResult setup(const LabelConfig& config) const;
  // A task whose image cannot be had or read gets no choice (score 0), and one log line says how
  // many had none and why the first did not; the others are answered. too_large past
  // kMaxPredictTasks; unavailable while the model loads, when the inference queue is full (Label
  // Studio asks again, where empty predictions would be stored as answers), and once `abandoned`
  // says the client left or the server is stopping (checked before each task).
  PredictionBatch predict(const LabelConfig& config, const std::vector<LabelStudioTask>& tasks,
                          const std::function<bool()>& abandoned = {});
  // An event's annotations are all read, their images fetched and recognized, before any is
  // written: one that fails (an unknown grasp type, an image refused or unreadable) leaves every
  // one as it was, and so does an event naming one annotation twice (invalid_input). They are
  // then written, and the annotations it cleared removed, in one transaction. unavailable once
  // `abandoned` says so (checked before each annotation's image is fetched and recognized).
  EventOutcome handle(const LabelStudioEvent& event, const std::function<bool()>& abandoned = {});
  // The server's own training (POST /v1/models/train with no filter); conflict while one runs.
  TrainingStatus train();

 private:
  // What one annotation asks, read and its image fetched, but nothing written.
  struct Planned {
    std::string source;
    SyncStatus status = SyncStatus::kUnchanged;
    std::optional<std::int64_t> annotation;  // unchanged: the one standing for it
    std::string image;                       // created, updated: the task's image
    AnnotationRequest request;               // created, updated: its image set when written
    bool writes() const { return status == SyncStatus::kCreated || status == SyncStatus::kUpdated; }
  };
  Planned plan(const LabelStudioAnnotation& annotation);
  std::vector<SyncOutcome> upsert(const std::vector<LabelStudioAnnotation>& annotations,
                                  const std::function<bool()>& abandoned);
  std::string version_of(const ServingModel& model) const;

  const ServingModelSlot& serving_;
  RecognitionService& recognition_;
  const ObjectLookup& objects_;
  AffordanceService& affordances_;
  AnnotationService& annotations_;
  TrainingService& training_;
  ImageFetcher& fetcher_;
  bool keep_images_;
};

}  // namespace grasp
