#pragma once

#include <string>
#include <vector>

#include "json_codec.h"
#include "label_studio_service.h"

namespace grasp::api {

// Label Studio's JSON in and out of the core's types. The label config comes from
// "label_config" (predict), "schema" (setup) or the webhook's project; the object is the task
// data field `object_field`.

struct LabelStudioPredict {
  LabelConfig config;
  std::vector<LabelStudioTask> tasks;
};

LabelConfig decode_ls_config(const Json& body);
// "tasks" a list, or one task object as label-studio-ml-backend's own test sends it.
LabelStudioPredict decode_ls_predict(const Json& body, const std::string& object_field);
// ANNOTATION_CREATED / ANNOTATION_UPDATED (one annotation and its task), ANNOTATIONS_CREATED
// (lists of both), ANNOTATION_DELETED / ANNOTATIONS_DELETED, START_TRAINING; others ignored.
LabelStudioEvent decode_ls_webhook(const Json& body, const std::string& object_field);

Json encode_ls_setup(const SetupResult& setup);
Json encode_ls_predictions(const LabelConfig& config, const PredictionBatch& batch);
Json encode_ls_event(const std::string& action, const LabelStudioEvent& event,
                     const EventOutcome& outcome);
// The answer to a train hook: Label Studio keeps "job" as the training's id.
Json encode_ls_training(const TrainingStatus& status);

}  // namespace grasp::api
