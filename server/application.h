#pragma once

#include <condition_variable>
#include <memory>
#include <mutex>
#include <optional>
#include <string>
#include <thread>
#include <vector>

#include "affordance_service.h"
#include "annotation_service.h"
#include "config.h"
#include "http_server.h"
#include "inference_queue.h"
#include "label_studio_fetcher.h"
#include "label_studio_service.h"
#include "model_follower.h"
#include "object_lookup.h"
#include "prior_service.h"
#include "recognition_service.h"
#include "serving_model.h"
#include "sql_affordance_repository.h"
#include "sql_annotation_repository.h"
#include "sql_model_repositories.h"
#include "store_connection.h"
#include "training_service.h"
#include "video_recognition.h"

namespace grasp {

// What a test may put in place of what the config names.
struct ApplicationParts {
  std::shared_ptr<StoreConnection> connection;  // nullptr: the database file config.db
  std::shared_ptr<const Lexicon> lexicon;       // nullptr: WordNet in config.wordnet
  std::optional<api::ServerOptions> options;    // nullopt: from the config's flags
  InferenceQueue::Clock clock;                  // what the workers time images with
};

// The whole server, wired once: repositories on one database, the serving model, the services,
// the inference workers and the HTTP API. Members are destroyed in reverse order, so the server
// stops before the workers and services it calls.
class Application {
 public:
  explicit Application(const Config& config, ApplicationParts parts = {});
  ~Application();

  Application(const Application&) = delete;
  Application& operator=(const Application&) = delete;

  // Serves the model directory config.models, with the newest learned head over its features if
  // one was accepted before and still reads them.
  void load_model();
  void serve(ServingModel model) { serving_.serve(std::move(model)); }
  // On a database other servers share (PostgreSQL), follows what they change from now on: a head
  // trained or a prior set through another replica is served here within kFollowInterval.
  void follow_store();
  static constexpr std::chrono::milliseconds kFollowInterval{200};

  // Starts config.threads workers behind a queue of config.queue; recognitions run on them from
  // now on (on the caller's thread before).
  void start_workers();
  // The HTTP API over the services, made on first use.
  api::HttpServer& http();
  // What the server runs without, for its log at start: a --static that is no folder (no web
  // page), a --wordnet it cannot read (names resolve only by the database and head nouns).
  std::vector<std::string> missing_parts() const;

  const Config& config() const { return config_; }
  const ServingModelSlot& serving() const { return serving_; }
  RecognitionService& recognition() { return recognition_; }
  VideoRecognitionService& video() { return video_; }
  AffordanceService& affordances() { return affordances_; }
  TrainingService& training() { return training_; }
  SqlAffordanceRepository& affordance_store() { return affordance_store_; }
  SqlAnnotationRepository& annotation_store() { return annotation_store_; }
  SqlLearnedHeadRepository& head_store() { return head_store_; }

 private:
  Config config_;
  api::ServerOptions options_;
  InferenceQueue::Clock clock_;
  std::shared_ptr<StoreConnection> connection_;
  SqlAffordanceRepository affordance_store_;
  SqlAnnotationRepository annotation_store_;
  SqlLearnedHeadRepository head_store_;
  SqlPriorRepository prior_store_;
  SqlTrainingLock training_lock_;
  ServingModelSlot serving_;
  ObjectLookup objects_;
  AffordanceService affordances_;
  RecognitionService recognition_;
  VideoRecognitionService video_;
  AnnotationService annotations_;
  TrainingService training_;
  PriorService priors_;
  api::HttpImageFetcher image_fetcher_;
  LabelStudioService label_studio_;
  ModelFollower follower_;
  std::mutex follow_mutex_;
  std::condition_variable follow_stop_;
  bool stopping_ = false;
  std::thread following_;
  std::unique_ptr<InferenceQueue> workers_;  // outlives the server, whose threads use it
  std::unique_ptr<api::HttpServer> http_;
};

// The video limits as the config's flags set them (the pixels a frame: the model's).
VideoLimits video_limits(const Config& config);
// How many videos are recognized at once: one worker is left to images, unless there is only one.
std::size_t videos_at_once(const Config& config);

// The server's options as the config's flags set them.
api::ServerOptions server_options(const Config& config);

}  // namespace grasp
