// GET /metrics in the Prometheus text format, and X-Request-Id on every response.
#include <gtest/gtest.h>

#include <regex>
#include <set>
#include <sstream>

#include "api_server.h"
#include "metrics.h"
#include "metrics_text.h"
#include "test_images.h"

namespace grasp {
namespace {

using test::json_of;

using test::sample;

// Every line is a comment (# HELP / # TYPE) or a sample whose family was declared by TYPE.
::testing::AssertionResult well_formed(const std::string& text) {
  static const std::regex kSample(
      R"(^([a-zA-Z_:][a-zA-Z0-9_:]*)(\{([a-zA-Z_][a-zA-Z0-9_]*="([^"\\]|\\.)*",?)*\})? (-?[0-9.eE+-]+|\+Inf|NaN)$)");
  static const std::regex kType(R"(^# TYPE ([a-zA-Z_:][a-zA-Z0-9_:]*) (counter|gauge|histogram)$)");
  static const std::regex kHelp(R"(^# HELP ([a-zA-Z_:][a-zA-Z0-9_:]*) .+$)");
  std::set<std::string> typed, helped;
  std::istringstream lines(text);
  for (std::string line; std::getline(lines, line);) {
    std::smatch m;
    if (std::regex_match(line, m, kHelp)) {
      helped.insert(m[1]);
    } else if (std::regex_match(line, m, kType)) {
      if (!helped.count(m[1])) return ::testing::AssertionFailure() << "TYPE before HELP: " << line;
      typed.insert(m[1]);
    } else if (std::regex_match(line, m, kSample)) {
      std::string family = m[1];
      for (const char* suffix : {"_bucket", "_sum", "_count"}) {
        const std::string s = suffix;
        if (!typed.count(family) && family.size() > s.size() &&
            family.compare(family.size() - s.size(), s.size(), s) == 0) {
          family.erase(family.size() - s.size());
        }
      }
      if (!typed.count(family)) return ::testing::AssertionFailure() << "untyped: " << line;
    } else {
      return ::testing::AssertionFailure() << "not exposition format: '" << line << "'";
    }
  }
  return ::testing::AssertionSuccess();
}

class MetricsTest : public ::testing::Test {
 protected:
  MetricsTest() : server_(setup()) {}
  static test::ApiServer::Setup setup() {
    test::ApiServer::Setup s;
    s.seed = true;
    return s;
  }
  std::string scrape() {
    auto result = server_.client().Get("/metrics");
    EXPECT_TRUE(result);
    if (!result) return "";
    EXPECT_EQ(result->status, 200);
    EXPECT_EQ(result->get_header_value("Content-Type"), "text/plain; version=0.0.4");
    return result->body;
  }
  test::ApiServer server_;
};

TEST_F(MetricsTest, FormatAndFamilies) {
  server_.client().Get("/v1/objects");
  const std::string text = scrape();
  EXPECT_TRUE(well_formed(text)) << text;
  for (const char* family :
       {"grasp_http_requests_total counter", "grasp_http_request_duration_seconds histogram",
        "grasp_recognition_stage_seconds histogram", "grasp_http_requests_in_flight gauge",
        "grasp_model_load_seconds gauge", "grasp_affordance_revision gauge"}) {
    EXPECT_NE(text.find(std::string("# TYPE ") + family), std::string::npos) << family;
  }
  // The scrape itself is in flight while it renders.
  EXPECT_EQ(sample(text, "grasp_http_requests_in_flight"), 1);
}

TEST_F(MetricsTest, CountsMove) {
  auto client = server_.client();
  const std::string ok =
      R"(grasp_http_requests_total{method="GET",route="/v1/objects",status="200"})";
  const std::string missing =
      R"~(grasp_http_requests_total{method="GET",route="/v1/objects/([^/]+)",status="404"})~";
  for (int i = 0; i < 3; ++i) client.Get("/v1/objects");
  client.Get("/v1/objects/no-such-thing");
  std::string text = scrape();
  EXPECT_EQ(sample(text, ok), 3);
  EXPECT_EQ(sample(text, missing), 1);
  EXPECT_EQ(sample(text, R"(grasp_http_request_duration_seconds_count{route="/v1/objects"})"), 3);
  EXPECT_EQ(
      sample(text, R"(grasp_http_request_duration_seconds_bucket{route="/v1/objects",le="+Inf"})"),
      3);

  const double revision = sample(text, "grasp_affordance_revision");
  EXPECT_EQ(revision, server_.affordances().revision());
  client.Post("/v1/objects/mug/observations", R"({"grasp": "tripod"})", "application/json");
  client.Get("/v1/objects");
  text = scrape();
  EXPECT_EQ(sample(text, ok), 4);
  EXPECT_EQ(sample(text, "grasp_affordance_revision"), revision + 1);
}

TEST_F(MetricsTest, RecognitionStagesAreTimed) {
  if (!server_.serving().current()) GTEST_SKIP() << "no colour test model";
  auto client = server_.client();
  const std::string png = test::encode(test::solid(16, 16, test::kRed), ".png");
  ASSERT_EQ(client.Post("/v1/recognize?object=mug", png, "image/png")->status, 200);
  ASSERT_EQ(client.Post("/v1/recognize?object=mug", png, "image/png")->status, 200);
  const std::string text = scrape();
  EXPECT_TRUE(well_formed(text)) << text;
  for (const char* stage : {"database", "fuse"}) {
    EXPECT_EQ(
        sample(text, std::string("grasp_recognition_stage_seconds_count{stage=\"") + stage + "\"}"),
        2)
        << stage << "\n"
        << text;
  }
}

TEST(MetricsRender, EscapesLabelsAndAccumulatesBuckets) {
  api::Metrics metrics;
  metrics.record_request("GET", "a\"b\\c\nd", 200, 0.003);
  metrics.record_request("GET", "a\"b\\c\nd", 200, 0.3);
  const std::string text = metrics.render({});
  EXPECT_TRUE(well_formed(text)) << text;
  EXPECT_NE(text.find(R"(route="a\"b\\c\nd")"), std::string::npos) << text;
  EXPECT_EQ(
      sample(text, R"(grasp_http_request_duration_seconds_bucket{route="a\"b\\c\nd",le="0.001"})"),
      0);
  EXPECT_EQ(
      sample(text, R"(grasp_http_request_duration_seconds_bucket{route="a\"b\\c\nd",le="0.005"})"),
      1);
  EXPECT_EQ(
      sample(text, R"(grasp_http_request_duration_seconds_bucket{route="a\"b\\c\nd",le="0.5"})"),
      2);
  EXPECT_EQ(
      sample(text, R"(grasp_http_request_duration_seconds_bucket{route="a\"b\\c\nd",le="+Inf"})"),
      2);
}

// The method is the client's token: counted under a fixed set of labels, so that clients
// sending a new token each time cannot grow /metrics without bound.
TEST(MetricsRender, MethodsOutsideTheKnownOnesShareOneLabel) {
  api::Metrics metrics;
  for (int i = 0; i < 100; ++i) metrics.record_request("Q" + std::to_string(i), "unrouted", 405, 0);
  metrics.record_request("DELETE", "unrouted", 405, 0);
  const std::string text = metrics.render({});
  EXPECT_EQ(
      sample(text, R"(grasp_http_requests_total{method="other",route="unrouted",status="405"})"),
      100);
  EXPECT_EQ(
      sample(text, R"(grasp_http_requests_total{method="DELETE",route="unrouted",status="405"})"),
      1);
  EXPECT_EQ(text.find("Q42"), std::string::npos);
}

TEST_F(MetricsTest, EveryResponseHasARequestId) {
  auto client = server_.client();
  std::set<std::string> ids;
  for (const char* path : {"/health", "/v1/objects", "/v1/objects/none", "/no/route"}) {
    auto result = client.Get(path);
    ASSERT_TRUE(result) << path;
    const std::string id = result->get_header_value("X-Request-Id");
    EXPECT_EQ(id.size(), 16u) << path;
    ids.insert(id);
  }
  auto post = client.Post("/v1/nothing", "x", "text/plain");  // 404 from the head alone
  ASSERT_TRUE(post);
  EXPECT_FALSE(post->get_header_value("X-Request-Id").empty());
  ids.insert(post->get_header_value("X-Request-Id"));
  EXPECT_EQ(ids.size(), 5u);
}

TEST_F(MetricsTest, ASaneClientIdIsEchoedAndOthersReplaced) {
  auto client = server_.client();
  auto echoed = client.Get("/health", {{"X-Request-Id", "robot-7:frame-42"}});
  ASSERT_TRUE(echoed);
  EXPECT_EQ(echoed->get_header_value("X-Request-Id"), "robot-7:frame-42");
  auto replaced = client.Get("/health", {{"X-Request-Id", "<script>alert(1)</script>"}});
  ASSERT_TRUE(replaced);
  EXPECT_EQ(replaced->get_header_value("X-Request-Id").size(), 16u);
  auto error = client.Get("/v1/objects/none", {{"X-Request-Id", "trace-1"}});
  ASSERT_TRUE(error);
  EXPECT_EQ(error->status, 404);
  EXPECT_EQ(error->get_header_value("X-Request-Id"), "trace-1");
}

}  // namespace
}  // namespace grasp
