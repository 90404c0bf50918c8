#pragma once

#include <functional>
#include <string>
#include <string_view>
#include <utility>

#include "annotation.h"
#include "recognition_service.h"
#include "video_recognition.h"

namespace grasp {

struct AnnotationRequest {
  std::string_view image;  // encoded bytes
  std::string object;
  std::string grasp;  // any name the taxonomy resolves
  std::string subject;
  std::string source;
  // The task the grasp served ("drink"); an affordance label then also counts toward it.
  std::string task;
  bool keep_image = false;
  AnnotationPurpose purpose = AnnotationPurpose::kAffordance;  // annotation.h says what each does
  // One annotation per source: the one already stored under `source` (and its count) is
  // replaced in the same transaction, as a relabelled image should be.
  bool replace = false;
};

struct AnnotationResult {
  Annotation annotation;
  Recognition recognition;  // what the server made of the image when the label arrived
};

// Labels flow in here: each one is validated, recognized (to keep the model's features and
// p(g|i) for training and evaluation) and stored with its count.
class AnnotationService {
 public:
  AnnotationService(const RecognitionService& recognition, AnnotationRepository& repository)
      : recognition_(recognition), repository_(repository) {}

  AnnotationResult add(const AnnotationRequest& request);
  // The frames of a video labelled as `request` says (its image and object unused): one
  // annotation per frame, of the object `objects[i]` names for frames[i] (the video's at its
  // time), its features and p(g|i) from that frame's recognition, its image hash `video_sha256`,
  // its source request.source + "#<frame index>", each replacing what that source held, all in
  // one transaction (none stored when any fails). So labelling a segment again relabels its
  // frames. invalid_input as add(), and for no frames.
  std::vector<Annotation> add_frames(const AnnotationRequest& request,
                                     const std::vector<FrameRecognition>& frames,
                                     const std::vector<std::string>& objects,
                                     const std::string& video_sha256);
  // What add() checks of a label before it recognizes anything: invalid_input when it fails.
  void check_label(const AnnotationRequest& request) const { labelled(request); }
  // Like add(), but the new annotation takes the place of every one with request.source, in one
  // transaction; the image is recognized first, so a failure leaves them as they were.
  AnnotationResult replace_source(const AnnotationRequest& request);
  // replace_source() for each request, every image recognized (and label checked) before any is
  // stored, and all stored in one transaction, so that one that fails (to recognize or to store)
  // leaves them all as they were; the stored ones, in order.
  // `removed`: sources whose annotations go in the same transaction. `before_each` runs before
  // each image is recognized, and may throw to stop (a client gone) with nothing stored.
  std::vector<Annotation> replace_sources(const std::vector<AnnotationRequest>& requests,
                                          const std::vector<std::string>& removed = {},
                                          const std::function<void()>& before_each = {});
  // Removes every annotation with this source; how many there were.
  std::size_t remove_source(const std::string& source);
  // not_found when there is no such annotation.
  Annotation get(std::int64_t id) const;
  std::vector<Annotation> list(const AnnotationFilter& filter) const;
  std::size_t count(const AnnotationFilter& filter) const;
  void remove(std::int64_t id);
  ObjectAffordance rebuild(const std::string& object, const AnnotationFilter& filter,
                           const Precondition& precondition = {});
  const AnnotationRepository& repository() const { return repository_; }

 private:
  // The annotation add() and replace_source() store, and its recognition.
  std::pair<Annotation, Recognition> prepare(const AnnotationRequest& request) const;
  // The label's fields, validated; no image, features or p(g|i) yet.
  Annotation labelled(const AnnotationRequest& request) const;
  // The features and p(g|i) of `recognition` in `annotation`.
  static void take_recognition(Annotation& annotation, const Recognition& recognition);

  const RecognitionService& recognition_;
  AnnotationRepository& repository_;
};

// A subject or source label: at most kMaxNameBytes, no control characters; invalid_input
// otherwise.
std::string validate_label_text(std::string_view text, std::string_view what);

}  // namespace grasp
