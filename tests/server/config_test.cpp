#include "config.h"

#include <gtest/gtest.h>

#include <algorithm>
#include <map>
#include <string>
#include <thread>

#include "error.h"

namespace grasp {
namespace {

using Env = std::map<std::string, std::string>;

Config parse(const std::vector<std::string>& args, const Env& env = {}) {
  return parse_config(args, [&env](const char* name) -> const char* {
    auto it = env.find(name);
    return it == env.end() ? nullptr : it->second.c_str();
  });
}

std::string error_of(const std::vector<std::string>& args, const Env& env = {}) {
  try {
    parse(args, env);
  } catch (const Error& e) {
    EXPECT_EQ(e.code(), ErrorCode::kInvalidInput);
    return e.what();
  }
  ADD_FAILURE() << "accepted";
  return "";
}

TEST(ParseConfig, DefaultsServeOnLoopback) {
  const Config c = parse({});
  EXPECT_EQ(c.command, "serve");
  EXPECT_EQ(c.host, "127.0.0.1");
  EXPECT_EQ(c.port, 8080);
  EXPECT_EQ(c.max_body_mb, 32u);
  EXPECT_TRUE(c.api_key.empty());
  const std::size_t cores = std::max(1u, std::thread::hardware_concurrency());
  EXPECT_EQ(c.threads, cores);
  EXPECT_EQ(c.opencv_threads, 1u);  // one worker per core: each forward on its own core
  EXPECT_EQ(c.queue, 32u);
  EXPECT_EQ(c.log_format, "text");
}

TEST(ParseConfig, ReadsTheWorkerQueueAndLogFlags) {
  const Config c = parse({"--queue", "0", "--log-format", "json"}, {{"GRASP_THREADS", "2"}});
  EXPECT_EQ(c.threads, 2u);
  EXPECT_EQ(c.queue, 0u);
  EXPECT_EQ(c.log_format, "json");
  EXPECT_NE(error_of({"--log-format", "xml"}).find("text or json"), std::string::npos);
  EXPECT_NE(error_of({"--queue", "-1"}).find("--queue"), std::string::npos);
}

TEST(ParseConfig, WorkersShareTheCoresBetweenThemUnlessTold) {
  const std::size_t cores = std::max(1u, std::thread::hardware_concurrency());
  EXPECT_EQ(parse({"--threads", "1"}).opencv_threads, cores);
  EXPECT_EQ(parse({"--threads", std::to_string(4 * cores)}).opencv_threads, 1u);
  EXPECT_EQ(parse({"--threads", "1", "--opencv-threads", "3"}).opencv_threads, 3u);
  EXPECT_EQ(parse({}, {{"GRASP_OPENCV_THREADS", "2"}}).opencv_threads, 2u);
  // A one-off command runs one image: OpenCV keeps its default, one thread per core.
  EXPECT_EQ(parse({"recognize", "x.jpg"}).opencv_threads, 0u);
}

TEST(ParseConfig, ReadsEveryServeFlagInBothSpellings) {
  const Config c = parse({"--host", "0.0.0.0", "--port=9000", "--db", "/tmp/x.db", "--models", "m",
                          "--threads", "3", "--max-body-mb=5", "--static", "web", "--api-key",
                          "s3cret", "--max-image-pixels", "1000", "--opencv-threads", "1"});
  EXPECT_EQ(c.host, "0.0.0.0");
  EXPECT_EQ(c.port, 9000);
  EXPECT_EQ(c.db, "/tmp/x.db");
  EXPECT_EQ(c.models, "m");
  EXPECT_EQ(c.threads, 3u);
  EXPECT_EQ(c.max_body_mb, 5u);
  EXPECT_EQ(c.static_dir, "web");
  EXPECT_EQ(c.api_key, "s3cret");
  EXPECT_EQ(c.max_image_pixels, 1000u);
  EXPECT_EQ(c.opencv_threads, 1u);
}

TEST(ParseConfig, TheEnvironmentSetsDefaultsAndFlagsBeatIt) {
  const Env env = {{"GRASP_PORT", "7000"},
                   {"GRASP_API_KEY", "k"},
                   {"GRASP_MAX_BODY_MB", "2"},
                   {"GRASP_DB", "env.db"}};
  const Config from_env = parse({}, env);
  EXPECT_EQ(from_env.port, 7000);
  EXPECT_EQ(from_env.api_key, "k");
  EXPECT_EQ(from_env.max_body_mb, 2u);
  EXPECT_EQ(from_env.db, "env.db");
  EXPECT_EQ(parse({"--port", "7001"}, env).port, 7001);
}

TEST(ParseConfig, ReadsTheOneShotCommands) {
  const Config r = parse({"recognize", "photo.jpg", "--object", "mug", "--roi", "1,2,30,40",
                          "--affordance", "uniform", "--smoothing", "0.25"});
  EXPECT_EQ(r.command, "recognize");
  ASSERT_EQ(r.files.size(), 1u);
  EXPECT_EQ(r.files[0], "photo.jpg");
  EXPECT_EQ(r.object, "mug");
  EXPECT_EQ(r.roi, "1,2,30,40");
  EXPECT_EQ(r.affordance, "uniform");
  EXPECT_DOUBLE_EQ(r.smoothing, 0.25);
  const Config i = parse({"import-csv", "a.csv", "--replace"});
  EXPECT_EQ(i.command, "import-csv");
  EXPECT_TRUE(i.replace);
  EXPECT_TRUE(parse({"export-csv"}).files.empty());
  EXPECT_EQ(parse({"--help"}).command, "help");
}

TEST(ParseConfig, BadValuesNameTheFlag) {
  EXPECT_NE(error_of({"--port", "70000"}).find("--port"), std::string::npos);
  EXPECT_NE(error_of({"--port", "-1"}).find("--port"), std::string::npos);
  EXPECT_NE(error_of({"--threads", "0"}).find("--threads"), std::string::npos);
  EXPECT_NE(error_of({"--opencv-threads", "-2"}).find("--opencv-threads"), std::string::npos);
  EXPECT_NE(error_of({"--max-body-mb", "lots"}).find("--max-body-mb"), std::string::npos);
  EXPECT_NE(error_of({"--smoothing", "2"}).find("--smoothing"), std::string::npos);
  EXPECT_NE(error_of({"--port"}).find("needs a value"), std::string::npos);
  EXPECT_NE(error_of({"--colour", "red"}).find("unknown flag --colour"), std::string::npos);
  EXPECT_NE(error_of({"dance"}).find("unknown command 'dance'"), std::string::npos);
  EXPECT_NE(error_of({"recognize"}).find("one IMAGE"), std::string::npos);
  EXPECT_NE(error_of({"import-csv"}).find("one CSV"), std::string::npos);
  EXPECT_NE(error_of({"serve", "extra"}).find("extra"), std::string::npos);
  EXPECT_NE(error_of({}, {{"GRASP_PORT", "http"}}).find("GRASP_PORT"), std::string::npos);
}

}  // namespace
}  // namespace grasp
