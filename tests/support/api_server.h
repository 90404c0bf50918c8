#pragma once

#include <gtest/gtest.h>
#include <httplib.h>

#include <chrono>
#include <memory>
#include <nlohmann/json.hpp>
#include <string>
#include <thread>

#include "application.h"
#include "model_loader.h"
#include "openapi_conformance.h"
#include "test_paths.h"

namespace grasp::test {

// The whole HTTP API in this process, wired by the Application main.cpp runs: SQLite on
// :memory:, a model (the colour test network by default), and the server on an ephemeral port of
// 127.0.0.1.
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
    Config config;  // the flags the server's limits come from (--max-video-frames, ...)
  };

  explicit ApiServer(Setup setup) : app_(setup.config, parts(setup)), server_(app_.http()) {
    if (setup.workers) app_.start_workers();
    if (setup.model) {
      app_.serve(serving_model(setup.model, ""));
    } else if (setup.load_colour_model && has_model(colour_model_dir())) {
      app_.serve(load_serving_model(colour_model_dir(), {}));
    }
    if (app_.serving().current()) {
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

  AffordanceService& affordances() { return app_.affordances(); }
  SqlAffordanceRepository& repository() { return app_.affordance_store(); }
  const ServingModelSlot& serving() const { return app_.serving(); }
  RecognitionService& recognition() { return app_.recognition(); }
  TrainingService& training() { return app_.training(); }
  SqlAnnotationRepository& annotation_store() { return app_.annotation_store(); }
  SqlLearnedHeadRepository& head_store() { return app_.head_store(); }
  void serve(ServingModel model) { app_.serve(std::move(model)); }
  api::HttpServer& server() { return server_; }

 private:
  static ApplicationParts parts(const Setup& setup) {
    ApplicationParts parts;
    parts.connection =
        std::make_shared<StoreConnection>(":memory:", StoreConnection::Options{setup.seed});
    parts.options = setup.options;
    parts.clock = setup.clock;
    return parts;
  }

  Application app_;
  api::HttpServer& server_;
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
