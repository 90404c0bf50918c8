// Every bad input gets the one error shape {"error": {"code", "message", "status"}} with the
// right status and a message naming the problem, and changes nothing.
#include <gtest/gtest.h>

#include <chrono>
#include <map>

#include "api_server.h"
#include "http_errors.h"
#include "http_server.h"
#include "http_util.h"
#include "openapi.h"
#include "raw_http.h"
#include "test_images.h"

namespace grasp {
namespace {

using nlohmann::json;
using test::encode;
using test::is_error;
using test::json_of;
using test::raw_exchange;
using test::solid;

httplib::MultipartFormDataItems form(const std::string& image, const std::string& object = "mug") {
  return {{"image", image, "upload", "application/octet-stream"}, {"object", object, "", ""}};
}

class ApiErrorsTest : public ::testing::Test {
 protected:
  void SetUp() override {
    GRASP_REQUIRE_MODEL(test::colour_model_dir());
    test::ApiServer::Setup setup;
    setup.options.max_body_bytes = 1u << 20;
    server_ = std::make_unique<test::ApiServer>(setup);
    ObjectEdit mug;
    mug.name = "mug";
    mug.counts = NamedValues{{"medium_wrap", 1}};
    server_->affordances().put(mug, {});
    revision_ = server_->affordances().revision();
    csv_ = server_->affordances().export_csv(AffordanceKind::kVaried);
  }

  // Nothing a failed request did may be visible afterwards.
  void expect_unchanged() {
    EXPECT_EQ(server_->affordances().revision(), revision_);
    EXPECT_EQ(server_->affordances().export_csv(AffordanceKind::kVaried), csv_);
  }

  httplib::Result put_json(const std::string& path, const std::string& body,
                           const httplib::Headers& headers = {}) {
    return server_->client().Put(path.c_str(), headers, body, "application/json");
  }
  httplib::Result post_json(const std::string& path, const std::string& body) {
    return server_->client().Post(path.c_str(), body, "application/json");
  }

  std::unique_ptr<test::ApiServer> server_;
  std::int64_t revision_ = 0;
  std::string csv_;
};

TEST_F(ApiErrorsTest, UnknownRoutesAndMethodsGetTheErrorShape) {
  auto client = server_->client();
  EXPECT_TRUE(is_error(client.Get("/v3/nothing"), 404, "not_found", "no route GET /v3/nothing"));
  // A path served with other methods: 405, naming them, in the body and in Allow.
  const auto wrong = client.Delete("/v1/grasp-types", {{"X-Request-Id", "trace-9"}});
  EXPECT_TRUE(is_error(wrong, 405, "method_not_allowed",
                       "DELETE is not a method of /v1/grasp-types: it takes GET, HEAD"));
  EXPECT_EQ(wrong->get_header_value("Allow"), "GET, HEAD, OPTIONS");
  EXPECT_EQ(wrong->get_header_value("X-Request-Id"), "trace-9") << "refused from the head too";
  const auto get_recognize = client.Get("/v1/recognize");
  EXPECT_TRUE(is_error(get_recognize, 405, "method_not_allowed", "it takes POST"));
  EXPECT_EQ(get_recognize->get_header_value("Allow"), "POST, OPTIONS");
  EXPECT_EQ(client.Post("/v1/objects/mug", "{}", "application/json")->get_header_value("Allow"),
            "GET, HEAD, PUT, DELETE, OPTIONS");
  EXPECT_TRUE(is_error(client.Get("/v1/objects/ghost"), 404, "not_found", "ghost"));
  // OPTIONS says what a path of the API takes, without a key or a CORS origin (RFC 9110 9.3.7).
  const auto options = client.Options("/v1/objects/mug");
  ASSERT_TRUE(options);
  EXPECT_EQ(options->status, 204);
  EXPECT_EQ(options->get_header_value("Allow"), "GET, HEAD, PUT, DELETE, OPTIONS");
  EXPECT_FALSE(options->has_header("Access-Control-Allow-Origin"));
  EXPECT_TRUE(is_error(client.Options("/v3/nothing"), 404, "not_found"));
  // "OPTIONS *" asks about the server as a whole (RFC 9112 3.2.4); no other method takes "*".
  const std::string server_wide =
      raw_exchange(server_->port(), "OPTIONS * HTTP/1.1\r\nHost: x\r\nConnection: close\r\n\r\n");
  EXPECT_EQ(server_wide.rfind("HTTP/1.1 204", 0), 0u) << server_wide;
  EXPECT_NE(server_wide.find("Allow: GET, HEAD, POST, PUT, DELETE, OPTIONS\r\n"), std::string::npos)
      << server_wide;
  // HTTP/1.0 keep-alive in any spelling carries the next request (RFC 9110 7.6.1).
  const std::string kept = raw_exchange(
      server_->port(),
      "GET /health HTTP/1.0\r\nConnection: keep-alive\r\n\r\nGET /health HTTP/1.0\r\n\r\n");
  EXPECT_EQ(kept.find("HTTP/1.1 200"), 0u) << kept;
  EXPECT_NE(kept.find("HTTP/1.1 200", 1), std::string::npos) << kept;
  // A HEAD refused from its head has a GET's headers and no content (RFC 9110 9.3.2).
  const std::string head = raw_exchange(
      server_->port(), "HEAD /v1/recognize HTTP/1.1\r\nHost: x\r\nConnection: close\r\n\r\n");
  EXPECT_EQ(head.rfind("HTTP/1.1 405", 0), 0u) << head;
  EXPECT_NE(head.find("Content-Length: "), std::string::npos) << head;
  EXPECT_EQ(head.size(), head.find("\r\n\r\n") + 4) << head;
  // So is one refused while its headers are read (an empty If-Match, two Hosts).
  for (const char* headers : {"Host: x\r\nIf-Match:\r\n", "Host: x\r\nHost: y\r\n"}) {
    const std::string refused = raw_exchange(
        server_->port(), std::string("HEAD /v1/objects HTTP/1.1\r\n") + headers + "\r\n");
    EXPECT_EQ(refused.rfind("HTTP/1.1 400", 0), 0u) << refused;
    EXPECT_EQ(refused.size(), refused.find("\r\n\r\n") + 4) << refused;
  }
  // "%u0075" is no percent-encoding: the path names "m%u0075g", not the mug.
  const std::string u_escape = raw_exchange(
      server_->port(), "GET /v1/objects/m%u0075g HTTP/1.1\r\nHost: x\r\nConnection: close\r\n\r\n");
  EXPECT_EQ(u_escape.rfind("HTTP/1.1 404", 0), 0u) << u_escape;
  EXPECT_NE(u_escape.find("m%u0075g"), std::string::npos) << u_escape;
  const std::string get_star =
      raw_exchange(server_->port(), "GET * HTTP/1.1\r\nHost: x\r\nConnection: close\r\n\r\n");
  EXPECT_EQ(get_star.rfind("HTTP/1.1 400", 0), 0u) << get_star;
  EXPECT_NE(get_star.find("or * with OPTIONS"), std::string::npos) << get_star;
}

// A form on a route that reads none would reach its handler as an empty body (the HTTP library
// moves the fields out of it): "send a JSON object", or an optional body's defaults. 415 instead.
TEST_F(ApiErrorsTest, AFormWhereNoneIsReadIs415) {
  auto client = server_->client();
  const httplib::MultipartFormDataItems form = {{"held_out", "0.5", "", ""}};
  for (const char* path : {"/v1/models/train", "/v1/instructions/parse", "/v1/evaluate",
                           "/v1/objects/mug/observations"}) {
    SCOPED_TRACE(path);
    EXPECT_TRUE(is_error(client.Post(path, form), 415, "unsupported_media_type",
                         "reads no multipart form"));
  }
  EXPECT_EQ(json_of(client.Get("/v1/models/train"))["state"], "idle");
  // A route that takes several kinds of body needs its type named; curl -d's is said as sent.
  EXPECT_TRUE(is_error(
      client.Post("/v1/recognize", "{\"image\": \"\"}", "application/x-www-form-urlencoded"), 415,
      "unsupported_media_type",
      "Content-Type 'application/x-www-form-urlencoded' (curl -d's default) is not accepted"));
  // A media type's case means nothing (RFC 9110 8.3.1).
  const auto upper =
      client.Post("/v1/recognize", encode(solid(32, 32, test::kRed), ".png"), "Image/PNG");
  ASSERT_TRUE(upper);
  EXPECT_EQ(upper->status, 200) << upper->body;
  expect_unchanged();
}

// A field that takes one value, sent twice, is refused: which of the two was meant cannot be
// told (the HTTP library would take the first part, JSON the last key).
TEST_F(ApiErrorsTest, AFieldGivenTwiceIsRefused) {
  auto client = server_->client();
  const std::string png = encode(solid(32, 32, test::kRed), ".png");
  auto twice = form(png);
  twice.push_back({"object", "cup", "", ""});
  EXPECT_TRUE(is_error(client.Post("/v1/recognize", twice), 400, "invalid_input",
                       "the form has 2 \"object\" parts; send it once"));
  EXPECT_TRUE(is_error(client.Post("/v1/recognize?object=mug&object=cup",
                                   httplib::MultipartFormDataItems{
                                       {"image", png, "upload", "application/octet-stream"}}),
                       400, "invalid_input", "the query gives \"object\" 2 times"));
  EXPECT_TRUE(is_error(client.Post("/v1/recognize?smoothing=0.1&smoothing=0.2",
                                   encode(solid(32, 32, test::kRed), ".png"), "image/png"),
                       400, "invalid_input",
                       "the query gives \"smoothing\" 2 times; give it once"));
  EXPECT_TRUE(
      is_error(post_json("/v1/recognize", R"({"image": "AAAA", "object": "mug", "object": "cup"})"),
               400, "invalid_input", "gives \"object\" twice in one object"));
  auto label = form(png);
  label.push_back({"grasp", "medium_wrap", "", ""});
  label.push_back({"image", png, "second.png", "image/png"});
  EXPECT_TRUE(is_error(client.Post("/v1/annotations", label), 400, "invalid_input",
                       "more than one \"image\" part"));
  EXPECT_TRUE(is_error(client.Get("/v1/annotations?object=mug&object=cup"), 400, "invalid_input",
                       "the query gives \"object\" 2 times"));
  EXPECT_TRUE(is_error(client.Get("/v1/affordances.csv?layout=tasks&layout=reference"), 400,
                       "invalid_input", "\"layout\" 2 times"));
  EXPECT_TRUE(
      is_error(client.Put("/v1/affordances.csv?replace=false&replace=true", csv_, "text/csv"), 400,
               "invalid_input", "\"replace\" 2 times"));
  // The query as written: two identical pairs are two (the library keeps one), a value keeps
  // what follows its first '=' (the library reads the last part), a pair needs a name.
  EXPECT_TRUE(is_error(client.Get("/v1/annotations?object=mug&object=mug"), 400, "invalid_input",
                       "the query gives \"object\" 2 times"));
  EXPECT_TRUE(is_error(client.Get("/v1/affordances.csv?layout=tasks=reference"), 400,
                       "invalid_input", "layout must be"));
  EXPECT_TRUE(is_error(client.Get("/v1/annotations?=mug"), 400, "invalid_input",
                       "a pair without a name (\"=mug\")"));
  const auto empty_pairs = client.Get("/v1/annotations?limit=5&&offset=0&");
  ASSERT_TRUE(empty_pairs);
  EXPECT_EQ(empty_pairs->status, 200);
  EXPECT_EQ(nlohmann::json::parse(empty_pairs->body)["limit"], 5);
  // Only %XX decodes: httplib's %uXXXX would have read "%u006fbject" as "object".
  EXPECT_TRUE(is_error(client.Get("/v1/annotations?%u006fbject=mug"), 400, "invalid_input",
                       "unknown field \"%u006fbject\""));
  // A '?' inside the query is the query's (the library refused the line as malformed).
  const auto question = client.Get("/v1/annotations?object=what?&limit=1");
  ASSERT_TRUE(question);
  EXPECT_EQ(question->status, 200);
  EXPECT_TRUE(
      is_error(client.Get("/v1/grasp-types?a?b"), 400, "invalid_input", "unknown field \"a?b\""));
  // A count is digits, not what strtoull takes ("+5", " 5").
  // Nor 0, which would list the whole table past the page's cap.
  for (const char* limit : {"+5", "%205", "-0", "5%20", "0x5", "0", "10001"}) {
    EXPECT_TRUE(is_error(client.Get(std::string("/v1/annotations?limit=") + limit), 400,
                         "invalid_input", "limit must be a whole number"))
        << limit;
  }
  EXPECT_TRUE(is_error(client.Get("/v1/annotations?limit=0&offset=50"), 400, "invalid_input",
                       "limit must be a whole number from 1 to 10000"));
  // An image is the body's: "?image=" is not a field the form forgot.
  EXPECT_TRUE(is_error(client.Post("/v1/recognize?image=x",
                                   httplib::MultipartFormDataItems{
                                       {"image", png, "upload", "application/octet-stream"}}),
                       400, "invalid_input", "\"image\" is sent in the body"));
  expect_unchanged();
}

// A query parameter a route does not read is refused, as a misspelt form field is: a filter
// "?subjet=3" would otherwise list every annotation, "?replace=ture" import without replacing.
TEST_F(ApiErrorsTest, AQueryParameterNoRouteReadsIsRefused) {
  auto client = server_->client();
  EXPECT_TRUE(is_error(client.Get("/v1/annotations?subjet=3"), 400, "invalid_input",
                       "unknown field \"subjet\" (known: object, subject, exclude_subject, "
                       "source, purpose, limit, offset)"));
  EXPECT_TRUE(is_error(client.Get("/v1/grasp-types?limit=1"), 400, "invalid_input",
                       "unknown field \"limit\" (GET /v1/grasp-types reads no query parameters)"));
  EXPECT_TRUE(is_error(client.Get("/v1/objects?limt=1"), 400, "invalid_input",
                       "unknown field \"limt\" (known: limit, offset)"));
  EXPECT_TRUE(is_error(client.Put("/v1/objects/mug?force=1",
                                  R"({"affordance": {"medium_wrap": 1}})", "application/json"),
                       400, "invalid_input", "unknown field \"force\""));
  EXPECT_TRUE(is_error(client.Put("/v1/affordances.csv?replce=true", csv_, "text/csv"), 400,
                       "invalid_input", "unknown field \"replce\" (known: replace)"));
  EXPECT_TRUE(is_error(client.Get("/v1/models?verbose=1"), 400, "invalid_input",
                       "unknown field \"verbose\""));
  // A probe's, a scraper's or the document's query is ignored (a cache-buster, Prometheus's
  // params); what a route reads still works, and a protocol's paths are its clients' to query.
  for (const char* path : {"/health?ts=1", "/metrics?format=prometheus", "/openapi.json?v=2"}) {
    const auto probe = client.Get(path);
    ASSERT_TRUE(probe);
    EXPECT_EQ(probe->status, 200) << path;
  }
  const auto listed = client.Get("/v1/annotations?subject=3&subject=4&limit=2");
  ASSERT_TRUE(listed);
  EXPECT_EQ(listed->status, 200);
  const auto ready = client.Get("/v2/health/live?client=triton");
  ASSERT_TRUE(ready);
  EXPECT_EQ(ready->status, 200);
  expect_unchanged();
}

// The table and the handlers agree: each parameter a route declares, sent with a valid value, is
// taken (a name the table misspells would be refused), and a handler reading a name the table
// lacks is an internal error on its every request (DeclaredQuery), which no answer here may be.
TEST_F(ApiErrorsTest, EveryQueryParameterARouteDeclaresIsOneItReads) {
  auto client = server_->client();
  const std::map<std::string, std::string> valid = {
      {"object", "mug"},    {"subject", "s1"},        {"exclude_subject", "s2"},
      {"source", "lab"},    {"purpose", "training"},  {"limit", "1"},
      {"offset", "0"},      {"affordance", "varied"}, {"layout", "reference"},
      {"replace", "false"}, {"format", "json"}};
  int checked = 0;
  for (const auto& route : api::registered_routes()) {
    if (!route.checks_query) continue;
    // A route that declares none is called without a query: its handler must read none.
    std::string path = api::path_template(route.pattern) + "?";
    for (const auto& segment : {"{name}", "{task}", "{id}"}) {
      const auto at = path.find(segment);
      if (at != std::string::npos) path.replace(at, std::string(segment).size(), "mug");
    }
    if (route.method == "DELETE" || route.pattern.find("(\\d+)") != std::string::npos) continue;
    for (const auto& parameter : api::declared_parameters(route.query)) {
      const std::string name(parameter.name);
      ASSERT_TRUE(valid.count(std::string(name))) << name << " of " << route.pattern;
      path += std::string(name) + "=" + valid.at(std::string(name)) + "&";
    }
    httplib::Result answer = route.method == "GET" ? client.Get(path)
                             : route.method == "PUT"
                                 ? client.Put(path, "no,csv\nat all", "text/csv")
                                 : client.Post(path, "", "application/json");
    ASSERT_TRUE(answer) << path;
    EXPECT_EQ(answer->body.find("unknown field"), std::string::npos)
        << path << ": " << answer->body;
    EXPECT_NE(answer->status, 500) << path << ": " << answer->body;
    ++checked;
  }
  EXPECT_GE(checked, 15);
  expect_unchanged();  // the import's body is no table, so nothing was written
}

// A write whose target has no ETag cannot hold an If-Match naming one: 412, and nothing done.
TEST_F(ApiErrorsTest, AnIfMatchOnAWriteWithoutAnETagIs412) {
  auto client = server_->client();
  const std::string png = encode(solid(32, 32, test::kRed), ".png");
  // Read as a conditional write reads it: two lines, a tag never written, or If-Match beside
  // If-None-Match (which would skip it), are 400.
  EXPECT_TRUE(
      is_error(client.Post("/v1/annotations?grasp=medium_wrap",
                           {{"If-Match", "\"r1\""}, {"If-None-Match", "*"}}, png, "image/png"),
               400, "invalid_input", "not both"));
  EXPECT_TRUE(
      is_error(client.Delete("/v1/annotations/1", {{"If-Match", "*"}, {"If-Match", "\"r5\""}}), 400,
               "invalid_input", "on one line"));
  EXPECT_TRUE(is_error(client.Delete("/v1/models/prior", {{"If-Match", "\"r02\""}}), 400,
                       "invalid_input", "an ETag this server sent"));
  httplib::Headers stale = {{"If-Match", "\"r1\""}};
  EXPECT_TRUE(is_error(client.Post("/v1/annotations?grasp=medium_wrap", stale, png, "image/png"),
                       412, "precondition_failed", "has no ETag for If-Match to match"));
  EXPECT_TRUE(is_error(client.Delete("/v1/annotations/1", stale), 412, "precondition_failed"));
  EXPECT_TRUE(is_error(client.Delete("/v1/models/prior", stale), 412, "precondition_failed"));
  // Nor can "only if nothing is there" (RFC 9110 13.1.2): the prior, a label's collection are.
  const httplib::Headers absent = {{"If-None-Match", "*"}};
  EXPECT_TRUE(is_error(client.Delete("/v1/models/prior", absent), 412, "precondition_failed",
                       "If-None-Match: * cannot hold"));
  EXPECT_TRUE(is_error(client.Post("/v1/annotations?grasp=medium_wrap", absent, png, "image/png"),
                       412, "precondition_failed", "If-None-Match: * cannot hold"));
  EXPECT_TRUE(is_error(client.Post("/v1/models/train", absent, "{}", "application/json"), 412,
                       "precondition_failed"));
  expect_unchanged();
  // "*" asks only that something be there, which a write's own answer tells.
  const auto any = client.Delete("/v1/annotations/1", {{"If-Match", "*"}});
  ASSERT_TRUE(any);
  EXPECT_EQ(any->status, 404);
}

// The table's reads answer 304 to their own ETag, as an object's and a task's do.
TEST_F(ApiErrorsTest, TheListAndTheCsvAnswer304ToTheirETag) {
  auto client = server_->client();
  for (const char* path : {"/v1/objects", "/v1/affordances.csv"}) {
    const auto first = client.Get(path);
    ASSERT_TRUE(first);
    ASSERT_EQ(first->status, 200) << path;
    const std::string tag = first->get_header_value("ETag");
    const auto again = client.Get(path, {{"If-None-Match", tag}});
    ASSERT_TRUE(again);
    EXPECT_EQ(again->status, 304) << path;
    EXPECT_EQ(again->get_header_value("ETag"), tag) << path;
    EXPECT_TRUE(again->body.empty()) << path;
    const auto other = client.Get(path, {{"If-None-Match", "\"r999\""}});
    ASSERT_TRUE(other);
    EXPECT_EQ(other->status, 200) << path;
  }
}

// Range is dropped from every request, so no answer says ranges are served (httplib's HEAD did).
TEST_F(ApiErrorsTest, EveryAnswerSaysNoRangesAreServed) {
  auto client = server_->client();
  const std::string etag = client.Get("/v1/objects/mug")->get_header_value("ETag");
  std::vector<std::pair<std::string, httplib::Result>> answers;
  answers.emplace_back("HEAD /v1/objects", client.Head("/v1/objects"));
  answers.emplace_back("HEAD /health", client.Head("/health"));
  answers.emplace_back("GET /v1/objects", client.Get("/v1/objects"));
  answers.emplace_back("GET /v1/objects/ghost", client.Get("/v1/objects/ghost"));
  answers.emplace_back("GET 304", client.Get("/v1/objects/mug", {{"If-None-Match", etag}}));
  answers.emplace_back("DELETE /nothing", client.Delete("/nothing"));  // refused before routing
  for (const auto& [what, answer] : answers) {
    ASSERT_TRUE(answer) << what;
    EXPECT_EQ(answer->get_header_value_count("Accept-Ranges"), 1u) << what;
    EXPECT_EQ(answer->get_header_value("Accept-Ranges"), "none") << what;
  }
}

TEST_F(ApiErrorsTest, AnAnnotationIdBeyond64BitsIsNotFound) {
  auto client = server_->client();
  // The route admits any run of digits; this one overflows std::int64_t.
  const std::string path = "/v1/annotations/99999999999999999999";
  EXPECT_TRUE(is_error(client.Get(path), 404, "not_found", "no annotation 99999999999999999999"));
  EXPECT_TRUE(is_error(client.Delete(path), 404, "not_found", "no annotation"));
  EXPECT_TRUE(is_error(client.Get("/v1/annotations/9223372036854775808"), 404, "not_found"));
}

// A message may quote what the client sent; half a megabyte of it comes back as a kilobyte.
TEST_F(ApiErrorsTest, AMessageQuotingHugeInputIsCutShort) {
  auto client = server_->client();
  const std::string png = encode(solid(8, 8, test::kRed), ".png");
  const json body = {{"image", test::base64(png)}, {"affordance", std::string(500000, 'q')}};
  const auto answer = client.Post("/v1/recognize", body.dump(), "application/json");
  EXPECT_TRUE(is_error(answer, 400, "invalid_input", "affordance must be"));
  ASSERT_TRUE(answer);
  EXPECT_LT(answer->body.size(), 1200u);
  const std::string message = json::parse(answer->body)["error"]["message"];
  EXPECT_LE(message.size(), api::kMaxMessageBytes);
  EXPECT_NE(message.find("qqq... (5000"), std::string::npos) << message;
}

TEST(BoundedMessage, CutsAtACharacterAndSaysHowLongItWas) {
  EXPECT_EQ(api::bounded_message("short"), "short");
  std::string umlauts;
  for (int i = 0; i < 1000; ++i) umlauts += "\xc3\xbc";  // 2000 bytes of two-byte characters
  const std::string cut = api::bounded_message(umlauts);
  EXPECT_LE(cut.size(), api::kMaxMessageBytes);
  const std::string note = "... (2000 bytes)";
  ASSERT_GT(cut.size(), note.size());
  EXPECT_EQ(cut.substr(cut.size() - note.size()), note);
  EXPECT_EQ((cut.size() - note.size()) % 2, 0u) << "a character was cut in two";
}

TEST_F(ApiErrorsTest, CorruptTruncatedEmptyAndNonImageUploadsNameTheProblem) {
  auto client = server_->client();
  const std::string png = encode(solid(64, 64, test::kRed), ".png");
  const std::string jpeg = encode(solid(64, 64, test::kRed), ".jpg");
  std::string corrupt = png;
  for (std::size_t i = 45; i < 60; ++i) corrupt[i] = static_cast<char>(~corrupt[i]);

  EXPECT_TRUE(is_error(client.Post("/v1/recognize", form(corrupt)), 400, "invalid_input",
                       "png image is corrupt"));
  EXPECT_TRUE(is_error(client.Post("/v1/recognize", form(jpeg.substr(0, jpeg.size() / 2))), 400,
                       "invalid_input", "JPEG image is truncated"));
  EXPECT_TRUE(is_error(client.Post("/v1/recognize", form(png.substr(0, png.size() / 2))), 400,
                       "invalid_input", "png"));
  EXPECT_TRUE(
      is_error(client.Post("/v1/recognize", form("")), 400, "invalid_input", "image is empty"));
  EXPECT_TRUE(is_error(client.Post("/v1/recognize", form("just some text")), 415,
                       "unsupported_media_type", "JPEG, PNG, BMP or WebP"));
  EXPECT_TRUE(
      is_error(client.Post("/v1/recognize", "", "image/png"), 400, "invalid_input", "empty"));
  EXPECT_TRUE(is_error(client.Post("/v1/recognize", "GIF89a....", "image/gif"), 415,
                       "unsupported_media_type"));
  expect_unchanged();
}

TEST_F(ApiErrorsTest, MalformedRecognizeRequestsAre400Or415) {
  auto client = server_->client();
  const std::string png = encode(solid(32, 32, test::kRed), ".png");
  EXPECT_TRUE(is_error(client.Post("/v1/recognize", "object=mug", "text/plain"), 415,
                       "unsupported_media_type", "Content-Type 'text/plain'"));
  EXPECT_TRUE(is_error(
      client.Post("/v1/recognize", httplib::MultipartFormDataItems{{"object", "mug", "", ""}}), 400,
      "invalid_input", "no \"image\" file part"));
  const auto with = [&](const char* field, const char* value) {
    auto items = form(png);
    items.push_back({field, value, "", ""});
    return client.Post("/v1/recognize", items);
  };
  EXPECT_TRUE(is_error(with("roi", "1,2,3"), 400, "invalid_input", "roi must be four integers"));
  EXPECT_TRUE(is_error(with("roi", "500,500,10,10"), 400, "invalid_input", "outside"));
  EXPECT_TRUE(is_error(with("affordance", "both"), 400, "invalid_input", "'both'"));
  EXPECT_TRUE(is_error(with("smoothing", "2"), 400, "invalid_input", "smoothing"));
  EXPECT_TRUE(is_error(with("smoothing", "nan"), 400, "invalid_input", "smoothing"));
  EXPECT_TRUE(is_error(with("smoothing", ""), 400, "invalid_input", "smoothing"));
  httplib::MultipartFormDataItems many;
  for (int i = 0; i < 17; ++i) many.push_back({"image", png, "x.png", "image/png"});
  EXPECT_TRUE(is_error(client.Post("/v1/recognize", many), 400, "invalid_input", "at most 16"));
}

TEST_F(ApiErrorsTest, MalformedJsonRecognizeRequestsAre400) {
  const std::pair<std::string, std::string> cases[] = {
      {"", "empty"},
      {"{\"image\": ", "not valid JSON"},
      {"[1, 2]", "must be a JSON object"},
      {R"({"object": "mug"})", "needs \"image\""},
      {R"({"image": 42})", "base64 string"},
      {R"({"image": "@@@@"})", "not valid base64"},
      {R"({"image": "iVBORw0KGgo="})", "truncated"},
      {R"({"images": [1]})", "list of base64 strings"},
      {R"({"image": "AAAA", "object": ["mug"]})", "\"object\" has the wrong type"},
      {R"({"image": "AAAA", "roi": {"x": "left", "y": 0, "width": 8, "height": 8}})",
       "\"roi\" needs"},
      {R"({"image": "AAAA", "roi": {"x": 0, "y": 0, "width": 8}})", "\"roi\" needs"},
      {R"({"image": "AAAA", "roi": {"x": 0.5, "y": 0, "width": 8, "height": 8}})", "\"roi\" needs"},
      {R"({"image": "AAAA", "roi": {"x": 0, "y": 0, "width": 8, "height": 8, "w": 8}})",
       "unknown field \"w\" in \"roi\""},
      {R"({"image": "AAAA", "smoothing": 1e400})", "JSON"},
  };
  for (const auto& [body, text] : cases) {
    SCOPED_TRACE(body);
    EXPECT_TRUE(is_error(post_json("/v1/recognize", body), 400, "invalid_input", text));
  }
}

TEST_F(ApiErrorsTest, ADecompressionBombIs413BeforeAllocation) {
  const std::string bomb = test::png_declaring(50000, 50000);
  const auto start = std::chrono::steady_clock::now();
  EXPECT_TRUE(is_error(server_->client().Post("/v1/recognize", form(bomb)), 413, "too_large",
                       "50000x50000"));
  EXPECT_TRUE(is_error(server_->client().Post("/v1/recognize", bomb, "image/png"), 413, "too_large",
                       "--max-image-pixels"));
  EXPECT_LT(std::chrono::steady_clock::now() - start, std::chrono::seconds(2));
  // The server is still there.
  EXPECT_EQ(server_->client().Get("/health")->status, 200);
}

// 16 images of 6300x6300 are each under --max-image-pixels (40 MP) but 635 MP together: they
// kept both workers busy 76 s. The limit bounds the request, read from the headers alone.
TEST_F(ApiErrorsTest, ABatchOverThePixelLimitInAllIs413BeforeAnyDecoding) {
  httplib::MultipartFormDataItems batch;
  for (int i = 0; i < 16; ++i) {
    batch.push_back({"image", test::png_declaring(6300, 6300), "big.png", "image/png"});
  }
  batch.push_back({"object", "mug", "", ""});
  const auto start = std::chrono::steady_clock::now();
  EXPECT_TRUE(is_error(server_->client().Post("/v1/recognize", batch), 413, "too_large",
                       "16 images declare 635040000 pixels in all, over the limit of 40000000 "
                       "pixels per request (--max-image-pixels)"));
  // The JSON form of a batch counts the same.
  std::string images;
  for (int i = 0; i < 2; ++i) {
    images +=
        std::string(i ? "," : "") + "\"" + test::base64(test::png_declaring(5000, 5000)) + "\"";
  }
  EXPECT_TRUE(is_error(post_json("/v1/recognize", R"({"images": [)" + images + "]}"), 413,
                       "too_large", "2 images declare 50000000 pixels in all"));
  EXPECT_LT(std::chrono::steady_clock::now() - start, std::chrono::seconds(2));
  // At the limit in all is allowed: 4 images of 10 MP reach the decoder (and fail on their
  // missing data, so it is the declared size alone that was refused above).
  httplib::MultipartFormDataItems at_limit;
  for (int i = 0; i < 4; ++i) {
    at_limit.push_back({"image", test::png_declaring(5000, 2000), "big.png", "image/png"});
  }
  EXPECT_TRUE(is_error(server_->client().Post("/v1/recognize", at_limit), 400, "invalid_input",
                       "corrupt or truncated"));
}

// imdecode decoded a JPEG with damaged scan data to smeared blocks and said nothing, so the
// answer was a confident grasp with no note. libjpeg's warnings now reach the client.
TEST_F(ApiErrorsTest, ACorruptJpegIsAnsweredWithANoteThatItDecodedWithErrors) {
  cv::Mat image(96, 128, CV_8UC3);
  cv::randu(image, cv::Scalar::all(0), cv::Scalar::all(255));
  std::string jpeg = encode(image, ".jpg");
  const std::size_t middle = jpeg.rfind("\xFF\xDA") + (jpeg.size() - jpeg.rfind("\xFF\xDA")) / 2;
  for (std::size_t i = middle; i < middle + 64; ++i) jpeg[i] = static_cast<char>(0x5A ^ (i & 0x7F));
  const auto answer = server_->client().Post("/v1/recognize", form(jpeg));
  ASSERT_TRUE(answer);
  ASSERT_EQ(answer->status, 200) << answer->body;
  const json notes = json_of(answer)["notes"];
  ASSERT_TRUE(notes.is_array()) << answer->body;
  ASSERT_FALSE(notes.empty()) << answer->body;
  const std::string first = notes[0].get<std::string>();
  EXPECT_EQ(first.rfind("the JPEG decoded with ", 0), 0u) << answer->body;
  EXPECT_NE(first.find("Corrupt JPEG data"), std::string::npos) << answer->body;
  // The same file undamaged has no such note.
  const std::string clean = encode(image, ".jpg");
  EXPECT_EQ(server_->client().Post("/v1/recognize", form(clean))->body.find("decoded with"),
            std::string::npos);
}

TEST_F(ApiErrorsTest, ASideOf32767PixelsIs413WithAClearMessage) {
  // Under --max-image-pixels (65534 pixels), but OpenCV's warps refuse such a side.
  const std::string wide = encode(solid(32767, 2, test::kRed), ".png");
  const auto answer = server_->client().Post("/v1/recognize", form(wide));
  EXPECT_TRUE(is_error(answer, 413, "too_large", "at most 32766 pixels on a side"));
  ASSERT_TRUE(answer);
  EXPECT_EQ(answer->body.find("OpenCV"), std::string::npos) << answer->body;
}

TEST_F(ApiErrorsTest, AnOverSizeBodyIs413NamingTheFlag) {
  const std::string big(2u << 20, 'x');
  auto client = server_->client();
  EXPECT_TRUE(
      is_error(client.Post("/v1/recognize", big, "image/png"), 413, "too_large", "--max-body-mb"));
  EXPECT_TRUE(is_error(client.Post("/v1/recognize", form(big)), 413, "too_large", "--max-body-mb"));
  EXPECT_TRUE(is_error(client.Put("/v1/affordances.csv", big, "text/csv"), 413, "too_large",
                       "--max-body-mb"));
  expect_unchanged();
  EXPECT_EQ(server_->client().Get("/health")->status, 200);
}

TEST_F(ApiErrorsTest, BadObjectWritesAre400AndChangeNothing) {
  const std::pair<std::string, std::string> cases[] = {
      {"", "empty"},
      {"{\"counts\": ", "not valid JSON"},
      {"\"mug\"", "must be a JSON object"},
      {"{}", "nothing to change"},
      {R"({"count": {"tripod": 1}})", "unknown field \"count\""},
      {R"({"counts": {"spock_grip": 1}})", "unknown grasp type 'spock_grip'"},
      {R"({"counts": {"tripod": -1}})", "negative"},
      {R"({"counts": {"tripod": 0, "lateral": 0}})", "at least one grasp type above zero"},
      {R"({"counts": {}})", "at least one grasp type above zero"},
      {R"({"counts": {"tripod": "3"}})", "must be a number"},
      {R"({"counts": {"tripod": NaN}})", "not valid JSON"},
      {R"({"counts": {"tripod": 1e400}})", "JSON"},
      {R"({"counts": {"tripod": 1e300}})", "over 1e9"},
      {R"({"counts": [1, 2]})", "must be an object"},
      {R"({"affordance": {"tripod": -0.5}})", "negative"},
      {R"({"aliases": "cup"})", "list of strings"},
      {R"({"aliases": [7]})", "must be a string"},
      {R"({"name": ""})", "object name is empty"},
      {R"({"aliases": [")" + std::string(101, 'a') + R"("]})", "alias is longer than 100 bytes"},
      {R"({"counts": {"tripod": 1, "Tripod": 2}})", "given twice"},
  };
  for (const auto& [body, text] : cases) {
    SCOPED_TRACE(body);
    EXPECT_TRUE(is_error(put_json("/v1/objects/mug", body), 400, "invalid_input", text));
    EXPECT_TRUE(is_error(put_json("/v1/objects/newthing", body), 400, "invalid_input", text));
  }
  EXPECT_TRUE(is_error(
      put_json("/v1/objects/mug", R"({"counts": {"tripod": 1}})", {{"If-Match", "banana"}}), 400,
      "invalid_input", "If-Match"));
  EXPECT_TRUE(is_error(
      put_json("/v1/objects/mug", R"({"counts": {"tripod": 1}})", {{"If-None-Match", "\"r1\""}}),
      400, "invalid_input", "If-None-Match"));
  expect_unchanged();
  EXPECT_FALSE(server_->repository().find("newthing"));
}

// A misspelt field is refused, not taken for an absent one: "purpse=evaluation" would have
// counted a held-out label toward the object's affordance.
TEST_F(ApiErrorsTest, AFieldNoFormReadsIsRefused) {
  auto client = server_->client();
  const std::string png = encode(solid(32, 32, test::kRed), ".png");
  auto label = form(png);
  label.push_back({"grasp", "medium_wrap", "", ""});
  label.push_back({"purpse", "evaluation", "", ""});
  EXPECT_TRUE(is_error(client.Post("/v1/annotations", label), 400, "invalid_input",
                       "unknown field \"purpse\" (known: object, grasp, subject, source, task, "
                       "replace, purpose, image)"));
  EXPECT_TRUE(is_error(client.Post("/v1/annotations?object=mug&grasp=medium_wrap&purpse=evaluation",
                                   png, "image/png"),
                       400, "invalid_input", "unknown field \"purpse\""));
  EXPECT_TRUE(is_error(
      post_json("/v1/annotations", R"({"image": "AAAA", "grasp": "medium_wrap", "objetc": "mug"})"),
      400, "invalid_input", "unknown field \"objetc\""));
  EXPECT_TRUE(is_error(post_json("/v1/recognize", R"({"image": "AAAA", "objetc": "mug"})"), 400,
                       "invalid_input",
                       "unknown field \"objetc\" (known: object, task, instruction, roi, "
                       "affordance, smoothing, image, images)"));
  auto misspelt = form(png);
  misspelt.push_back({"smothing", "0.5", "", ""});
  EXPECT_TRUE(is_error(client.Post("/v1/recognize", misspelt), 400, "invalid_input",
                       "unknown field \"smothing\""));
  EXPECT_TRUE(is_error(client.Post("/v1/recognize?objet=mug", png, "image/png"), 400,
                       "invalid_input", "unknown field \"objet\""));
  expect_unchanged();
}

// A name is a path segment: one holding '/' could be written but never named in a path again.
TEST_F(ApiErrorsTest, ANameWithASlashIsRefusedWhereverANameIsWritten) {
  auto client = server_->client();
  EXPECT_TRUE(is_error(put_json("/v1/objects/mug", R"({"name": "a/b"})"), 400, "invalid_input",
                       "object name 'a/b' has a '/', which no path could name"));
  EXPECT_TRUE(is_error(put_json("/v1/objects/mug", R"({"aliases": ["cup/glass"]})"), 400,
                       "invalid_input", "alias 'cup/glass' has a '/'"));
  EXPECT_TRUE(is_error(client.Put("/v1/affordances.csv", ",knife/fork\ntripod,1\n", "text/csv"),
                       400, "invalid_input", "'knife/fork' has a '/'"));
  auto label = form(encode(solid(32, 32, test::kRed), ".png"), "cups/plates");
  label.push_back({"grasp", "medium_wrap", "", ""});
  EXPECT_TRUE(is_error(client.Post("/v1/annotations", label), 400, "invalid_input",
                       "object 'cups/plates' has a '/'"));
  label = form(encode(solid(32, 32, test::kRed), ".png"));
  label.push_back({"grasp", "medium_wrap", "", ""});
  label.push_back({"task", "pour/drink", "", ""});
  EXPECT_TRUE(is_error(client.Post("/v1/annotations", label), 400, "invalid_input",
                       "task 'pour/drink' has a '/'"));
  expect_unchanged();
}

TEST_F(ApiErrorsTest, BadObservationsAre400AndChangeNothing) {
  const std::pair<std::string, std::string> cases[] = {
      {R"({"grasp": "tripod", "count": -1})", "above zero"},
      {R"({"grasp": "tripod", "count": 0})", "above zero"},
      {R"({"grasp": "tripod", "count": "3"})", "\"count\" must be a number"},
      {R"({"grasp": "tripod", "count": 1e400})", "JSON"},
      {R"({"grasp": "moonwalk"})", "unknown grasp type 'moonwalk'"},
      {R"({"count": 2})", "needs \"grasp\""},
      {R"({"grasp": "tripod", "weight": 2})", "unknown field \"weight\""},
      {R"({"observations": []})", "no observations"},
      {R"({"observations": {"grasp": "tripod"}})", "must be a list"},
      {R"({"observations": [{"grasp": "tripod"}], "grasp": "lateral"})", "either"},
      {R"({"observations": [{"grasp": "tripod"}, {"grasp": "tripod", "count": -2}]})",
       "above zero"},
      // Added together past what a PUT may set (mug has 1 medium_wrap already).
      {R"({"grasp": "medium_wrap", "count": 999999999.5})",
       "would take the count of 'medium_wrap' on 'mug' over 1e9"},
  };
  for (const auto& [body, text] : cases) {
    SCOPED_TRACE(body);
    EXPECT_TRUE(
        is_error(post_json("/v1/objects/mug/observations", body), 400, "invalid_input", text));
  }
  expect_unchanged();
}

TEST_F(ApiErrorsTest, MalformedCsvIs400NamingTheLineAndChangesNothing) {
  auto client = server_->client();
  EXPECT_TRUE(is_error(client.Put("/v1/affordances.csv", ",Pen\ntripod,1\nwaving,2\n", "text/csv"),
                       400, "invalid_input", "CSV line 3: unknown grasp type 'waving'"));
  EXPECT_TRUE(is_error(client.Put("/v1/affordances.csv", ",Pen,Cup\ntripod,1\n", "text/csv"), 400,
                       "invalid_input", "CSV line 2"));
  EXPECT_TRUE(is_error(client.Put("/v1/affordances.csv?replace=true", "", "text/csv"), 400,
                       "invalid_input", "CSV line 1: the file is empty"));
  EXPECT_TRUE(is_error(client.Put("/v1/affordances.csv", ",Pen\ntripod,-1\n", "text/csv"), 400,
                       "invalid_input", "negative"));
  EXPECT_TRUE(
      is_error(client.Put("/v1/affordances.csv?replace=maybe", ",Pen\ntripod,1\n", "text/csv"), 400,
               "invalid_input", "replace must be \"false\" or \"true\""));
  const auto bad_kind = client.Get("/v1/affordances.csv?affordance=sideways");
  EXPECT_TRUE(is_error(bad_kind, 400, "invalid_input", "affordance must be"));
  EXPECT_FALSE(bad_kind->has_header("Content-Disposition"))
      << "an error must not be offered as a CSV download";
  EXPECT_TRUE(is_error(server_->client().Put("/v1/affordances.csv", csv_, "application/json"), 415,
                       "unsupported_media_type", "send it as text/csv"));
  expect_unchanged();
}

TEST_F(ApiErrorsTest, ConflictsAre409AndStaleEtagsAre412) {
  ObjectEdit glass;
  glass.name = "glass";
  glass.counts = NamedValues{{"medium_wrap", 1}};
  server_->affordances().put(glass, {});
  revision_ = server_->affordances().revision();
  csv_ = server_->affordances().export_csv(AffordanceKind::kVaried);
  EXPECT_TRUE(is_error(put_json("/v1/objects/glass", R"({"name": "Mug"})"), 409, "conflict",
                       "already names another object"));
  EXPECT_TRUE(is_error(put_json("/v1/objects/glass", R"({"aliases": ["mug"]})"), 409, "conflict"));
  EXPECT_TRUE(is_error(
      put_json("/v1/objects/mug", R"({"counts": {"tripod": 1}})", {{"If-Match", "\"r999\""}}), 412,
      "precondition_failed", "is at revision"));
  EXPECT_TRUE(is_error(
      put_json("/v1/objects/mug", R"({"counts": {"tripod": 1}})", {{"If-None-Match", "*"}}), 412,
      "precondition_failed", "already exists"));
  EXPECT_TRUE(is_error(server_->client().Delete("/v1/objects/mug", {{"If-Match", "\"r999\""}}), 412,
                       "precondition_failed"));
  EXPECT_TRUE(is_error(put_json("/v1/objects/nobody", R"({"name": "somebody"})"), 404, "not_found",
                       "to rename"));
  expect_unchanged();
}

TEST_F(ApiErrorsTest, AMalformedHttpRequestGetsTheErrorShapeAndTheServerStaysUp) {
  const std::string answer = raw_exchange(server_->port(), "NONSENSE\r\n\r\n");
  EXPECT_EQ(answer.rfind("HTTP/1.1 400", 0), 0u) << answer;
  const auto body = json::parse(answer.substr(answer.find("\r\n\r\n") + 4), nullptr, false);
  EXPECT_EQ(body["error"]["code"], "invalid_input") << answer;
  EXPECT_EQ(body["error"]["status"], 400);
  EXPECT_EQ(server_->client().Get("/health")->status, 200);
}

TEST(ApiWithoutModel, HealthIs503AndRecognizeIsUnavailableUntilAModelIsSet) {
  test::ApiServer::Setup setup;
  setup.load_colour_model = false;
  test::ApiServer server(setup);
  auto client = server.client();
  const auto health = client.Get("/health");
  ASSERT_TRUE(health);
  EXPECT_EQ(health->status, 503);
  EXPECT_EQ(json_of(health)["status"], "loading");
  EXPECT_EQ(health->get_header_value("Retry-After"), "1");
  const auto ls_health = client.Get("/ls/health");  // every 503 says when to come back
  ASSERT_TRUE(ls_health);
  EXPECT_EQ(ls_health->status, 503);
  EXPECT_EQ(ls_health->get_header_value("Retry-After"), "1");
  const auto recognize = client.Post("/v1/recognize", "x", "image/png");
  EXPECT_TRUE(is_error(recognize, 503, "unavailable", "still loading"));
  EXPECT_EQ(recognize->get_header_value("Retry-After"), "1");
  EXPECT_EQ(json_of(client.Get("/v1/models"))["active"], nullptr);
  // The database already answers.
  EXPECT_EQ(client.Get("/v1/objects")->status, 200);

  server.server().set_readiness(api::Readiness::kFailed, "no model.json in /nowhere");
  const auto failed = client.Get("/health");
  EXPECT_EQ(failed->status, 503);
  EXPECT_EQ(json_of(failed)["status"], "failed");
  EXPECT_EQ(json_of(failed)["detail"], "no model.json in /nowhere");
}

}  // namespace
}  // namespace grasp
