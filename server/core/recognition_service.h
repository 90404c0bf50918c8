#pragma once

#include <map>
#include <memory>
#include <mutex>
#include <optional>
#include <string>
#include <string_view>
#include <vector>

#include "affordance.h"
#include "affordance_repository.h"
#include "grasp_classifier.h"
#include "inference_queue.h"
#include "object_name_resolver.h"

namespace grasp {

struct RecognitionRequest {
  std::string_view image;  // encoded bytes
  std::string object;      // as the client wrote it; may be empty
  std::optional<Roi> roi;
  AffordanceKind affordance_kind = AffordanceKind::kVaried;
  double smoothing = 0.0;  // weight of uniform mixed into the affordance, in [0, 1]
};

struct ObjectResolution {
  std::string query;
  std::optional<std::string> name;  // the database object the query resolved to
  bool known = false;
  // "name", "alias", "wordnet_synonym", "wordnet_hypernym", "head_noun", or "none".
  std::string method = "none";
  std::vector<std::string> path;          // WordNet words from the query to the known name
  int distance = 0;                       // hypernym steps taken
  std::vector<std::string> alternatives;  // objects as near as `name`
  std::string reason;
};

// Another hand in the image, fused with the same affordance as the answer's.
struct OtherHandRecognition {
  HandObservation hand;
  Probabilities classifier;  // p(g|i) from this hand
  Probabilities fused;       // p(g|i,o)
  std::size_t best = 0;      // argmax of fused
};

struct Recognition {
  std::shared_ptr<const GraspClassifier> model;  // the model that answered
  Probabilities classifier;                      // p(g|i)
  Probabilities affordance;                      // p(g|o) as used (the prior when not known)
  Probabilities prior;                           // p(g)
  Probabilities fused;                           // p(g|i,o)
  std::size_t best = 0;                          // argmax of fused
  ObjectResolution object;
  bool affordance_used = false;
  bool affordance_conflict = false;
  std::vector<std::string> notes;  // plain-language remarks on what happened
  std::optional<HandObservation> hand;
  std::vector<OtherHandRecognition> other_hands;  // likeliest first; the answer is not among them
  std::vector<float> features;
  StageTimings timings;
  NetworkRuns network_runs;
};

// The method of the paper: classify the image, look the object's affordance up, fuse. The model
// can be swapped while requests run; each request keeps the model it started with.
class RecognitionService {
 public:
  explicit RecognitionService(const AffordanceRepository& affordances)
      : affordances_(affordances) {}

  void set_model(std::shared_ptr<const GraspClassifier> model);
  // nullptr until a model is set.
  std::shared_ptr<const GraspClassifier> model() const;

  // Unknown names are looked up here (WordNet) when set.
  void set_lexicon(std::shared_ptr<const Lexicon> lexicon);

  // p(g) for the model named `model` instead of the prior in its metadata; nullopt removes it.
  void set_prior_override(const std::string& model, std::optional<GraspDistribution> prior);
  std::optional<GraspDistribution> prior_override(const std::string& model) const;
  // The p(g) fusion uses for this model: the override over its labels, else its own.
  Probabilities prior_of(const GraspClassifier& model) const;

  // Networks run on these workers from now on (inline, on the caller's thread, without).
  void set_workers(InferenceQueue* workers) { workers_ = workers; }
  // Their state; all zero without workers.
  InferenceQueue::Stats worker_stats() const {
    return workers_ ? workers_->stats() : InferenceQueue::Stats{};
  }

  // unavailable while no model is loaded, or when the workers' queue is full; invalid_input for
  // a bad smoothing or image, or an object longer than kMaxNameBytes (before any network runs).
  Recognition recognize(const RecognitionRequest& request) const;
  // The images of a batch run side by side on the workers, all admitted or none.
  std::vector<Recognition> recognize_all(const std::vector<RecognitionRequest>& requests) const;

  // The second half of recognize(): given p(g|i) from `model`, resolves the object and fuses.
  // request.image is not read.
  Recognition fuse(std::shared_ptr<const GraspClassifier> model, ClassifierOutput output,
                   const RecognitionRequest& request) const;

  // The object a name resolves to: by name or alias, else through the lexicon. Not an error when
  // it resolves to nothing: the resolution says so. invalid_input when it is longer than
  // kMaxNameBytes.
  std::pair<ObjectResolution, std::optional<ObjectAffordance>> resolve_object(
      const std::string& query) const;

 private:
  const AffordanceRepository& affordances_;
  InferenceQueue* workers_ = nullptr;
  mutable std::mutex mutex_;
  std::shared_ptr<const GraspClassifier> model_;
  std::shared_ptr<const Lexicon> lexicon_;
  std::map<std::string, GraspDistribution> prior_overrides_;
};

}  // namespace grasp
