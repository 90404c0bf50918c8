#pragma once

#include <cstdint>
#include <optional>
#include <string>
#include <string_view>
#include <vector>

#include "affordance.h"
#include "affordance_repository.h"
#include "fusion.h"

namespace grasp {

// What a label is for, chosen when it is made. Labelling one's test photos must not change the
// answers later evaluated on them, so only kAffordance labels move counts.
//   kAffordance (the default, the paper's way of building affordances): one observation of the
//     grasp on its object (the object is created if new), and a training example;
//   kTraining: a training example only: no count moves, no object is created;
//   kEvaluation: held out: no count moves, no object is created, training and priors never read
//     it; POST /v1/evaluate uses these when there are any.
enum class AnnotationPurpose { kAffordance, kTraining, kEvaluation };

const char* to_string(AnnotationPurpose purpose);
// "affordance", "training", "evaluation" (any case; "train", "test", "held_out" and "holdout"
// too); nullopt for anything else.
std::optional<AnnotationPurpose> parse_annotation_purpose(std::string_view text);

// The purposes training and priors read: `asked` (all when empty) without kEvaluation, which is
// never trained on. invalid_input when `asked` names kEvaluation alone.
std::vector<AnnotationPurpose> trainable_purposes(const std::vector<AnnotationPurpose>& asked);

// A person's label: the grasp they saw in one image of an object, and what the recognizer
// computed from that image when the label arrived (so heads can be trained without the image).
struct Annotation {
  std::int64_t id = 0;
  std::string object;  // the object's name as stored
  std::string grasp;   // grasp id
  std::string subject;
  std::string source;
  std::string task;  // what the object was grasped for, as the object's task is named; may be empty
  std::string image_sha256;
  std::string created_at;     // UTC, ISO 8601
  std::string feature_model;  // the model that computed `features` and `classifier`
  std::vector<float> features;
  // feature_model's features of the image mirrored left to right: a second training example of
  // the same grasp. Empty when it gave none, and for labels that never train (evaluation).
  std::vector<float> mirrored_features;
  GraspDistribution classifier;      // p(g|i) from feature_model
  std::optional<std::string> image;  // the encoded image, only when images are kept
  AnnotationPurpose purpose = AnnotationPurpose::kAffordance;
};

// Which annotations a call concerns; empty fields do not filter.
struct AnnotationFilter {
  std::optional<std::string> object;  // compared by name_key, through aliases
  std::vector<std::string> subjects;  // only these subjects
  std::vector<std::string> exclude_subjects;
  std::vector<std::string> sources;
  std::optional<std::string> feature_model;
  std::vector<AnnotationPurpose> purposes;  // only these purposes
  std::size_t limit = 0;                    // 0: no limit
  std::size_t offset = 0;
};

// Persistence for annotations. Adding or deleting one changes its object's observation counts in
// the same transaction, so the counts always equal what the labels say plus any other edits.
class AnnotationRepository {
 public:
  virtual ~AnnotationRepository() = default;
  // Stores it (id and created_at assigned). A kAffordance one also creates the object if new and
  // adds 1 to its count of `grasp`; `object` is matched as reads match it, through aliases
  // (WriteMatch::kNameOrAlias). Others are linked to the object when it exists and change nothing.
  virtual Annotation add(const Annotation& annotation) = 0;
  virtual std::optional<Annotation> get(std::int64_t id) const = 0;
  // Newest first.
  virtual std::vector<Annotation> list(const AnnotationFilter& filter) const = 0;
  virtual std::size_t count(const AnnotationFilter& filter) const = 0;
  // Deletes it and takes its count (if it added one) back out; false when there is no such
  // annotation.
  virtual bool remove(std::int64_t id) = 0;
  // In one transaction, for each annotation in order: deletes every stored annotation with its
  // source (their counts taken back out) and stores it as add() does; then deletes those of each
  // of `removed` likewise. All of it happens, or none: a video's frames or a Label Studio event's
  // annotations are never stored in part.
  virtual std::vector<Annotation> replace_sources(const std::vector<Annotation>& annotations,
                                                  const std::vector<std::string>& removed = {}) = 0;
  // replace_sources() of one.
  Annotation replace_source(const Annotation& annotation) {
    return replace_sources({annotation}).front();
  }
  // Deletes every annotation with this source and takes their counts out, in one transaction;
  // how many there were.
  virtual std::size_t remove_source(const std::string& source) = 0;
  // Replaces the object's counts by the histogram of the matching kAffordance annotations of that
  // object (a filter naming only other purposes matches none) and
  // clears its explicit distribution. `object` is its exact name (WriteMatch::kExactName).
  // Its tasks likewise, in the same transaction and revision: a task the matching labels carry
  // gets their histogram (created if new, its distribution cleared); one they do not carry loses
  // its counts but keeps an explicit distribution, and is deleted when left with neither.
  // not_found when the object does not exist; conflict, with nothing changed, when the name is only
  // an alias or another spelling, or when no annotation matches.
  // `precondition` (If-Match, If-None-Match) is checked on the object inside the same transaction.
  virtual ObjectAffordance rebuild_counts(const std::string& object, const AnnotationFilter& filter,
                                          const Precondition& precondition) = 0;
};

}  // namespace grasp
