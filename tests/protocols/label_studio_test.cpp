// The Label Studio ML backend under /ls, against a fake Label Studio (an httplib server on
// another ephemeral port) that serves task images only with the right token.
#include <gtest/gtest.h>

#include <atomic>
#include <memory>
#include <string>
#include <thread>

#include "api_server.h"
#include "test_images.h"

namespace grasp {
namespace {

using nlohmann::json;

const char kLabelConfig[] =
    R"(<View><Image name="photo" value="$picture"/><Choices name="grasp_type" toName="photo">)"
    R"(<Choice value="medium_wrap"/><Choice value="power_sphere"/></Choices></View>)";

// Serves /data/upload/1/{red,green}.png to requests carrying "Authorization: Token secret".
class FakeLabelStudio {
 public:
  FakeLabelStudio() {
    red_ = test::encode(test::solid(32, 32, test::kRed), ".png");
    green_ = test::encode(test::solid(32, 32, test::kGreen), ".png");
    server_.Get("/data/upload/1/(red|green)\\.png",
                [this](const httplib::Request& request, httplib::Response& response) {
                  ++fetches_;
                  if (request.get_header_value("Authorization") != "Token secret") {
                    response.status = 401;
                    return;
                  }
                  response.set_content(request.matches[1] == "red" ? red_ : green_, "image/png");
                });
    port_ = server_.bind_to_any_port("127.0.0.1");
    thread_ = std::thread([this] { server_.listen_after_bind(); });
    const auto deadline = std::chrono::steady_clock::now() + std::chrono::seconds(10);
    while (!server_.is_running() && std::chrono::steady_clock::now() < deadline) {
      std::this_thread::sleep_for(std::chrono::milliseconds(1));
    }
  }
  ~FakeLabelStudio() {
    server_.stop();
    thread_.join();
  }
  std::string url() const { return "http://127.0.0.1:" + std::to_string(port_); }
  int fetches() const { return fetches_; }
  const std::string& red() const { return red_; }
  const std::string& green() const { return green_; }

 private:
  httplib::Server server_;
  int port_ = 0;
  std::thread thread_;
  std::atomic<int> fetches_{0};
  std::string red_;
  std::string green_;
};

class LabelStudioTest : public ::testing::Test {
 protected:
  void SetUp() override {
    GRASP_REQUIRE_MODEL(test::colour_model_dir());
    studio_ = std::make_unique<FakeLabelStudio>();
    test::ApiServer::Setup setup;
    setup.seed = true;
    setup.options.label_studio = {studio_->url(), "secret", "thing", "ls:pw"};
    setup.options.api_key = "admin";
    server_ = std::make_unique<test::ApiServer>(setup);
  }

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

  json webhook(const std::string& action, std::int64_t ls_id, const std::string& grasp,
               int status = 200) {
    json annotation = {{"id", ls_id}, {"completed_by", 7}, {"result", json::array()}};
    if (!grasp.empty()) {
      annotation["result"].push_back({{"from_name", "grasp_type"},
                                      {"to_name", "photo"},
                                      {"type", "choices"},
                                      {"value", {{"choices", {grasp}}}}});
    }
    return post(
        "/ls/webhook",
        {{"action", action},
         {"annotation", annotation},
         {"project", {{"id", 1}, {"label_config", kLabelConfig}}},
         {"task",
          {{"id", 3}, {"data", {{"picture", "/data/upload/1/red.png"}, {"thing", "mug"}}}}}},
        status);
  }

  json annotations() {
    return test::json_of(server_->client().Get("/v1/annotations?source=label-studio:41"));
  }

  double mug_count(const std::string& grasp) {
    const auto object = test::json_of(server_->client().Get("/v1/objects/mug"));
    return object["counts"].value(grasp, 0.0);
  }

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
  const std::string fingerprint = server_->recognition().model()->fingerprint();
  EXPECT_EQ(fingerprint.size(), 16u);
  EXPECT_EQ(before, "colour-test-model@" + fingerprint + "-r" +
                        std::to_string(server_->affordances().revision()));
  ObjectEdit edit;
  edit.name = "mug";
  edit.counts = NamedValues{{"power_sphere", 5}};
  server_->affordances().put(edit, {});
  EXPECT_NE(post("/ls/setup", json::object())["model_version"], before);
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
    auto v1 =
        server_->client().Post((std::string("/v1/recognize?object=") + expected[i].second).c_str(),
                               *expected[i].first, "image/png");
    ASSERT_TRUE(v1 && v1->status == 200);
    const json recognition = test::json_of(v1);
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

TEST_F(LabelStudioTest, ImageFetchFailuresNameTheUrl) {
  const json body = {{"tasks", {{{"data", {{"image", "/data/upload/1/blue.png"}}}}}}};
  auto result = client().Post("/ls/predict", body.dump(), "application/json");
  EXPECT_TRUE(test::is_error(result, 503, "unavailable", "/data/upload/1/blue.png"));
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

TEST_F(LabelStudioTest, TheWebhookIsAWriteAndAnUnknownGraspIsRefused) {
  auto anonymous = server_->client();
  EXPECT_TRUE(test::is_error(
      anonymous.Post("/ls/webhook", R"({"action":"ANNOTATION_CREATED"})", "application/json"), 401,
      "unauthorized"));
  const json refused = webhook("ANNOTATION_CREATED", 41, "karate_chop", 400);
  EXPECT_NE(refused["error"]["message"].get<std::string>().find("karate_chop"), std::string::npos);
  EXPECT_EQ(annotations()["count"], 0);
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
