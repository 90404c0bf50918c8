#include "application.h"

#include <filesystem>

#include "access_control.h"
#include "log.h"
#include "model_loader.h"
#include "postgres.h"
#include "wordnet_lexicon.h"

namespace grasp {
namespace {

std::shared_ptr<StoreConnection> open_database(const std::string& path) {
  const std::filesystem::path file(path);
  if (!postgres::is_url(path) && path != ":memory:" && file.has_parent_path()) {
    std::filesystem::create_directories(file.parent_path());
  }
  return std::make_shared<StoreConnection>(path);
}

}  // namespace

VideoLimits video_limits(const Config& config) {
  VideoLimits limits;
  limits.max_seconds = static_cast<double>(config.max_video_seconds);
  limits.max_frames = config.max_video_frames;
  return limits;
}

std::size_t videos_at_once(const Config& config) {
  return config.threads > 1 ? config.threads - 1 : 1;
}

api::ServerOptions server_options(const Config& config) {
  api::ServerOptions options;
  options.api_key = config.api_key;
  options.read_key = config.read_key;
  options.cors_origins = api::parse_cors_origins(config.cors_origins);
  options.max_body_bytes = config.max_body_mb << 20;
  options.static_dir = std::filesystem::is_directory(config.static_dir) ? config.static_dir : "";
  options.threads = config.threads;
  options.queue = config.queue;
  options.keep_images = config.keep_images;
  options.label_studio = {config.label_studio_url, config.label_studio_token,
                          config.label_studio_object_field, config.label_studio_basic_auth,
                          config.label_studio_image_hosts};
  options.max_connections = config.max_connections;
  options.keep_alive = std::chrono::seconds(config.keep_alive_seconds);
  options.request_timeout = std::chrono::seconds(config.request_timeout_seconds);
  return options;
}

std::vector<std::string> Application::missing_parts() const {
  std::vector<std::string> missing;
  if (options_.static_dir.empty()) {
    missing.push_back("no web page: --static " + config_.static_dir + " is not a folder");
  }
  if (const Lexicon* lexicon = objects_.lexicon()) {
    if (auto reason = lexicon->unavailable_reason()) {
      missing.push_back("names unknown to the database resolve by their head noun only: " +
                        *reason);
    }
  }
  return missing;
}

Application::Application(const Config& config, ApplicationParts parts)
    : config_(config),
      options_(parts.options ? std::move(*parts.options) : server_options(config)),
      clock_(std::move(parts.clock)),
      connection_(parts.connection ? std::move(parts.connection) : open_database(config.db)),
      affordance_store_(connection_),
      annotation_store_(connection_),
      head_store_(connection_),
      prior_store_(connection_),
      training_lock_(connection_),
      serving_(&prior_store_),
      objects_(affordance_store_, parts.lexicon ? std::move(parts.lexicon)
                                                : std::make_shared<WordNetLexicon>(config.wordnet)),
      affordances_(affordance_store_),
      recognition_(serving_, objects_),
      video_(serving_, recognition_, video_limits(config), videos_at_once(config)),
      annotations_(recognition_, annotation_store_),
      training_(serving_, annotation_store_, head_store_, &training_lock_),
      priors_(serving_, prior_store_, annotation_store_),
      image_fetcher_(options_.label_studio, options_.max_body_bytes),
      label_studio_(serving_, recognition_, objects_, affordances_, annotations_, training_,
                    image_fetcher_, options_.keep_images),
      follower_(serving_, head_store_, prior_store_,
                [this](std::string_view table) { return others_changes_of(*connection_, table); }) {
}

Application::~Application() {
  {
    std::lock_guard<std::mutex> lock(follow_mutex_);
    stopping_ = true;
  }
  follow_stop_.notify_all();
  if (following_.joinable()) following_.join();
}

void Application::follow_store() {
  if (!postgres::is_url(config_.db) || following_.joinable()) return;
  following_ = std::thread([this] {
    std::unique_lock<std::mutex> lock(follow_mutex_);
    while (!follow_stop_.wait_for(lock, kFollowInterval, [this] { return stopping_; })) {
      lock.unlock();
      try {
        if (follower_.poll()) {
          log_event(LogLevel::kInfo, "serving what another server stored",
                    {{"fingerprint", serving_.require()->fingerprint}});
        }
      } catch (const std::exception& e) {
        log_event(LogLevel::kWarning, std::string("following the shared store: ") + e.what());
      }
      lock.lock();
    }
  });
}

void Application::load_model() {
  ServingModel model =
      load_serving_model(config_.models, {config_.threads, config_.max_image_pixels});
  const std::size_t dimensions = model.info().feature_dimensions;
  auto head = head_store_.latest(model.info().name, dimensions);
  // A newer head of another layout (trained by another version of the server) is passed over.
  if (auto newest = head_store_.latest(model.info().name, 0);
      newest && (!head || newest->version != head->version)) {
    log_event(LogLevel::kWarning,
              "learned head v" + std::to_string(newest->version) + " reads " +
                  std::to_string(newest->model.dimensions) + " features and " + model.info().name +
                  " now gives " + std::to_string(dimensions) + "; serving " +
                  (head ? "head v" + std::to_string(head->version) + ", the newest it can feed,"
                        : std::string("the model without a head")) +
                  " until a head is trained again");
  }
  if (head) model = serving_model_with_head(model, std::move(*head));
  serving_.serve(std::move(model));
}

void Application::start_workers() {
  workers_ = clock_ ? std::make_unique<InferenceQueue>(options_.threads, options_.queue, clock_)
                    : std::make_unique<InferenceQueue>(options_.threads, options_.queue);
  recognition_.set_workers(workers_.get());
}

api::HttpServer& Application::http() {
  if (!http_) {
    http_ = std::make_unique<api::HttpServer>(
        api::Services{serving_, recognition_, video_, affordances_, annotations_, training_,
                      priors_, label_studio_},
        options_);
  }
  return *http_;
}

}  // namespace grasp
