// The API under hostile requests: static files that try to leave their folder, read and admin
// keys, CORS, body limits, and names that look like SQL.
#include <gtest/gtest.h>

#include <filesystem>
#include <fstream>

#include "api_server.h"
#include "http_util.h"
#include "json_codec.h"
#include "raw_http.h"
#include "temp_dir.h"
#include "test_images.h"

namespace grasp {
namespace {

namespace fs = std::filesystem;
using test::is_error;
using test::json_of;

// Sends `request` as raw bytes (no client-side path normalisation) and returns the status line
// and the body.
std::pair<std::string, std::string> raw_request(int port, const std::string& request) {
  const std::string response = test::raw_exchange(port, request);
  const auto line_end = response.find("\r\n");
  const auto body = response.find("\r\n\r\n");
  return {response.substr(0, line_end), body == std::string::npos ? "" : response.substr(body + 4)};
}

std::string get(const std::string& target) {
  return "GET " + target + " HTTP/1.1\r\nHost: 127.0.0.1\r\nConnection: close\r\n\r\n";
}

class StaticSecurityTest : public ::testing::Test {
 protected:
  StaticSecurityTest() : server_(setup(dir_)) {}
  static test::ApiServer::Setup setup(const test::TempDir& dir) {
    const fs::path root = dir.path() / "static";
    fs::create_directories(root / "js");
    std::ofstream(root / "index.html") << "<html>home</html>";
    std::ofstream(root / "js" / "app.js") << "console.log(1);";
    std::ofstream(dir.path() / "secret.txt") << "TOP-SECRET";
    fs::create_symlink(dir.path() / "secret.txt", root / "leak.txt");
    fs::create_directory_symlink(dir.path(), root / "up");
    test::ApiServer::Setup s;
    s.load_colour_model = false;
    s.options.static_dir = root.string();
    return s;
  }

  test::TempDir dir_;
  test::ApiServer server_;
};

TEST_F(StaticSecurityTest, ServesTheFolderWithContentTypes) {
  auto client = server_.client();
  auto home = client.Get("/");
  ASSERT_TRUE(home);
  EXPECT_EQ(home->status, 200);
  EXPECT_EQ(home->body, "<html>home</html>");
  EXPECT_EQ(home->get_header_value("Content-Type"), "text/html; charset=utf-8");
  auto js = client.Get("/js/app.js");
  ASSERT_TRUE(js);
  EXPECT_EQ(js->status, 200);
  EXPECT_EQ(js->get_header_value("Content-Type"), "text/javascript; charset=utf-8");
  // Routes still win over the folder, and a missing file is the usual 404.
  EXPECT_EQ(client.Get("/v1/grasp-types")->status, 200);
  EXPECT_TRUE(is_error(client.Get("/nothing.html"), 404, "not_found", "no route GET"));
  EXPECT_TRUE(is_error(client.Get("/v1/nothing"), 404, "not_found", "no route GET"));
  // OPTIONS on a file says what GET serves it with; on no file, or one outside, it is 404.
  for (const char* path : {"/", "/index.html", "/js/app.js"}) {
    SCOPED_TRACE(path);
    const auto options = client.Options(path);
    ASSERT_TRUE(options);
    EXPECT_EQ(options->status, 204);
    EXPECT_EQ(options->get_header_value("Allow"), "GET, HEAD, OPTIONS");
  }
  EXPECT_TRUE(is_error(client.Options("/nothing.html"), 404, "not_found"));
  EXPECT_TRUE(is_error(client.Options("/leak.txt"), 404, "not_found"));
}

TEST_F(StaticSecurityTest, NoPathLeavesTheFolder) {
  for (const char* target :
       {"/../secret.txt", "/js/../../secret.txt", "/%2e%2e/secret.txt", "/%2e%2e%2fsecret.txt",
        "/js%2f..%2f..%2fsecret.txt", "/%252e%252e%252fsecret.txt", "/..%5csecret.txt",
        "/.%2e/secret.txt", "/leak.txt", "/up/secret.txt", "/up/static/../secret.txt",
        "//etc/passwd", "/%2fetc%2fpasswd", "/../../../../../../etc/passwd"}) {
    const auto [status, body] = raw_request(server_.port(), get(target));
    SCOPED_TRACE(target);
    EXPECT_NE(status.find("HTTP/1.1 4"), std::string::npos) << status;
    EXPECT_EQ(body.find("TOP-SECRET"), std::string::npos);
    EXPECT_EQ(body.find("root:"), std::string::npos);
  }
}

constexpr const char* kAdmin = "admin-key";
constexpr const char* kReader = "reader-key";

class ReadKeyTest : public ::testing::Test {
 protected:
  ReadKeyTest() : server_(setup()) {}
  static test::ApiServer::Setup setup() {
    test::ApiServer::Setup s;
    s.seed = true;
    s.options.api_key = kAdmin;
    s.options.read_key = kReader;
    return s;
  }
  static httplib::Headers bearer(const std::string& key) {
    return {{"Authorization", "Bearer " + key}};
  }
  test::ApiServer server_;
};

TEST_F(ReadKeyTest, ReadsNeedTheReadOrTheAdminKey) {
  auto client = server_.client();
  for (const char* path : {"/v1/objects", "/v1/objects/mug", "/v1/grasp-types",
                           "/v1/affordances.csv", "/v1/models", "/metrics"}) {
    SCOPED_TRACE(path);
    EXPECT_TRUE(is_error(client.Get(path), 401, "unauthorized", "--read-key"));
    EXPECT_TRUE(is_error(client.Get(path, bearer("wrong")), 401, "unauthorized"));
    EXPECT_EQ(client.Get(path, bearer(kReader))->status, 200);
    EXPECT_EQ(client.Get(path, bearer(kAdmin))->status, 200);
  }
  const std::string png = test::encode(test::solid(8, 8, test::kRed), ".png");
  EXPECT_TRUE(
      is_error(client.Post("/v1/recognize?object=mug", png, "image/png"), 401, "unauthorized"));
  EXPECT_EQ(client.Post("/v1/recognize?object=mug", bearer(kReader), png, "image/png")->status,
            200);
}

TEST_F(ReadKeyTest, HealthNeverNeedsAKey) {
  auto client = server_.client();
  EXPECT_EQ(client.Get("/health")->status, 200);
}

TEST_F(ReadKeyTest, TheReadKeyCannotWrite) {
  auto client = server_.client();
  const std::int64_t before = server_.affordances().revision();
  const std::string counts = R"({"counts": {"tripod": 1}})";
  EXPECT_TRUE(is_error(client.Put("/v1/objects/mug", bearer(kReader), counts, "application/json"),
                       401, "unauthorized", "--api-key"));
  EXPECT_TRUE(is_error(client.Delete("/v1/objects/pen", bearer(kReader)), 401, "unauthorized"));
  EXPECT_EQ(server_.affordances().revision(), before);
  EXPECT_EQ(client.Put("/v1/objects/mug", bearer(kAdmin), counts, "application/json")->status, 200);
  EXPECT_GT(server_.affordances().revision(), before);
}

class CorsTest : public ::testing::Test {
 protected:
  static test::ApiServer::Setup setup(std::vector<std::string> origins) {
    test::ApiServer::Setup s;
    s.seed = true;
    s.load_colour_model = false;
    s.options.api_key = kAdmin;
    s.options.read_key = kReader;
    s.options.cors_origins = std::move(origins);
    return s;
  }
};

TEST_F(CorsTest, OffByDefault) {
  test::ApiServer server(setup({}));
  auto client = server.client();
  auto result = client.Get("/health", {{"Origin", "https://app.example"}});
  ASSERT_TRUE(result);
  EXPECT_FALSE(result->has_header("Access-Control-Allow-Origin"));
  auto preflight = client.Options("/v1/objects/mug", {{"Origin", "https://app.example"},
                                                      {"Access-Control-Request-Method", "PUT"}});
  // Answered as any OPTIONS is (the methods in Allow), with no CORS header: the browser refuses.
  ASSERT_TRUE(preflight);
  EXPECT_EQ(preflight->get_header_value("Allow"), "GET, HEAD, PUT, DELETE, OPTIONS");
  EXPECT_FALSE(preflight->has_header("Access-Control-Allow-Origin"));
  EXPECT_FALSE(preflight->has_header("Access-Control-Allow-Methods"));
}

TEST_F(CorsTest, AllowlistedOriginsOnly) {
  test::ApiServer server(setup({"https://app.example", "http://localhost:3000"}));
  auto client = server.client();
  auto allowed = client.Get("/v1/objects", {{"Origin", "http://localhost:3000"},
                                            {"Authorization", std::string("Bearer ") + kReader}});
  ASSERT_TRUE(allowed);
  EXPECT_EQ(allowed->status, 200);
  EXPECT_EQ(allowed->get_header_value("Access-Control-Allow-Origin"), "http://localhost:3000");
  EXPECT_EQ(allowed->get_header_value("Vary"), "Origin");
  // The page may read the headers it acts on: a 201's Location among them.
  EXPECT_EQ(allowed->get_header_value("Access-Control-Expose-Headers"),
            "ETag, X-Request-Id, Retry-After, Location");
  // Errors carry the headers too, or a browser hides the JSON error from the page.
  auto denied = client.Get("/v1/objects", {{"Origin", "https://app.example"}});
  EXPECT_TRUE(is_error(denied, 401, "unauthorized"));
  EXPECT_EQ(denied->get_header_value("Access-Control-Allow-Origin"), "https://app.example");
  auto other = client.Get("/health", {{"Origin", "https://evil.example"}});
  ASSERT_TRUE(other);
  EXPECT_FALSE(other->has_header("Access-Control-Allow-Origin"));
  // Every answer varies by Origin, so a cache never gives another origin's (or none's) answer.
  EXPECT_EQ(other->get_header_value("Vary"), "Origin");
  auto none = client.Get("/health");
  ASSERT_TRUE(none);
  EXPECT_EQ(none->get_header_value("Vary"), "Origin");
  EXPECT_EQ(none->get_header_value_count("Vary"), 1u);
}

TEST_F(CorsTest, PreflightIsAnsweredWithoutAKey) {
  test::ApiServer server(setup({"https://app.example"}));
  auto client = server.client();
  const std::int64_t before = server.affordances().revision();
  auto preflight = client.Options("/v1/objects/mug", {{"Origin", "https://app.example"},
                                                      {"Access-Control-Request-Method", "PUT"}});
  ASSERT_TRUE(preflight);
  EXPECT_EQ(preflight->status, 204);
  EXPECT_EQ(preflight->get_header_value("Access-Control-Allow-Origin"), "https://app.example");
  EXPECT_NE(preflight->get_header_value("Access-Control-Allow-Methods").find("PUT"),
            std::string::npos);
  EXPECT_NE(preflight->get_header_value("Access-Control-Allow-Headers").find("Authorization"),
            std::string::npos);
  EXPECT_EQ(server.affordances().revision(), before);
  auto evil = client.Options("/v1/objects/mug", {{"Origin", "https://evil.example"},
                                                 {"Access-Control-Request-Method", "PUT"}});
  ASSERT_TRUE(evil);
  EXPECT_FALSE(evil->has_header("Access-Control-Allow-Origin"));
  EXPECT_FALSE(evil->has_header("Access-Control-Allow-Methods"));
}

class LimitsTest : public ::testing::Test {
 protected:
  LimitsTest() : server_(setup()) {}
  static test::ApiServer::Setup setup() {
    test::ApiServer::Setup s;
    s.seed = true;
    return s;
  }
  test::ApiServer server_;
};

TEST_F(LimitsTest, JsonNestingIsLimited) {
  auto client = server_.client();
  const auto nested = [](std::size_t depth) {
    return R"({"counts": )" + std::string(depth, '[') + std::string(depth, ']') + "}";
  };
  EXPECT_TRUE(is_error(client.Put("/v1/objects/mug", nested(100000), "application/json"), 400,
                       "invalid_input", "deeper than 32"));
  EXPECT_TRUE(is_error(client.Put("/v1/objects/mug", nested(40), "application/json"), 400,
                       "invalid_input", "deeper than 32"));
  // Within the limit, the body reaches the decoder (which then names the wrong type).
  EXPECT_TRUE(is_error(client.Put("/v1/objects/mug", nested(20), "application/json"), 400,
                       "invalid_input", "counts"));
  const std::string deep_recognize =
      R"({"image": "x", "roi": )" + std::string(64, '[') + std::string(64, ']') + "}";
  EXPECT_TRUE(is_error(client.Post("/v1/recognize", deep_recognize, "application/json"), 400,
                       "invalid_input", "deeper than 32"));
}

TEST_F(LimitsTest, JsonFieldCountIsLimited) {
  auto client = server_.client();
  std::string many = R"({"counts": {)";
  for (int i = 0; i < 20000; ++i)
    many += (i ? "," : "") + std::string("\"g") + std::to_string(i) + "\": 1";
  many += "}}";
  const std::int64_t before = server_.affordances().revision();
  EXPECT_TRUE(is_error(client.Put("/v1/objects/mug", many, "application/json"), 413, "too_large",
                       "more than 10000 values"));
  EXPECT_EQ(server_.affordances().revision(), before);
}

TEST_F(LimitsTest, MultipartPartsAreLimited) {
  auto client = server_.client();
  const std::string png = test::encode(test::solid(8, 8, test::kRed), ".png");
  httplib::MultipartFormDataItems items;
  for (int i = 0; i < 65; ++i) items.push_back({"note" + std::to_string(i), "x", "", ""});
  items.push_back({"image", png, "a.png", "image/png"});
  EXPECT_TRUE(is_error(client.Post("/v1/recognize", items), 413, "too_large", "at most 64"));
  // Under the limit the form is read, and its parts are then judged as fields.
  items.erase(items.begin(), items.begin() + 10);
  EXPECT_TRUE(is_error(client.Post("/v1/recognize", items), 400, "invalid_input",
                       "unknown field \"note10\""));
}

// Found by fuzz/multipart_fuzz: an empty batch answered 200 with no results.
TEST_F(LimitsTest, AnEmptyBatchIsRefused) {
  auto client = server_.client();
  EXPECT_TRUE(is_error(
      client.Post("/v1/recognize", R"({"images": [], "smoothing": 0.5})", "application/json"), 400,
      "invalid_input", "\"images\" is empty"));
}

TEST_F(LimitsTest, ImagePixelsAreLimited) {
  auto client = server_.client();
  EXPECT_TRUE(is_error(
      client.Post("/v1/recognize?object=mug", test::png_declaring(50000, 50000), "image/png"), 413,
      "too_large"));
}

// A chunked body's refusals are answered with the request's own head in hand (rendering them
// once read freed memory that only the sanitized build noticed).
TEST_F(LimitsTest, AChunkedBodyOverTheLimitOrMalformedIsRefusedAndTheServerGoesOn) {
  const std::string head =
      "PUT /v1/objects/flood HTTP/1.1\r\nHost: 127.0.0.1\r\nContent-Type: application/json\r\n"
      "Transfer-Encoding: chunked\r\n\r\n";
  const auto [too_large, too_large_body] = raw_request(server_.port(), head + "7fffffff\r\n");
  EXPECT_EQ(too_large, "HTTP/1.1 413 Payload Too Large");
  EXPECT_EQ(nlohmann::json::parse(too_large_body)["error"]["code"], "too_large");
  const auto [malformed, malformed_body] = raw_request(server_.port(), head + "zz\r\n");
  EXPECT_EQ(malformed, "HTTP/1.1 400 Bad Request");
  EXPECT_EQ(nlohmann::json::parse(malformed_body)["error"]["code"], "invalid_input");
  EXPECT_EQ(server_.client().Get("/health")->status, 200);
}

// Every value reaches SQLite through bound parameters, so a name that is SQL text is only text.
TEST_F(LimitsTest, HostileNamesRoundTrip) {
  auto client = server_.client();
  const std::size_t objects_before = json_of(client.Get("/v1/objects"))["objects"].size();
  const std::vector<std::string> names = {"'; DROP TABLE objects; --", "x' OR '1'='1",
                                          "robert\"); DELETE FROM objects; --",
                                          "100% _wild_ \\ card"};
  for (const std::string& name : names) {
    SCOPED_TRACE(name);
    const std::string path = "/v1/objects/" + api::encode_path_segment(name);
    const nlohmann::json edit = {{"counts", {{"tripod", 2}}}, {"aliases", {name + " alias"}}};
    auto put = client.Put(path, edit.dump(), "application/json");
    ASSERT_TRUE(put);
    ASSERT_EQ(put->status, 201) << put->body;
    auto got = json_of(client.Get(path));
    EXPECT_EQ(got["name"], name);
    EXPECT_EQ(got["aliases"], nlohmann::json::array({name + " alias"}));
    EXPECT_EQ(got["counts"]["tripod"], 2);
    EXPECT_EQ(
        client.Post(path + "/observations", R"({"grasp": "tripod"})", "application/json")->status,
        200);
    EXPECT_EQ(json_of(client.Get(path))["counts"]["tripod"], 3);
    // A LIKE-style name matches only itself: no other object is found through it.
    EXPECT_TRUE(server_.repository().find(name));
  }
  EXPECT_EQ(json_of(client.Get("/v1/objects"))["objects"].size(), objects_before + names.size());
  EXPECT_TRUE(server_.repository().find("mug"));
  EXPECT_FALSE(server_.repository().find("100% _wild_ \\ cardX"));
  for (const std::string& name : names) {
    EXPECT_EQ(client.Delete("/v1/objects/" + api::encode_path_segment(name))->status, 204);
  }
  EXPECT_EQ(json_of(client.Get("/v1/objects"))["objects"].size(), objects_before);
}

}  // namespace
}  // namespace grasp
