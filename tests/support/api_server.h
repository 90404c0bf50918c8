#pragma once

#include <gtest/gtest.h>
#include <httplib.h>

#include <chrono>
#include <memory>
#include <nlohmann/json.hpp>
#include <string>
#include <thread>

#include "affordance_service.h"
#include "annotation_service.h"
#include "http_server.h"
#include "label_studio_fetcher.h"
#include "label_studio_service.h"
#include "model_loader.h"
#include "openapi_conformance.h"
#include "prior_service.h"
#include "recognition_service.h"
#include "sqlite_affordance_repository.h"
#include "sqlite_annotation_repository.h"
#include "sqlite_connection.h"
#include "sqlite_model_repositories.h"
#include "test_paths.h"
#include "training_service.h"

namespace grasp::test {

// The whole HTTP API in this process, wired as main.cpp wires it: SQLite on :memory:, a model
// (the colour test network by default), and the server on an ephemeral port of 127.0.0.1.
class ApiServer {
 public:
  struct Setup {
    bool seed = false;
    // nullptr with load_colour_model false: no model, as while one is loading.
    std::shared_ptr<const GraspClassifier> model;
    bool load_colour_model = true;
    // Networks run on options.threads workers behind a queue of options.queue, as main.cpp
    // sets up; on the HTTP threads without.
    bool workers = false;
    // What the workers time images with (steady_clock when empty).
    InferenceQueue::Clock clock;
    api::ServerOptions options;
  };

  explicit ApiServer(Setup setup)
      : connection_(
            std::make_shared<SqliteConnection>(":memory:", SqliteConnection::Options{setup.seed})),
        repository_(connection_),
        annotation_store_(connection_),
        head_store_(connection_),
        prior_store_(connection_),
        serving_(&prior_store_),
        objects_(repository_),
        affordances_(repository_),
        recognition_(serving_, objects_),
        annotations_(recognition_, annotation_store_),
        training_(serving_, annotation_store_, head_store_),
        priors_(serving_, prior_store_, annotation_store_),
        image_fetcher_(setup.options.label_studio, setup.options.max_body_bytes),
        label_studio_(serving_, recognition_, objects_, affordances_, annotations_, training_,
                      image_fetcher_, setup.options.keep_images),
        server_(
            {serving_, recognition_, affordances_, annotations_, training_, priors_, label_studio_},
            setup.options) {
    if (setup.workers) {
      workers_ = setup.clock
                     ? std::make_unique<InferenceQueue>(setup.options.threads, setup.options.queue,
                                                        setup.clock)
                     : std::make_unique<InferenceQueue>(setup.options.threads, setup.options.queue);
      recognition_.set_workers(workers_.get());
    }
    std::string fingerprint;
    if (!setup.model && setup.load_colour_model && has_model(colour_model_dir())) {
      setup.model = load_model(colour_model_dir(), {});
      fingerprint = fingerprint_of(colour_model_dir());
    }
    if (setup.model) {
      serving_.serve(serving_model(setup.model, fingerprint));
      server_.set_readiness(api::Readiness::kReady);
    } else {
      server_.set_readiness(api::Readiness::kLoading, "loading the model in test");
    }
    port_ = server_.bind("127.0.0.1", 0);
    thread_ = std::thread([this] { server_.listen(); });
    // httplib 0.11 has no wait_until_ready(); stop() before listening would be lost.
    const auto deadline = std::chrono::steady_clock::now() + std::chrono::seconds(10);
    while (!server_.is_running() && std::chrono::steady_clock::now() < deadline) {
      std::this_thread::sleep_for(std::chrono::milliseconds(1));
    }
  }
  ApiServer() : ApiServer(Setup{}) {}

  ~ApiServer() {
    server_.stop();
    thread_.join();
  }

  ApiServer(const ApiServer&) = delete;
  ApiServer& operator=(const ApiServer&) = delete;

  bool running() const { return server_.is_running(); }
  int port() const { return port_; }
  // A client whose every response is checked against /openapi.json (openapi_conformance.h).
  httplib::Client client() const {
    httplib::Client client("127.0.0.1", port_);
    check_responses_against_openapi(client);
    client.set_connection_timeout(5);
    client.set_read_timeout(20);
    client.set_write_timeout(20);
    return client;
  }

  AffordanceService& affordances() { return affordances_; }
  SqliteAffordanceRepository& repository() { return repository_; }
  const ServingModelSlot& serving() const { return serving_; }
  RecognitionService& recognition() { return recognition_; }
  TrainingService& training() { return training_; }
  SqliteAnnotationRepository& annotation_store() { return annotation_store_; }
  api::HttpServer& server() { return server_; }

 private:
  std::unique_ptr<InferenceQueue> workers_;  // outlives the server, whose threads use it
  std::shared_ptr<SqliteConnection> connection_;
  SqliteAffordanceRepository repository_;
  SqliteAnnotationRepository annotation_store_;
  SqliteLearnedHeadRepository head_store_;
  SqlitePriorRepository prior_store_;
  ServingModelSlot serving_;
  ObjectLookup objects_;
  AffordanceService affordances_;
  RecognitionService recognition_;
  AnnotationService annotations_;
  TrainingService training_;
  PriorService priors_;
  api::HttpImageFetcher image_fetcher_;
  LabelStudioService label_studio_;
  api::HttpServer server_;
  int port_ = 0;
  std::thread thread_;
};

inline nlohmann::json json_of(const httplib::Result& result) {
  if (!result) return nullptr;
  return nlohmann::json::parse(result->body, nullptr, false);
}

// Checks the one error shape {"error": {"code", "message", "status"}} and its content.
inline ::testing::AssertionResult is_error(const httplib::Result& result, int status,
                                           const std::string& code, const std::string& text = "") {
  if (!result) {
    return ::testing::AssertionFailure() << "no response: " << httplib::to_string(result.error());
  }
  const auto body = nlohmann::json::parse(result->body, nullptr, false);
  auto failure = [&]() {
    return ::testing::AssertionFailure()
           << "status " << result->status << ", body " << result->body << ": ";
  };
  if (result->status != status) return failure() << "expected status " << status;
  if (result->get_header_value("Content-Type").rfind("application/json", 0) != 0) {
    return failure() << "Content-Type " << result->get_header_value("Content-Type");
  }
  if (!body.is_object() || body.size() != 1 || !body.contains("error")) {
    return failure() << "not {\"error\": ...}";
  }
  const auto& error = body["error"];
  if (!error.is_object() || error.size() != 3 || !error["code"].is_string() ||
      !error["message"].is_string() || !error["status"].is_number_integer()) {
    return failure() << "error needs exactly code, message, status";
  }
  if (error["status"] != status) return failure() << "error.status disagrees with the status";
  if (error["code"] != code) return failure() << "expected code " << code;
  if (error["message"].get<std::string>().find(text) == std::string::npos) {
    return failure() << "expected '" << text << "' in the message";
  }
  return ::testing::AssertionSuccess();
}

}  // namespace grasp::test
