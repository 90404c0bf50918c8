#include "recognition_service.h"

#include <functional>

#include "error.h"
#include "fusion.h"
#include "grasp_taxonomy.h"
#include "name_key.h"
#include "stopwatch.h"

namespace grasp {
namespace {

// --max-image-pixels bounds a request, not each image: 16 images of 6300x6300 were each under
// 40 MP and kept both workers busy 76 s. Read from the headers, before any image is decoded or
// queued.
void check_pixels(const GraspClassifier& model, const std::vector<RecognitionRequest>& requests) {
  const std::size_t limit = model.max_pixels();
  if (limit == 0) return;
  unsigned long long total = 0;
  std::optional<ImageSize> first;
  for (const RecognitionRequest& request : requests) {
    const std::optional<ImageSize> size = model.declared_size(request.image);
    if (!size || size->width <= 0 || size->height <= 0) continue;  // the decoder says why
    if (!first) first = size;
    total += static_cast<unsigned long long>(size->width) *
             static_cast<unsigned long long>(size->height);
  }
  if (total <= limit) return;
  const std::string flag = " (--max-image-pixels)";
  if (requests.size() == 1) {
    throw Error(ErrorCode::kTooLarge, "the image declares " + std::to_string(first->width) + "x" +
                                          std::to_string(first->height) +
                                          " pixels, over the limit of " + std::to_string(limit) +
                                          flag);
  }
  throw Error(ErrorCode::kTooLarge, "the " + std::to_string(requests.size()) + " images declare " +
                                        std::to_string(total) +
                                        " pixels in all, over the limit of " +
                                        std::to_string(limit) + " pixels per request" + flag +
                                        ": send fewer or smaller images");
}

// What the instruction named, and which of it the request's own fields overrode.
std::string instruction_note(const InstructionParse& parse, const RecognitionRequest& request) {
  std::string note = "the instruction names ";
  note += parse.object
              ? "the object '" + *parse.object->resolved.name + "' ('" + parse.object->phrase + "')"
              : std::string("no known object");
  note += parse.task ? " and the task '" + *parse.task + "'" : std::string(" and no task");
  if (!request.object.empty() && parse.object)
    note += "; the object field '" + request.object + "' is used";
  if (!request.task.empty() && parse.task)
    note += "; the task field '" + request.task + "' is used";
  return note;
}

// p(g|o,t) over the model's labels when the object has the task; nullopt (and a note saying
// p(g|o) is used instead) when no task was asked for, or the object lacks it.
std::optional<Probabilities> task_affordance(const ObjectAffordance& object, Recognition& result,
                                             AffordanceKind kind,
                                             const std::vector<std::string>& labels) {
  if (result.task.empty()) return std::nullopt;
  const TaskAffordance* task = find_task(object, result.task);
  if (!task) {
    std::string known;
    for (const TaskAffordance& each : object.tasks)
      known += (known.empty() ? "" : ", ") + each.name;
    result.notes.push_back("'" + object.name + "' has no task '" + result.task + "' (" +
                           (known.empty() ? "it has none" : "its tasks: " + known) +
                           "): its affordance for every task, p(g|o), is used");
    return std::nullopt;
  }
  auto affordance = over_labels(affordance_of(*task, kind), labels);
  if (!affordance) {
    result.notes.push_back("the affordance of '" + object.name + "' for '" + task->name +
                           "' puts no weight on this model's labels: p(g|o) is used");
    return std::nullopt;
  }
  result.affordance_task = task->name;
  result.notes.push_back("the affordance of '" + object.name + "' for the task '" + task->name +
                         "', p(g|o,t), is used");
  return affordance;
}

}  // namespace

Recognition RecognitionService::recognize(const RecognitionRequest& request) const {
  std::vector<Recognition> results = recognize_all({request});
  return std::move(results.front());
}

std::vector<Recognition> RecognitionService::recognize_all(
    const std::vector<RecognitionRequest>& requests) const {
  return recognize_all(serving_.current(), requests);
}

std::vector<Recognition> RecognitionService::recognize_all(
    std::shared_ptr<const ServingModel> current,
    const std::vector<RecognitionRequest>& requests) const {
  for (const RecognitionRequest& request : requests) {
    if (!(request.smoothing >= 0.0 && request.smoothing <= 1.0)) {
      throw Error(ErrorCode::kInvalidInput, "smoothing must be a number from 0 to 1");
    }
    check_name(request.object, "object");  // before any network runs
    check_name(request.task, "task");
    check_instruction(request.instruction);
  }
  if (!current) throw Error(ErrorCode::kUnavailable, "the model is still loading");
  check_pixels(*current->classifier, requests);
  const Stopwatch total;
  std::vector<ClassifierOutput> outputs(requests.size());
  std::vector<double> queued_ms(requests.size(), 0.0);
  std::vector<std::function<void()>> jobs;
  for (std::size_t i = 0; i < requests.size(); ++i) {
    jobs.emplace_back([&, i] {
      queued_ms[i] = total.elapsed_ms();
      outputs[i] = current->classifier->classify(requests[i].image, requests[i].roi);
    });
  }
  if (workers_ != nullptr) {
    workers_->run_all(std::move(jobs));
  } else {
    for (auto& job : jobs) job();
  }
  std::vector<Recognition> results;
  for (std::size_t i = 0; i < requests.size(); ++i) {
    if (workers_ != nullptr) {
      outputs[i].timings.insert(outputs[i].timings.begin(), {"queue", queued_ms[i]});
    }
    results.push_back(fuse(current, std::move(outputs[i]), requests[i]));
    results.back().timings.emplace_back("total", total.elapsed_ms());
  }
  return results;
}

void RecognitionService::run_on_workers(const std::function<void()>& job, bool long_job) const {
  if (workers_ == nullptr) {
    job();
    return;
  }
  workers_->run_all({job}, long_job);
}

Recognition RecognitionService::fuse(std::shared_ptr<const ServingModel> model,
                                     ClassifierOutput output,
                                     const RecognitionRequest& request) const {
  if (!(request.smoothing >= 0.0 && request.smoothing <= 1.0)) {
    throw Error(ErrorCode::kInvalidInput, "smoothing must be a number from 0 to 1");
  }
  Recognition result;
  result.model = std::move(model);
  const ModelInfo& info = result.model->info();
  result.classifier = std::move(output.probabilities);
  result.hand = std::move(output.hand);
  result.features = std::move(output.features);
  result.timings = std::move(output.timings);
  result.network_runs = std::move(output.network_runs);
  if (output.image_note) result.notes.push_back(*output.image_note);
  if (output.note) result.notes.push_back(*output.note);
  result.prior = result.model->prior;

  Stopwatch database;
  std::string object_query = request.object;
  result.task = request.task;
  if (!request.instruction.empty()) {
    InstructionParse parse = parse_instruction(request.instruction, objects_);
    if (object_query.empty() && parse.object) object_query = parse.object->words;
    if (result.task.empty() && parse.task) result.task = *parse.task;
    result.notes.push_back(instruction_note(parse, request));
    result.instruction = std::move(parse);
  }
  auto [resolution, object] = objects_.resolve(object_query);
  result.object = std::move(resolution);
  result.timings.emplace_back("database", database.lap_ms());

  Stopwatch fusing;
  std::optional<Probabilities> affordance;
  if (object_query.empty()) {
    result.notes.push_back(
        request.instruction.empty()
            ? "no object given: the affordance is the prior, so fused = classifier"
            : "the instruction names no known object: the affordance is the "
              "prior, so fused = classifier");
  } else if (!object) {
    result.notes.push_back(result.object.reason +
                           ": the affordance is the prior, so fused = classifier");
  } else {
    if (result.object.method == ObjectMatch::kWordNetSynonym ||
        result.object.method == ObjectMatch::kWordNetHypernym ||
        result.object.method == ObjectMatch::kHeadNoun) {
      result.notes.push_back(result.object.reason);
    }
    affordance = task_affordance(*object, result, request.affordance_kind, info.labels);
    if (!affordance) {
      affordance = over_labels(affordance_of(*object, request.affordance_kind), info.labels);
    }
    if (!affordance) {
      result.notes.push_back("the affordance of '" + object->name +
                             "' puts no weight on this model's labels: it is taken as the prior");
    }
  }
  if (affordance) {
    result.affordance_used = true;
    result.affordance = request.smoothing > 0.0
                            ? smooth_toward_uniform(*affordance, request.smoothing)
                            : std::move(*affordance);
  } else {
    result.affordance = result.prior;
  }
  FusionResult fused = fuse_posterior(result.classifier, result.affordance, result.prior);
  result.fused = std::move(fused.posterior);
  result.affordance_conflict = fused.affordance_conflict;
  if (fused.affordance_conflict) {
    result.notes.push_back(
        "the classifier gives zero to every grasp the affordance allows: the answer is "
        "p(g|i)/p(g), normalized (the limit of smoothing the affordance toward uniform)");
  }
  result.best = argmax(result.fused);
  for (OtherHand& other : output.other_hands) {
    OtherHandRecognition hand;
    hand.hand = std::move(other.hand);
    hand.classifier = std::move(other.probabilities);
    hand.fused = fuse_posterior(hand.classifier, result.affordance, result.prior).posterior;
    hand.best = argmax(hand.fused);
    result.other_hands.push_back(std::move(hand));
  }
  result.timings.emplace_back("fuse", fusing.lap_ms());
  return result;
}

}  // namespace grasp
