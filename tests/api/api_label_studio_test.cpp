// The Label Studio ML backend under /ls, against a fake Label Studio (an httplib server on
// another ephemeral port) that serves task images only with the right token, an image host
// named by --label-studio-image-host, and a service on 127.0.0.1 that must never be fetched.
// Request bodies are replayed from fixtures/ (see fixtures/README.md for what each copies).
#include <gtest/gtest.h>

#include <algorithm>
#include <atomic>
#include <chrono>
#include <cstring>
#include <fstream>
#include <memory>
#include <mutex>
#include <sstream>
#include <string>
#include <thread>
#include <vector>

#include "api_server.h"
#include "test_images.h"

namespace grasp {
namespace {

using nlohmann::json;

const char kLabelConfig[] =
    R"(<View><Image name="photo" value="$picture"/><Choices name="grasp_type" toName="photo">)"
    R"(<Choice value="medium_wrap"/><Choice value="power_sphere"/></Choices></View>)";

std::string read_fixture(const std::string& name) {
  std::ifstream in(std::string(GRASP_PROTOCOL_FIXTURES) + "/" + name, std::ios::binary);
  EXPECT_TRUE(in) << name;
  std::ostringstream text;
  text << in.rdbuf();
  return text.str();
}

// Fills a fixture's placeholders: "$LABEL_CONFIG" and "$PROJECT" stand for whole values,
// "$LS_URL" for the fake Label Studio's URL inside any string.
void fill(json& value, const std::string& ls_url) {
  if (value.is_string()) {
    std::string text = value.get<std::string>();
    if (text == "$LABEL_CONFIG") {
      value = read_fixture("grasp_config.xml");
      return;
    }
    if (text == "$PROJECT") {
      value = json::parse(read_fixture("project.json"));
      fill(value, ls_url);
      return;
    }
    for (auto at = text.find("$LS_URL"); at != std::string::npos; at = text.find("$LS_URL")) {
      text.replace(at, 7, ls_url);
    }
    value = text;
  } else if (value.is_structured()) {
    for (auto& item : value) fill(item, ls_url);
  }
}

json fixture(const std::string& name, const std::string& ls_url) {
  json body = json::parse(read_fixture(name));
  fill(body, ls_url);
  return body;
}

// Base64url without padding (RFC 4648 section 5), as JWTs are written.
std::string base64url(const std::string& bytes) {
  std::string out = test::base64(bytes);
  out.erase(out.find_last_not_of('=') + 1);
  for (char& c : out) c = c == '+' ? '-' : c == '/' ? '_' : c;
  return out;
}

// An unsigned JWT with these claims, as Label Studio's personal access tokens look to a client.
std::string jwt(const json& claims) {
  return base64url(R"({"alg":"HS256","typ":"JWT"})") + "." + base64url(claims.dump()) + "." +
         base64url("signature");
}

long long unix_now() {
  return std::chrono::duration_cast<std::chrono::seconds>(
             std::chrono::system_clock::now().time_since_epoch())
      .count();
}

// An httplib server on an ephemeral port of 127.0.0.1; `routes` registers its handlers.
class TestHost {
 public:
  explicit TestHost(const std::function<void(httplib::Server&)>& routes) {
    routes(server_);
    port_ = server_.bind_to_any_port("127.0.0.1");
    thread_ = std::thread([this] { server_.listen_after_bind(); });
    const auto deadline = std::chrono::steady_clock::now() + std::chrono::seconds(10);
    while (!server_.is_running() && std::chrono::steady_clock::now() < deadline) {
      std::this_thread::sleep_for(std::chrono::milliseconds(1));
    }
  }
  ~TestHost() {
    server_.stop();
    thread_.join();
  }
  std::string host_port() const { return "127.0.0.1:" + std::to_string(port_); }
  std::string url() const { return "http://" + host_port(); }

 private:
  httplib::Server server_;
  int port_ = 0;
  std::thread thread_;
};

// A service on this machine that only our own configuration could name: what it serves must
// never reach a Label Studio client.
class InternalService {
 public:
  InternalService()
      : host_([this](httplib::Server& s) {
          s.Get(".*", [this](const httplib::Request&, httplib::Response& response) {
            ++hits_;
            response.set_content("internal-secret-admin-panel", "text/plain");
          });
        }) {}
  std::string url() const { return host_.url(); }
  int hits() const { return hits_; }

 private:
  std::atomic<int> hits_{0};
  TestHost host_;
};

// Presigned cloud storage: serves /bucket/{red,green}.png to anyone, and remembers whether a
// request carried an Authorization header (Label Studio's token must not travel there).
class ImageHost {
 public:
  ImageHost(const std::string& red, const std::string& green)
      : host_([this, red, green](httplib::Server& s) {
          s.Get("/bucket/(red|green)\\.png",
                [this, red, green](const httplib::Request& request, httplib::Response& response) {
                  ++fetches_;
                  if (request.has_header("Authorization")) ++with_authorization_;
                  response.set_content(request.matches[1] == "red" ? red : green, "image/png");
                });
        }) {}
  std::string url() const { return host_.url(); }
  std::string host_port() const { return host_.host_port(); }
  int fetches() const { return fetches_; }
  int with_authorization() const { return with_authorization_; }

 private:
  std::atomic<int> fetches_{0};
  std::atomic<int> with_authorization_{0};
  TestHost host_;
};

constexpr std::size_t kHugeBytes = 64u << 20;

// Label Studio: /data/upload/1/... with its token (legacy "Token secret", or a bearer access
// token it issued at /api/token/refresh/ for the personal access token `pat`), the presign
// endpoint redirecting to `image_host`, a redirect to `internal`, and bodies far over any cap.
class FakeLabelStudio {
 public:
  FakeLabelStudio(std::string image_host = "", std::string internal = "", std::string pat = "")
      : image_host_(std::move(image_host)), internal_(std::move(internal)), pat_(std::move(pat)) {
    red_ = test::encode(test::solid(32, 32, test::kRed), ".png");
    green_ = test::encode(test::solid(32, 32, test::kGreen), ".png");
    access_ = jwt({{"token_type", "access"}, {"exp", unix_now() + 300}, {"user_id", 7}});
    host_ = std::make_unique<TestHost>([this](httplib::Server& s) { routes(s); });
  }
  std::string url() const { return host_->url(); }
  int fetches() const { return fetches_; }
  int fetches_of(const std::string& path) const {
    std::lock_guard<std::mutex> lock(mutex_);
    int n = 0;
    for (const auto& p : paths_) n += p == path;
    return n;
  }
  std::vector<std::string> presigned() const {
    std::lock_guard<std::mutex> lock(mutex_);
    return presigned_;
  }
  int refreshes() const { return refreshes_; }
  std::size_t huge_bytes_sent() const { return huge_bytes_sent_; }
  const std::string& red() const { return red_; }
  const std::string& green() const { return green_; }

 private:
  bool authorized(const httplib::Request& request) const {
    const std::string header = request.get_header_value("Authorization");
    return pat_.empty() ? header == "Token secret" : header == "Bearer " + access_;
  }

  void routes(httplib::Server& s) {
    s.Get("/data/upload/1/(red|green|broken)\\.png",
          [this](const httplib::Request& request, httplib::Response& response) {
            ++fetches_;
            {
              std::lock_guard<std::mutex> lock(mutex_);
              paths_.push_back(request.path);
            }
            if (!authorized(request)) {
              response.status = 401;
              return;
            }
            const std::string which = request.matches[1];
            response.set_content(which == "red"     ? red_
                                 : which == "green" ? green_
                                                    : std::string("not an image at all"),
                                 "image/png");
          });
    s.Get("/data/upload/1/moved.png", [this](const httplib::Request&, httplib::Response& response) {
      ++fetches_;
      response.set_redirect(internal_ + "/admin");
    });
    // Streams without a Content-Length until the client stops reading.
    s.Get("/data/upload/1/huge-chunked.png",
          [this](const httplib::Request&, httplib::Response& response) {
            response.set_chunked_content_provider("image/png",
                                                  [this](std::size_t, httplib::DataSink& sink) {
                                                    static const std::string chunk(64 << 10, 'x');
                                                    if (huge_bytes_sent_ >= kHugeBytes) {
                                                      sink.done();
                                                      return true;
                                                    }
                                                    huge_bytes_sent_ += chunk.size();
                                                    return sink.write(chunk.data(), chunk.size());
                                                  });
          });
    // Declares its length up front.
    s.Get("/data/upload/1/huge-declared.png",
          [this](const httplib::Request&, httplib::Response& response) {
            response.set_content_provider(
                kHugeBytes, "image/png",
                [this](std::size_t offset, std::size_t length, httplib::DataSink& sink) {
                  static const std::string chunk(64 << 10, 'x');
                  const std::size_t n = std::min(length, chunk.size());
                  huge_bytes_sent_ += n;
                  (void)offset;
                  return sink.write(chunk.data(), n);
                });
          });
    // label-studio io_storages/proxy_api.py: fileuri is the URL-safe base64 of the cloud URI;
    // the answer is a 303 to the presigned URL.
    s.Get("/tasks/(\\d+)/presign/", [this](const httplib::Request& request,
                                           httplib::Response& response) {
      ++fetches_;
      if (!authorized(request)) {
        response.status = 401;
        return;
      }
      const std::string encoded = request.get_param_value("fileuri");
      std::string uri;
      int bits = 0;
      unsigned value = 0;
      for (char c : encoded) {
        const char* alphabet = "ABCDEFGHIJKLMNOPQRSTUVWXYZabcdefghijklmnopqrstuvwxyz0123456789-_";
        const char* at = std::strchr(alphabet, c);
        if (c == '=' || !at) break;
        value = (value << 6) | static_cast<unsigned>(at - alphabet);
        bits += 6;
        if (bits >= 8) {
          bits -= 8;
          uri += static_cast<char>((value >> bits) & 0xFF);
        }
      }
      {
        std::lock_guard<std::mutex> lock(mutex_);
        presigned_.push_back(request.matches[1].str() + " " + uri);
      }
      const auto slash = uri.rfind('/');
      response.status = 303;
      response.set_header("Location", image_host_ + "/bucket" + uri.substr(slash));
    });
    s.Post("/api/token/refresh/",
           [this](const httplib::Request& request, httplib::Response& response) {
             ++refreshes_;
             const json body = json::parse(request.body, nullptr, false);
             if (!body.is_object() || body.value("refresh", "") != pat_) {
               response.status = 401;
               response.set_content(R"({"detail":"Token is invalid"})", "application/json");
               return;
             }
             response.set_content(json{{"access", access_}}.dump(), "application/json");
           });
  }

  std::string image_host_;
  std::string internal_;
  std::string pat_;
  std::string access_;
  mutable std::mutex mutex_;
  std::vector<std::string> paths_;
  std::vector<std::string> presigned_;
  std::atomic<int> fetches_{0};
  std::atomic<int> refreshes_{0};
  std::atomic<std::size_t> huge_bytes_sent_{0};
  std::string red_;
  std::string green_;
  std::unique_ptr<TestHost> host_;  // last: its thread uses everything above
};

class LabelStudioTest : public ::testing::Test {
 protected:
  void SetUp() override {
    GRASP_REQUIRE_MODEL(test::colour_model_dir());
    internal_ = std::make_unique<InternalService>();
    const std::string red = test::encode(test::solid(32, 32, test::kRed), ".png");
    const std::string green = test::encode(test::solid(32, 32, test::kGreen), ".png");
    images_ = std::make_unique<ImageHost>(red, green);
    studio_ = std::make_unique<FakeLabelStudio>(images_->url(), internal_->url(), pat());
    test::ApiServer::Setup setup;
    setup.seed = true;
    setup.options.label_studio = {
        studio_->url(), token(), "thing", "ls:pw", {images_->host_port()}};
    setup.options.api_key = "admin";
    setup.options.max_body_bytes = 2u << 20;
    server_ = std::make_unique<test::ApiServer>(setup);
  }
  virtual std::string pat() const { return ""; }
  virtual std::string token() const { return "secret"; }

  httplib::Client client() {
    auto c = server_->client();
    c.set_basic_auth("ls", "pw");
    return c;
  }

  json post(const std::string& path, const json& body, int status = 200) {
    auto result = client().Post(path.c_str(), body.dump(), "application/json");
    EXPECT_TRUE(result);
    if (!result) return nullptr;
    EXPECT_EQ(result->status, status) << result->body;
    return test::json_of(result);
  }

  json replay(const std::string& path, const std::string& fixture_name, int status = 200) {
    return post(path, fixture(fixture_name, studio_->url()), status);
  }

  json predict_one(const std::string& config, const json& data) {
    return post("/ls/predict",
                {{"label_config", config}, {"tasks", {{{"id", 9}, {"data", data}}}}});
  }

  json webhook(const std::string& action, std::int64_t ls_id, const std::string& grasp,
               int status = 200, const std::string& picture = "/data/upload/1/red.png") {
    json annotation = {{"id", ls_id}, {"completed_by", 7}, {"result", json::array()}};
    if (!grasp.empty()) {
      annotation["result"].push_back({{"from_name", "grasp_type"},
                                      {"to_name", "photo"},
                                      {"type", "choices"},
                                      {"value", {{"choices", {grasp}}}}});
    }
    return post("/ls/webhook",
                {{"action", action},
                 {"annotation", annotation},
                 {"project", {{"id", 1}, {"label_config", kLabelConfig}}},
                 {"task", {{"id", 3}, {"data", {{"picture", picture}, {"thing", "mug"}}}}}},
                status);
  }

  json annotations(const std::string& source = "label-studio:41") {
    return test::json_of(server_->client().Get(("/v1/annotations?source=" + source).c_str()));
  }

  double mug_count(const std::string& grasp) {
    const auto object = test::json_of(server_->client().Get("/v1/objects/mug"));
    return object["counts"].value(grasp, 0.0);
  }

  json recognize(const std::string& image, const std::string& object) {
    auto v1 =
        server_->client().Post(("/v1/recognize?object=" + object).c_str(), image, "image/png");
    EXPECT_TRUE(v1 && v1->status == 200);
    return test::json_of(v1);
  }

  std::unique_ptr<InternalService> internal_;
  std::unique_ptr<ImageHost> images_;
  std::unique_ptr<FakeLabelStudio> studio_;
  std::unique_ptr<test::ApiServer> server_;
};

TEST_F(LabelStudioTest, SetupNeedsBasicAuthAndTheVersionFollowsEdits) {
  auto anonymous = server_->client();
  auto denied = anonymous.Post("/ls/setup", "{}", "application/json");
  EXPECT_TRUE(test::is_error(denied, 401, "unauthorized", "Basic"));
  // Label Studio's clients answer a Basic challenge only.
  EXPECT_EQ(denied->get_header_value("WWW-Authenticate"), "Basic realm=\"grasp-server\"");
  auto wrong = server_->client();
  wrong.set_basic_auth("ls", "nope");
  EXPECT_TRUE(
      test::is_error(wrong.Post("/ls/setup", "{}", "application/json"), 401, "unauthorized"));
  // Health, like /health, never needs a key.
  auto health = anonymous.Get("/ls/health");
  ASSERT_TRUE(health);
  EXPECT_EQ(health->status, 200);
  EXPECT_EQ(test::json_of(health)["status"], "UP");

  const json setup = post("/ls/setup", {{"project", "1.1"}, {"schema", kLabelConfig}});
  const std::string before = setup["model_version"];
  // name@fingerprint-rREVISION: the model's files and the affordance revision.
  const std::string fingerprint = server_->serving().current()->fingerprint;
  EXPECT_EQ(fingerprint.size(), 16u);
  EXPECT_EQ(before, "colour-test-model@" + fingerprint + "-r" +
                        std::to_string(server_->affordances().revision()));
  ObjectEdit edit;
  edit.name = "mug";
  edit.counts = NamedValues{{"power_sphere", 5}};
  server_->affordances().put(edit, {});
  EXPECT_NE(post("/ls/setup", json::object())["model_version"], before);
  // A config that is not text is refused, not read as none.
  EXPECT_TRUE(test::is_error(client().Post("/ls/setup", R"({"schema": 5})", "application/json"),
                             400, "invalid_input", "\"schema\" must be the label config's XML"));
}

// One predict call is one request: its tasks' images are held to --max-image-pixels in all, as
// a /v1/recognize batch's are (a 32 MiB body of small PNGs declaring 6000x6000 each was minutes
// of work).
TEST_F(LabelStudioTest, PredictHoldsItsTasksImagesToOneRequestsPixels) {
  const std::string huge =
      "data:image/png;base64," + test::base64(test::png_declaring(5000, 5000));  // 25 MP each
  const json body = {{"label_config", kLabelConfig},
                     {"tasks",
                      {{{"id", 1}, {"data", {{"picture", huge}, {"thing", "mug"}}}},
                       {{"id", 2}, {"data", {{"picture", huge}, {"thing", "mug"}}}}}}};
  EXPECT_TRUE(test::is_error(client().Post("/ls/predict", body.dump(), "application/json"), 413,
                             "too_large", "pixels in all"));
}

TEST_F(LabelStudioTest, PredictAnswersOneChoicesResultPerTaskInOrder) {
  const json body = {
      {"label_config", kLabelConfig},
      {"tasks",
       {{{"id", 1}, {"data", {{"picture", "/data/upload/1/red.png"}, {"thing", "mug"}}}},
        {{"id", 2},
         {"data",
          {{"picture", studio_->url() + "/data/upload/1/green.png"}, {"thing", "ball"}}}}}}};
  const json answer = post("/ls/predict", body);
  ASSERT_EQ(answer["results"].size(), 2u);
  EXPECT_EQ(studio_->fetches(), 2);
  const std::pair<const std::string*, const char*> expected[] = {{&studio_->red(), "mug"},
                                                                 {&studio_->green(), "ball"}};
  for (std::size_t i = 0; i < 2; ++i) {
    SCOPED_TRACE(i);
    const json recognition = recognize(*expected[i].first, expected[i].second);
    const json& prediction = answer["results"][i];
    EXPECT_EQ(prediction["model_version"], answer["model_version"]);
    EXPECT_DOUBLE_EQ(prediction["score"].get<double>(), recognition["probability"].get<double>());
    ASSERT_EQ(prediction["result"].size(), 1u);
    const json& result = prediction["result"][0];
    EXPECT_EQ(result["type"], "choices");
    EXPECT_EQ(result["from_name"], "grasp_type");  // from the label config
    EXPECT_EQ(result["to_name"], "photo");
    EXPECT_EQ(result["value"]["choices"], json::array({recognition["grasp"]}));
  }
}

// A task whose data Label Studio holds in another shape (the image a number, the task not an
// object) is left without a prediction, as one whose image cannot be fetched is; the others are
// answered in their places.
TEST_F(LabelStudioTest, ATaskThatCannotBeReadCostsTheOthersNothing) {
  const json good = {{"id", 1},
                     {"data", {{"picture", "/data/upload/1/red.png"}, {"thing", "mug"}}}};
  const json body = {{"label_config", kLabelConfig},
                     {"tasks",
                      {{{"id", 2}, {"data", {{"picture", 7}, {"thing", "mug"}}}},
                       good,
                       "junk",
                       {{"id", 3}, {"data", {{"picture", "/data/upload/1/red.png"}, {"thing", 5}}}},
                       {{"id", 9223372036854775808u},  // past 2^63 - 1
                        {"data", {{"picture", "/data/upload/1/red.png"}, {"thing", "mug"}}}}}}};
  const json answer = post("/ls/predict", body);
  ASSERT_EQ(answer["results"].size(), 5u);
  EXPECT_TRUE(answer["results"][4]["result"].empty());
  EXPECT_TRUE(answer["results"][0]["result"].empty());
  ASSERT_EQ(answer["results"][1]["result"].size(), 1u);
  EXPECT_EQ(answer["results"][1]["result"][0]["value"]["choices"],
            json::array({recognize(studio_->red(), "mug")["grasp"]}));
  EXPECT_TRUE(answer["results"][2]["result"].empty());
  EXPECT_TRUE(answer["results"][3]["result"].empty());
  EXPECT_EQ(studio_->fetches(), 1);
}

// Hostile clients, item 1: std::regex over a label config recursed once per character of a tag
// and overflowed the stack (a segfault, before any key was asked for on an open server).
TEST_F(LabelStudioTest, AFortyKilobyteTagAnswersCleanly) {
  const std::string huge(40 << 10, 'a');
  const std::string config = R"(<View><Image name="photo" value="$picture" title=")" + huge +
                             R"("/><Choices name="grasp_type" toName="photo" hint=")" + huge +
                             R"("><Choice value="medium_wrap"/></Choices></View>)";
  const json answer =
      predict_one(config, {{"picture", "/data/upload/1/red.png"}, {"thing", "mug"}});
  ASSERT_EQ(answer["results"].size(), 1u);
  EXPECT_EQ(answer["results"][0]["result"][0]["value"]["choices"], json::array({"medium_wrap"}));
  // Not XML at all: a clean 400, not a crash.
  auto broken = client().Post(
      "/ls/predict",
      json{{"label_config", "<View><Choices name=\"" + huge}, {"tasks", json::array()}}.dump(),
      "application/json");
  EXPECT_TRUE(test::is_error(broken, 400, "invalid_input", "label config"));
}

// Hostile clients, item 2: any http URL was fetched, 127.0.0.1 included, and the error told the
// caller what answered there.
TEST_F(LabelStudioTest, OnlyLabelStudioAndTheImageHostsAreFetched) {
  const json answer =
      post("/ls/predict",
           {{"label_config", kLabelConfig},
            {"tasks",
             {{{"id", 1}, {"data", {{"picture", internal_->url() + "/admin"}}}},
              {{"id", 2}, {"data", {{"picture", "/data/upload/1/moved.png"}}}},
              {{"id", 3}, {"data", {{"picture", "http://localhost:1/x.png"}}}},
              {{"id", 4}, {"data", {{"picture", "file:///etc/passwd"}}}},
              {{"id", 5}, {"data", {{"picture", images_->url() + "/bucket/green.png"}}}}}}});
  EXPECT_EQ(internal_->hits(), 0);  // neither directly nor through Label Studio's redirect
  ASSERT_EQ(answer["results"].size(), 5u);
  for (int i = 0; i < 4; ++i) {
    SCOPED_TRACE(i);
    EXPECT_EQ(answer["results"][i]["result"], json::array());
    EXPECT_EQ(answer["results"][i]["score"], 0.0);
  }
  EXPECT_EQ(answer.dump().find("internal-secret"), std::string::npos);
  EXPECT_EQ(answer.dump().find("127.0.0.1"), std::string::npos);
  // An --label-studio-image-host is fetched, and Label Studio's token does not go there.
  EXPECT_EQ(answer["results"][4]["result"][0]["value"]["choices"], json::array({"power_sphere"}));
  EXPECT_EQ(images_->fetches(), 1);
  EXPECT_EQ(images_->with_authorization(), 0);

  // A webhook's fetch refused says only that, and as the request's fault: asking again with the
  // same address cannot help, so Label Studio is not told to retry (503).
  const json created =
      webhook("ANNOTATION_CREATED", 41, "medium_wrap", 400, internal_->url() + "/admin");
  EXPECT_EQ(created["error"]["message"],
            "the task's image is not one this server may fetch (its address or host: see "
            "--label-studio-url and --label-studio-image-host)");
  EXPECT_EQ(internal_->hits(), 0);
}

// Hostile clients, item 2: a body was downloaded whole and only then compared with the cap.
TEST_F(LabelStudioTest, AnImageOverTheBodyCapIsCutOffWhileItStreams) {
  for (const char* path : {"/data/upload/1/huge-chunked.png", "/data/upload/1/huge-declared.png"}) {
    SCOPED_TRACE(path);
    const std::size_t before = studio_->huge_bytes_sent();
    const json answer = predict_one(kLabelConfig, {{"picture", path}});
    EXPECT_EQ(answer["results"][0]["result"], json::array());
    // 2 MiB cap: what was sent past it is what the sockets buffer, far from the 64 MiB offered.
    EXPECT_LT(studio_->huge_bytes_sent() - before, 16u << 20);
  }
}

// Protocols, item 3: predictions named our ids, so a config's "Power Sphere" never matched.
TEST_F(LabelStudioTest, PredictionsUseTheConfigsOwnChoiceValues) {
  const json answer = replay("/ls/predict", "predict_request.json");
  ASSERT_EQ(answer["results"].size(), 2u);
  EXPECT_EQ(answer["results"][0]["result"][0]["value"]["choices"], json::array({"Medium Wrap"}));
  EXPECT_EQ(answer["results"][1]["result"][0]["value"]["choices"], json::array({"Power Sphere"}));

  // A type the config does not offer is left out: the best fused type among those it offers.
  const std::string offers_two =
      R"(<View><Image name="photo" value="$picture"/><Choices name="g" toName="photo">)"
      R"(<Choice value="Power Sphere"/><Choice value="Lateral Tripod"/></Choices></View>)";
  const json recognition = recognize(studio_->red(), "mug");
  ASSERT_EQ(recognition["grasp"], "medium_wrap");
  const double sphere = recognition["fused"]["power_sphere"];
  const double tripod = recognition["fused"]["lateral_tripod"];
  const json only =
      predict_one(offers_two, {{"picture", "/data/upload/1/red.png"}, {"thing", "mug"}});
  EXPECT_EQ(only["results"][0]["result"][0]["value"]["choices"],
            json::array({tripod > sphere ? "Lateral Tripod" : "Power Sphere"}));
  EXPECT_DOUBLE_EQ(only["results"][0]["score"].get<double>(), std::max(sphere, tripod));

  // A choice we do not know is named in setup's answer.
  const json setup = replay("/ls/setup", "setup_request.json");
  EXPECT_EQ(setup["unknown_choices"], json::array({"Karate Chop"}));
}

// Protocols, items 4 and 5: the first <Image> was fetched whatever <Choices toName> said, and
// single-quoted attributes were not read at all.
TEST_F(LabelStudioTest, TheImageIsTheOneTheChoicesPointAt) {
  // grasp_config.xml: name='grasp_type' toName='photo', and photo is the second <Image>.
  const json answer = replay("/ls/predict", "predict_request.json");
  EXPECT_EQ(answer["results"][0]["result"][0]["from_name"], "grasp_type");
  EXPECT_EQ(answer["results"][0]["result"][0]["to_name"], "photo");
  // Task 3's picture is red.png, its reference green.png; task 4's the other way round.
  EXPECT_EQ(studio_->fetches_of("/data/upload/1/red.png"), 1);
  EXPECT_EQ(studio_->fetches_of("/data/upload/1/green.png"), 1);
  EXPECT_EQ(answer["results"][0]["result"][0]["value"]["choices"], json::array({"Medium Wrap"}));
}

// Protocols, item 6: s3:// and friends were refused as "not http(s)", and upload/... (no
// leading slash, as exports hold it) had no /data/ prefix.
TEST_F(LabelStudioTest, CloudUrisGoThroughLabelStudiosPresignEndpoint) {
  const json answer = post(
      "/ls/predict", {{"label_config", kLabelConfig},
                      {"tasks",
                       {{{"id", 17}, {"data", {{"picture", "s3://grasp-bucket/frames/red.png"}}}},
                        {{"id", 18}, {"data", {{"picture", "gs://grasp-bucket/green.png"}}}},
                        {{"id", 19}, {"data", {{"picture", "upload/1/red.png"}}}}}}});
  ASSERT_EQ(answer["results"].size(), 3u);
  EXPECT_EQ(studio_->presigned(), (std::vector<std::string>{"17 s3://grasp-bucket/frames/red.png",
                                                            "18 gs://grasp-bucket/green.png"}));
  EXPECT_EQ(answer["results"][0]["result"][0]["value"]["choices"], json::array({"medium_wrap"}));
  EXPECT_EQ(answer["results"][1]["result"][0]["value"]["choices"], json::array({"power_sphere"}));
  EXPECT_EQ(answer["results"][2]["result"][0]["value"]["choices"], json::array({"medium_wrap"}));
  EXPECT_EQ(studio_->fetches_of("/data/upload/1/red.png"), 1);
  // The presigned URL is on the image host, reached by the 303; the token stayed home.
  EXPECT_EQ(images_->fetches(), 2);
  EXPECT_EQ(images_->with_authorization(), 0);
}

// Protocols, item 7: label-studio-ml-backend's tests/test_api.py sends "tasks" as one object
// (and a config with no controls at all).
TEST_F(LabelStudioTest, TheSdkTestsSingleTaskObjectIsAccepted) {
  const json answer = replay("/ls/predict", "sdk_test_predict.json");
  ASSERT_EQ(answer["results"].size(), 1u);
  EXPECT_EQ(answer["results"][0]["result"], json::array());  // the task has no image
  EXPECT_EQ(answer["results"][0]["score"], 0.0);
}

// Protocols, item 10: one image that could not be fetched answered the whole batch 503.
TEST_F(LabelStudioTest, OneUnreachableImageLeavesOnlyItsTaskEmpty) {
  const json answer =
      post("/ls/predict", {{"label_config", kLabelConfig},
                           {"tasks",
                            {{{"id", 1}, {"data", {{"picture", "/data/upload/1/red.png"}}}},
                             {{"id", 2}, {"data", {{"picture", "/data/upload/1/blue.png"}}}},
                             {{"id", 3}, {"data", {{"picture", "/data/upload/1/broken.png"}}}},
                             {{"id", 4}, {"data", {{"picture", "/data/upload/1/green.png"}}}}}}});
  ASSERT_EQ(answer["results"].size(), 4u);
  EXPECT_EQ(answer["results"][0]["result"][0]["value"]["choices"], json::array({"medium_wrap"}));
  for (int i : {1, 2}) {
    SCOPED_TRACE(i);
    EXPECT_EQ(answer["results"][i]["result"], json::array());
    EXPECT_EQ(answer["results"][i]["score"], 0.0);
    EXPECT_EQ(answer["results"][i]["model_version"], answer["model_version"]);
  }
  EXPECT_EQ(answer["results"][3]["result"][0]["value"]["choices"], json::array({"power_sphere"}));
}

TEST_F(LabelStudioTest, WebhooksBecomeAnnotationsAndRepeatsChangeNothing) {
  const double before = mug_count("medium_wrap");
  const json created = webhook("ANNOTATION_CREATED", 41, "MediumWrap");
  EXPECT_EQ(created["status"], "created");
  EXPECT_EQ(annotations()["count"], 1);
  EXPECT_EQ(mug_count("medium_wrap"), before + 1);
  const std::int64_t revision = server_->affordances().revision();
  const int fetches = studio_->fetches();

  const json again = webhook("ANNOTATION_CREATED", 41, "MediumWrap");
  EXPECT_EQ(again["status"], "unchanged");
  EXPECT_EQ(again["annotation"], created["annotation"]);
  EXPECT_EQ(annotations()["count"], 1);
  EXPECT_EQ(server_->affordances().revision(), revision);
  EXPECT_EQ(studio_->fetches(), fetches);

  EXPECT_EQ(webhook("ANNOTATION_UPDATED", 41, "power_sphere")["status"], "updated");
  const json listed = annotations();
  ASSERT_EQ(listed["count"], 1);
  EXPECT_EQ(listed["annotations"][0]["grasp"], "power_sphere");
  EXPECT_EQ(listed["annotations"][0]["subject"], "label-studio-user-7");
  EXPECT_EQ(mug_count("medium_wrap"), before);
  EXPECT_EQ(webhook("ANNOTATION_UPDATED", 41, "power_sphere")["status"], "unchanged");

  EXPECT_EQ(webhook("ANNOTATION_DELETED", 41, "")["status"], "deleted");
  EXPECT_EQ(annotations()["count"], 0);
  const std::int64_t after_delete = server_->affordances().revision();
  EXPECT_EQ(webhook("ANNOTATION_DELETED", 41, "")["status"], "unchanged");
  EXPECT_EQ(server_->affordances().revision(), after_delete);

  const json other = post("/ls/webhook", {{"action", "PROJECT_UPDATED"}, {"project", {{"id", 1}}}});
  EXPECT_EQ(other["status"], "ignored");
}

TEST_F(LabelStudioTest, ARealAnnotationCreatedDeliveryUsesTheConfigsChoices) {
  const json created = replay("/ls/webhook", "webhook_annotation_created.json");
  EXPECT_EQ(created["status"], "created");
  const json listed = annotations();
  ASSERT_EQ(listed["count"], 1);
  EXPECT_EQ(listed["annotations"][0]["grasp"], "medium_wrap");  // "Medium Wrap"
  EXPECT_EQ(listed["annotations"][0]["object"], "mug");
  EXPECT_EQ(studio_->fetches_of("/data/upload/1/red.png"), 1);  // the picture, not the reference
}

// Protocols, item 8: ANNOTATIONS_CREATED (a list under "annotation", one task each) was ignored.
TEST_F(LabelStudioTest, BulkCreatedAnnotationsAreEachStored) {
  const json created = replay("/ls/webhook", "webhook_annotations_created.json");
  EXPECT_EQ(created["action"], "ANNOTATIONS_CREATED");
  EXPECT_EQ(created["status"], "created");
  const json first = annotations("label-studio:51");
  const json second = annotations("label-studio:52");
  ASSERT_EQ(first["count"], 1);
  ASSERT_EQ(second["count"], 1);
  EXPECT_EQ(first["annotations"][0]["grasp"], "medium_wrap");
  EXPECT_EQ(first["annotations"][0]["object"], "mug");
  EXPECT_EQ(second["annotations"][0]["grasp"], "power_sphere");
  EXPECT_EQ(second["annotations"][0]["object"], "ball");

  const json removed = replay("/ls/webhook", "webhook_annotations_deleted.json");
  EXPECT_EQ(removed["status"], "deleted");
  EXPECT_EQ(removed["removed"], 2);
  EXPECT_EQ(annotations("label-studio:51")["count"], 0);
  EXPECT_EQ(annotations("label-studio:52")["count"], 0);
}

// Structure, item 12: the old annotation was deleted before the new one was recognized, so a
// replacement that failed (here: an image that does not decode) lost the label.
TEST_F(LabelStudioTest, AReplacementThatFailsKeepsTheAnnotation) {
  EXPECT_EQ(webhook("ANNOTATION_CREATED", 41, "medium_wrap")["status"], "created");
  const double count = mug_count("medium_wrap");
  const double sphere = mug_count("power_sphere");
  const json failed =
      webhook("ANNOTATION_UPDATED", 41, "power_sphere", 415, "/data/upload/1/broken.png");
  EXPECT_TRUE(failed.contains("error"));
  const json listed = annotations();
  ASSERT_EQ(listed["count"], 1);
  EXPECT_EQ(listed["annotations"][0]["grasp"], "medium_wrap");
  EXPECT_EQ(mug_count("medium_wrap"), count);
  EXPECT_EQ(mug_count("power_sphere"), sphere);
}

TEST_F(LabelStudioTest, ConcurrentDeliveriesOfOneEventStoreOneAnnotation) {
  const double before = mug_count("medium_wrap");
  std::vector<std::thread> threads;
  std::atomic<int> ok{0};
  for (int i = 0; i < 4; ++i) {
    threads.emplace_back([&] {
      const json body = fixture("webhook_annotation_created.json", studio_->url());
      auto result = client().Post("/ls/webhook", body.dump(), "application/json");
      if (result && result->status == 200) ++ok;
    });
  }
  for (auto& t : threads) t.join();
  EXPECT_EQ(ok, 4);
  EXPECT_EQ(annotations()["count"], 1);
  EXPECT_EQ(mug_count("medium_wrap"), before + 1);
}

TEST_F(LabelStudioTest, TheWebhookIsAWriteAndAnUnknownGraspIsRefused) {
  auto anonymous = server_->client();
  EXPECT_TRUE(test::is_error(
      anonymous.Post("/ls/webhook", R"({"action":"ANNOTATION_CREATED"})", "application/json"), 401,
      "unauthorized"));
  const json refused = webhook("ANNOTATION_CREATED", 41, "karate_chop", 400);
  EXPECT_NE(refused["error"]["message"].get<std::string>().find("karate_chop"), std::string::npos);
  // An id of 2^63 would wrap to a negative one.
  const json wrapped =
      post("/ls/webhook",
           {{"action", "ANNOTATION_CREATED"},
            {"annotation", {{"id", 9223372036854775808ull}, {"result", json::array()}}},
            {"task", {{"id", 3}, {"data", {{"picture", "/data/upload/1/red.png"}}}}}},
           400);
  EXPECT_NE(wrapped["error"]["message"].get<std::string>().find("below 2^63"), std::string::npos)
      << wrapped;
  EXPECT_EQ(annotations()["count"], 0);
}

// Protocols, item 9: the SDK answers health at its root, which Label Studio may ask.
TEST_F(LabelStudioTest, TheRootAnswersLikeHealthWithoutAKey) {
  auto root = server_->client().Get("/ls/");
  ASSERT_TRUE(root);
  EXPECT_EQ(root->status, 200);
  EXPECT_EQ(test::json_of(root)["status"], "UP");
}

// Protocols, item 11: Label Studio's train hooks (POST /train with the annotated tasks, or the
// START_TRAINING webhook) start the server's own training, and only with the admin key.
TEST_F(LabelStudioTest, TheTrainHooksStartTheServersTraining) {
  auto anonymous = server_->client();
  EXPECT_TRUE(
      test::is_error(anonymous.Post("/ls/train", "{}", "application/json"), 401, "unauthorized"));
  const json started = replay("/ls/train", "train_request.json", 201);
  EXPECT_EQ(started["status"], "ok");
  EXPECT_TRUE(started["job"].is_string());
  server_->training().wait();
  EXPECT_NE(server_->training().status().state, TrainingStatus::State::kIdle);
  EXPECT_EQ(server_->training().status().started_at, started["job"]);

  const json again = replay("/ls/webhook", "webhook_start_training.json", 201);
  EXPECT_EQ(again["action"], "START_TRAINING");
  EXPECT_EQ(again["status"], "ok");
  server_->training().wait();
  EXPECT_EQ(server_->training().status().started_at, again["job"]);
  // Two jobs within one second are told apart: the id is the start to the millisecond.
  EXPECT_NE(again["job"], started["job"]);
  EXPECT_EQ(again["job"].get<std::string>().size(), std::string("2026-01-01T00:00:00.123Z").size());
}

// Protocols, item 9: newer personal access tokens are JWT refresh tokens; label-studio-sdk
// (tokens/client_ext.py) exchanges them at /api/token/refresh/ and sends "Bearer <access>".
class LabelStudioPersonalTokenTest : public LabelStudioTest {
 protected:
  std::string pat() const override {
    return jwt({{"token_type", "refresh"}, {"exp", unix_now() + 3600}, {"user_id", 7}});
  }
  std::string token() const override { return pat(); }
};

TEST_F(LabelStudioPersonalTokenTest, APersonalAccessTokenIsExchangedAndSentAsBearer) {
  const json answer =
      post("/ls/predict", {{"label_config", kLabelConfig},
                           {"tasks",
                            {{{"id", 1}, {"data", {{"picture", "/data/upload/1/red.png"}}}},
                             {{"id", 2}, {"data", {{"picture", "/data/upload/1/green.png"}}}}}}});
  EXPECT_EQ(answer["results"][0]["result"][0]["value"]["choices"], json::array({"medium_wrap"}));
  EXPECT_EQ(answer["results"][1]["result"][0]["value"]["choices"], json::array({"power_sphere"}));
  EXPECT_EQ(studio_->refreshes(), 1);  // the access token is kept until it expires
}

// Hostile clients, item 2: with --read-key and no --label-studio-basic-auth, every /ls route but
// health answered without a key (and /ls/predict ran a whole recognition for anyone).
TEST(LabelStudioKeysTest, TheRoutesFollowTheReadAndAdminKeys) {
  GRASP_REQUIRE_MODEL(test::colour_model_dir());
  test::ApiServer::Setup setup;
  setup.options.read_key = "reader";
  setup.options.api_key = "admin";
  test::ApiServer server(setup);
  const std::string predict =
      json{{"tasks", {{{"data", {{"image", "data:image/png;base64,AAAA"}}}}}}}.dump();
  auto anonymous = server.client();
  EXPECT_TRUE(test::is_error(anonymous.Post("/ls/setup", "{}", "application/json"), 401,
                             "unauthorized", "--read-key"));
  EXPECT_TRUE(test::is_error(anonymous.Post("/ls/predict", predict, "application/json"), 401,
                             "unauthorized"));
  EXPECT_TRUE(test::is_error(
      anonymous.Post("/ls/webhook", R"({"action":"PROJECT_UPDATED"})", "application/json"), 401,
      "unauthorized", "--api-key"));
  auto health = anonymous.Get("/ls/health");
  ASSERT_TRUE(health);
  EXPECT_EQ(health->status, 200);

  // Label Studio sends its key as "Token <key>"; a bearer works too.
  for (const char* scheme : {"Token ", "Bearer "}) {
    SCOPED_TRACE(scheme);
    auto reader = server.client();
    reader.set_default_headers({{"Authorization", std::string(scheme) + "reader"}});
    auto setup_answer = reader.Post("/ls/setup", "{}", "application/json");
    ASSERT_TRUE(setup_answer);
    EXPECT_EQ(setup_answer->status, 200);
    // A read key does not make a write.
    EXPECT_TRUE(test::is_error(
        reader.Post("/ls/webhook", R"({"action":"PROJECT_UPDATED"})", "application/json"), 401,
        "unauthorized"));
    auto admin = server.client();
    admin.set_default_headers({{"Authorization", std::string(scheme) + "admin"}});
    auto ignored = admin.Post("/ls/webhook", R"({"action":"PROJECT_UPDATED"})", "application/json");
    ASSERT_TRUE(ignored);
    EXPECT_EQ(ignored->status, 200);
  }
  // "Token" is Label Studio's scheme, not ours: elsewhere only a bearer counts.
  auto token = server.client();
  token.set_default_headers({{"Authorization", "Token reader"}});
  EXPECT_TRUE(test::is_error(token.Get("/v1/objects"), 401, "unauthorized"));
}

}  // namespace
}  // namespace grasp
