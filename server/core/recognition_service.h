#pragma once

#include <functional>
#include <memory>
#include <optional>
#include <string>
#include <string_view>
#include <vector>

#include "affordance.h"
#include "affordance_repository.h"
#include "grasp_classifier.h"
#include "inference_queue.h"
#include "instruction_parser.h"
#include "object_lookup.h"
#include "serving_model.h"

namespace grasp {

struct RecognitionRequest {
  std::string_view image;  // encoded bytes
  std::string object;      // as the client wrote it; may be empty
  std::string task;        // what the object is grasped for ("drink"); may be empty
  // English text naming the object and the task ("pick up the mug and pour"); the object and task
  // fields, when given, take precedence over what it names.
  std::string instruction;
  std::optional<Roi> roi;
  AffordanceKind affordance_kind = AffordanceKind::kVaried;
  double smoothing = 0.0;  // weight of uniform mixed into the affordance, in [0, 1]
};

// Another hand in the image, fused with the same affordance as the answer's.
struct OtherHandRecognition {
  HandObservation hand;
  Probabilities classifier;  // p(g|i) from this hand
  Probabilities fused;       // p(g|i,o)
  std::size_t best = 0;      // argmax of fused
};

struct Recognition {
  std::shared_ptr<const ServingModel> model;  // the snapshot that answered
  Probabilities classifier;                   // p(g|i)
  Probabilities affordance;                   // p(g|o) as used (the prior when not known)
  Probabilities prior;                        // p(g)
  Probabilities fused;                        // p(g|i,o)
  std::size_t best = 0;                       // argmax of fused
  ObjectResolution object;
  std::string task;  // the task asked for (given, or named by the instruction); may be empty
  // The task whose p(g|o,t) was used; nullopt when the object's own p(g|o) was (or none).
  std::optional<std::string> affordance_task;
  std::optional<InstructionParse> instruction;  // when the request had one
  bool affordance_used = false;
  bool affordance_conflict = false;
  std::vector<std::string> notes;  // plain-language remarks on what happened
  std::optional<HandObservation> hand;
  std::vector<OtherHandRecognition> other_hands;  // likeliest first; the answer is not among them
  std::vector<float> features;
  StageTimings timings;
  NetworkRuns network_runs;
};

// The method of the paper: classify the image, look the object's affordance up, fuse, with the
// snapshot of the serving model a call starts with (or is given) throughout.
class RecognitionService {
 public:
  RecognitionService(const ServingModelSlot& serving, const ObjectLookup& objects)
      : serving_(serving), objects_(objects) {}

  // Networks run on these workers from now on (inline, on the caller's thread, without).
  void set_workers(InferenceQueue* workers) { workers_ = workers; }
  // Their state; all zero without workers.
  InferenceQueue::Stats worker_stats() const {
    return workers_ ? workers_->stats() : InferenceQueue::Stats{};
  }

  // unavailable while no model is served, or when the workers' queue is full; invalid_input for
  // a bad smoothing or image, or an object longer than kMaxNameBytes (before any network runs).
  Recognition recognize(const RecognitionRequest& request) const;
  // The images of a batch run side by side on the workers, all admitted or none.
  std::vector<Recognition> recognize_all(const std::vector<RecognitionRequest>& requests) const;
  // As above, with `model` rather than the snapshot serving now.
  std::vector<Recognition> recognize_all(std::shared_ptr<const ServingModel> model,
                                         const std::vector<RecognitionRequest>& requests) const;

  // What an instruction names, resolved against the affordance database; invalid_input as
  // parse_instruction says.
  InstructionParse parse(std::string_view instruction) const {
    return parse_instruction(instruction, objects_);
  }

  // The second half of recognize(): given p(g|i) from `model`, resolves the object and fuses
  // under the model's prior. request.image is not read.
  Recognition fuse(std::shared_ptr<const ServingModel> model, ClassifierOutput output,
                   const RecognitionRequest& request) const;

  // Runs `job` as one job of the workers (inline without them); unavailable when the queue is
  // full, and whatever `job` throws. A `long_job` (a whole video) stays out of the retry hint's
  // pace (InferenceQueue::run_all).
  void run_on_workers(const std::function<void()>& job, bool long_job = false) const;

 private:
  const ServingModelSlot& serving_;
  const ObjectLookup& objects_;
  InferenceQueue* workers_ = nullptr;
};

}  // namespace grasp
