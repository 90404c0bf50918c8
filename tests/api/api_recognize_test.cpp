// POST /v1/recognize in its three forms, in-process, on the colour test network: a solid colour
// gives logits 4·(r, g, b) + (0, 0, 0, 1) over medium_wrap, power_sphere, lateral_tripod and
// prismatic_2_finger, so every probability below is computed by hand.
#include <gtest/gtest.h>

#include <cmath>

#include "api_server.h"
#include "fake_classifier.h"
#include "test_images.h"

namespace grasp {
namespace {

using nlohmann::json;
using test::encode;
using test::is_error;
using test::json_of;
using test::solid;

const std::vector<std::string> kLabels = {"medium_wrap", "power_sphere", "lateral_tripod",
                                          "prismatic_2_finger"};

std::vector<double> softmax(const std::vector<double>& logits) {
  std::vector<double> p;
  double sum = 0.0;
  for (double v : logits) sum += std::exp(v);
  for (double v : logits) p.push_back(std::exp(v) / sum);
  return p;
}

const std::vector<double> kRed = softmax({4, 0, 0, 1});
const std::vector<double> kGreen = softmax({0, 4, 0, 1});
const std::vector<double> kBlue = softmax({0, 0, 4, 1});

std::vector<double> normalized(std::vector<double> v) {
  double sum = 0.0;
  for (double x : v) sum += x;
  for (double& x : v) x /= sum;
  return v;
}

std::vector<double> product(const std::vector<double>& a, const std::vector<double>& b) {
  std::vector<double> out;
  for (std::size_t i = 0; i < a.size(); ++i) out.push_back(a[i] * b[i]);
  return normalized(out);
}

// A distribution of the response as a vector in label order; fails if the keys are not exactly
// the model's labels or it does not sum to 1.
std::vector<double> over_labels(const json& map) {
  std::vector<double> out;
  EXPECT_EQ(map.size(), kLabels.size()) << map.dump();
  double sum = 0.0;
  for (const auto& label : kLabels) {
    EXPECT_TRUE(map.contains(label)) << label << " missing from " << map.dump();
    out.push_back(map.value(label, -1.0));
    sum += out.back();
  }
  EXPECT_NEAR(sum, 1.0, 1e-9) << map.dump();
  return out;
}

void expect_near_all(const std::vector<double>& actual, const std::vector<double>& expected) {
  ASSERT_EQ(actual.size(), expected.size());
  for (std::size_t i = 0; i < expected.size(); ++i) {
    EXPECT_NEAR(actual[i], expected[i], 1e-5) << kLabels[i];
  }
}

std::string png(const cv::Scalar& colour) { return encode(solid(32, 32, colour), ".png"); }

class RecognizeApiTest : public ::testing::Test {
 protected:
  void SetUp() override {
    GRASP_REQUIRE_MODEL(test::colour_model_dir());
    server_ = std::make_unique<test::ApiServer>();
    ASSERT_TRUE(server_->running());
    // mug: medium_wrap 1, prismatic_2_finger 39, and tripod, which the model has no label for.
    ObjectEdit mug;
    mug.name = "mug";
    mug.aliases = std::vector<std::string>{"cup"};
    mug.counts = NamedValues{{"medium_wrap", 1}, {"prismatic_2_finger", 39}, {"tripod", 4}};
    server_->affordances().put(mug, {});
  }

  httplib::Result post_form(const httplib::MultipartFormDataItems& items) {
    return server_->client().Post("/v1/recognize", items);
  }

  // p(g|o) of the mug over the labels: varied (1, 0, 0, 39)/40.
  const std::vector<double> mug_varied_ = {0.025, 0.0, 0.0, 0.975};
  std::unique_ptr<test::ApiServer> server_;
};

TEST_F(RecognizeApiTest, MultipartImageAndObjectGiveTheFusedDistribution) {
  const auto result =
      post_form({{"image", png(test::kRed), "red.png", "image/png"}, {"object", "mug", "", ""}});
  ASSERT_TRUE(result);
  ASSERT_EQ(result->status, 200) << result->body;
  EXPECT_EQ(result->get_header_value("Content-Type"), "application/json");
  const json body = json_of(result);
  const auto fused = product(kRed, mug_varied_);
  expect_near_all(over_labels(body["fused"]), fused);
  expect_near_all(over_labels(body["classifier"]), kRed);
  expect_near_all(over_labels(body["affordance"]), mug_varied_);
  expect_near_all(over_labels(body["prior"]), {0.25, 0.25, 0.25, 0.25});
  // Red alone says medium_wrap (0.92); the mug's affordance turns it to the pinch:
  // 0.92·0.025 = 0.023 against 0.046·0.975 = 0.045.
  ASSERT_GT(fused[3], fused[0]);
  EXPECT_EQ(body["grasp"], "prismatic_2_finger");
  EXPECT_EQ(body["grasp_name"], "Prismatic 2 Finger");
  EXPECT_NEAR(body["probability"].get<double>(), fused[3], 1e-5);
  EXPECT_EQ(body["object"]["query"], "mug");
  EXPECT_EQ(body["object"]["name"], "mug");
  EXPECT_EQ(body["object"]["known"], true);
  EXPECT_EQ(body["affordance_used"], true);
  EXPECT_EQ(body["affordance_conflict"], false);
  EXPECT_EQ(body["model"]["name"], "colour-test-model");
  EXPECT_EQ(body["model"]["kind"], "image_cnn");
  for (const char* stage : {"decode", "preprocess", "forward", "database", "fuse", "total"}) {
    EXPECT_TRUE(body["timings_ms"].contains(stage)) << stage;
  }
  EXPECT_EQ(body["network_runs"], json({{"network", 1}}));
}

TEST_F(RecognizeApiTest, UniformAffordanceSmoothingAndRoiAreFormFields) {
  const auto uniform = json_of(post_form({{"image", png(test::kRed), "red.png", "image/png"},
                                          {"object", "Cup", "", ""},
                                          {"affordance", "uniform", "", ""}}));
  // Observed: medium_wrap, prismatic_2_finger, tripod -> over the labels 1/2 and 1/2.
  expect_near_all(over_labels(uniform["affordance"]), {0.5, 0, 0, 0.5});
  expect_near_all(over_labels(uniform["fused"]), product(kRed, {0.5, 0, 0, 0.5}));
  EXPECT_EQ(uniform["object"]["name"], "mug");
  EXPECT_EQ(uniform["object"]["query"], "Cup");

  const auto smoothed = json_of(post_form({{"image", png(test::kRed), "red.png", "image/png"},
                                           {"object", "mug", "", ""},
                                           {"smoothing", "0.4", "", ""}}));
  // 0.6·(0.025, 0, 0, 0.975) + 0.4·0.25.
  const std::vector<double> affordance = {0.115, 0.1, 0.1, 0.685};
  expect_near_all(over_labels(smoothed["affordance"]), affordance);
  expect_near_all(over_labels(smoothed["fused"]), product(kRed, affordance));

  cv::Mat image = solid(64, 32, test::kRed);
  image(cv::Rect(32, 0, 32, 32)).setTo(test::kBlue);
  const auto roi = json_of(post_form(
      {{"image", encode(image, ".png"), "two.png", "image/png"}, {"roi", "32,0,32,32", "", ""}}));
  expect_near_all(over_labels(roi["classifier"]), kBlue);
}

TEST_F(RecognizeApiTest, UnknownOrMissingObjectGivesTheClassifierAndSaysSo) {
  const auto unknown = json_of(post_form(
      {{"image", png(test::kGreen), "g.png", "image/png"}, {"object", "teapot", "", ""}}));
  expect_near_all(over_labels(unknown["fused"]), kGreen);
  expect_near_all(over_labels(unknown["affordance"]), {0.25, 0.25, 0.25, 0.25});
  EXPECT_EQ(unknown["object"]["query"], "teapot");
  EXPECT_EQ(unknown["object"]["name"], nullptr);
  EXPECT_EQ(unknown["object"]["known"], false);
  EXPECT_EQ(unknown["affordance_used"], false);
  EXPECT_EQ(unknown["grasp"], "power_sphere");
  ASSERT_FALSE(unknown["notes"].empty());
  // The server looks the name up in WordNet, as main.cpp wires it, and says what it found.
  const std::string note = unknown["notes"][0].get<std::string>();
  EXPECT_NE(note.find("no known object within"), std::string::npos) << note;
  EXPECT_NE(note.find("'teapot'"), std::string::npos) << note;
  EXPECT_NE(note.find("the affordance is the prior"), std::string::npos) << note;

  const auto none = json_of(post_form({{"image", png(test::kGreen), "g.png", "image/png"}}));
  expect_near_all(over_labels(none["fused"]), kGreen);
  EXPECT_EQ(none["object"]["query"], "");
  EXPECT_EQ(none["object"]["known"], false);
}

TEST_F(RecognizeApiTest, SeveralImagePartsAreABatchAnsweredInOrder) {
  const auto result =
      post_form({{"image", png(test::kBlue), "1.png", "image/png"},
                 {"image", png(test::kRed), "2.png", "image/png"},
                 {"image", encode(solid(32, 32, test::kGreen), ".jpg"), "3.jpg", "image/jpeg"},
                 {"object", "teapot", "", ""}});
  ASSERT_TRUE(result);
  ASSERT_EQ(result->status, 200) << result->body;
  const json body = json_of(result);
  ASSERT_EQ(body["results"].size(), 3u);
  expect_near_all(over_labels(body["results"][0]["classifier"]), kBlue);
  expect_near_all(over_labels(body["results"][1]["classifier"]), kRed);
  EXPECT_EQ(body["results"][2]["grasp"], "power_sphere");
  for (const auto& one : body["results"]) EXPECT_EQ(one["object"]["query"], "teapot");
}

TEST_F(RecognizeApiTest, ARawImageBodyTakesTheObjectFromTheQuery) {
  auto client = server_->client();
  const auto result = client.Post("/v1/recognize?object=mug", png(test::kRed), "image/png");
  ASSERT_TRUE(result);
  ASSERT_EQ(result->status, 200) << result->body;
  expect_near_all(over_labels(json_of(result)["fused"]), product(kRed, mug_varied_));
  const auto jpeg = client.Post("/v1/recognize?object=spoon%20rest&affordance=uniform",
                                encode(solid(32, 32, test::kBlue), ".jpg"), "image/jpeg");
  ASSERT_TRUE(jpeg);
  ASSERT_EQ(jpeg->status, 200) << jpeg->body;
  EXPECT_EQ(json_of(jpeg)["object"]["query"], "spoon rest");
  EXPECT_EQ(json_of(jpeg)["grasp"], "lateral_tripod");
  const auto octets = client.Post("/v1/recognize", encode(solid(8, 8, test::kRed), ".bmp"),
                                  "application/octet-stream");
  ASSERT_TRUE(octets);
  EXPECT_EQ(octets->status, 200) << octets->body;
}

// RFC 7578 lets parameters follow the boundary; the HTTP library took them for part of it.
TEST_F(RecognizeApiTest, AFormWhoseContentTypeHasParametersAfterTheBoundary) {
  const std::string body =
      "--XyZ\r\nContent-Disposition: form-data; name=\"image\"; "
      "filename=\"red.png\"\r\nContent-Type: image/png\r\n\r\n" +
      png(test::kRed) +
      "\r\n--XyZ\r\nContent-Disposition: form-data; name=\"object\"\r\n\r\n"
      "mug\r\n--XyZ--\r\n";
  const auto result = server_->client().Post("/v1/recognize", body,
                                             "multipart/form-data; boundary=XyZ; charset=utf-8");
  ASSERT_TRUE(result);
  ASSERT_EQ(result->status, 200) << result->body;
  EXPECT_EQ(json_of(result)["object"]["query"], "mug");
}

using test::base64;

TEST_F(RecognizeApiTest, JsonWithABase64Image) {
  auto client = server_->client();
  const json request = {{"image", base64(png(test::kRed))}, {"object", "mug"}};
  const auto result = client.Post("/v1/recognize", request.dump(), "application/json");
  ASSERT_TRUE(result);
  ASSERT_EQ(result->status, 200) << result->body;
  expect_near_all(over_labels(json_of(result)["fused"]), product(kRed, mug_varied_));

  cv::Mat image = solid(64, 32, test::kRed);
  image(cv::Rect(32, 0, 32, 32)).setTo(test::kBlue);
  const json with_roi = {{"image", "data:image/png;base64," + base64(encode(image, ".png"))},
                         {"roi", {{"x", 32}, {"y", 0}, {"width", 32}, {"height", 32}}},
                         {"smoothing", 0}};
  const auto roi = client.Post("/v1/recognize", with_roi.dump(), "application/json; charset=utf-8");
  ASSERT_TRUE(roi);
  ASSERT_EQ(roi->status, 200) << roi->body;
  expect_near_all(over_labels(json_of(roi)["classifier"]), kBlue);

  const json batch = {{"images", {base64(png(test::kGreen)), base64(png(test::kBlue))}},
                      {"roi", "0,0,16,16"}};
  const auto many = client.Post("/v1/recognize", batch.dump(), "application/json");
  ASSERT_TRUE(many);
  ASSERT_EQ(many->status, 200) << many->body;
  ASSERT_EQ(json_of(many)["results"].size(), 2u);
  EXPECT_EQ(json_of(many)["results"][1]["grasp"], "lateral_tripod");
}

// An "object" of 30 MiB once cost 15.6 s of lookups and a 92 MB answer that echoed it.
TEST_F(RecognizeApiTest, AnObjectOverTheNameLimitIs400NamingTheFieldAndTheLimit) {
  const std::string over(101, 'a');
  const std::string huge(1 << 20, 'a');
  for (const std::string* object : {&over, &huge}) {
    const auto form = post_form(
        {{"image", png(test::kRed), "red.png", "image/png"}, {"object", *object, "", ""}});
    EXPECT_TRUE(is_error(form, 400, "invalid_input", "object is longer than 100 bytes"));
    EXPECT_LT(form->body.size(), 1000u) << "the answer does not echo the name";
    const json body = {{"image", "data:image/png;base64," + base64(png(test::kRed))},
                       {"object", *object}};
    EXPECT_TRUE(is_error(server_->client().Post("/v1/recognize", body.dump(), "application/json"),
                         400, "invalid_input", "object is longer than 100 bytes"));
  }
  EXPECT_TRUE(is_error(server_->client().Post(("/v1/recognize?object=" + over).c_str(),
                                              png(test::kRed), "image/png"),
                       400, "invalid_input", "object is longer than 100 bytes"));
  // At the limit a name is still a name: it resolves to nothing and says so.
  const auto at_limit = post_form({{"image", png(test::kRed), "red.png", "image/png"},
                                   {"object", std::string(100, 'a'), "", ""}});
  ASSERT_EQ(at_limit->status, 200) << at_limit->body;
  EXPECT_EQ(json_of(at_limit)["object"]["known"], false);
}

TEST(RecognizeApiConflict, AnAffordanceZeroWhereTheClassifierIsNotIsFlaggedNotNaN) {
  test::ApiServer::Setup setup;
  setup.model = std::make_shared<test::FakeClassifier>(kLabels, Probabilities{0.7, 0.0, 0.3, 0.0});
  test::ApiServer server(setup);
  ObjectEdit ball;
  ball.name = "ball";
  ball.counts = NamedValues{{"power_sphere", 2}};
  server.affordances().put(ball, {});
  const auto result = server.client().Post(
      "/v1/recognize", httplib::MultipartFormDataItems{{"image", "any bytes", "x.png", "image/png"},
                                                       {"object", "ball", "", ""}});
  ASSERT_TRUE(result);
  ASSERT_EQ(result->status, 200) << result->body;
  const json body = json_of(result);
  EXPECT_EQ(body["affordance_conflict"], true);
  expect_near_all(over_labels(body["fused"]), {0.7, 0.0, 0.3, 0.0});
  EXPECT_EQ(body["grasp"], "medium_wrap");
  EXPECT_EQ(body["fused"].dump().find("null"), std::string::npos) << "NaN is written as null";
}

TEST(RecognizeApiHands, EveryOtherHandComesWithItsOwnDistributionsAndAnswer) {
  auto model = std::make_shared<test::FakeClassifier>(kLabels, Probabilities{0.7, 0.1, 0.1, 0.1});
  model->set_other_hands({{0.1, 0.1, 0.7, 0.1}});
  test::ApiServer::Setup setup;
  setup.model = model;
  test::ApiServer server(setup);
  const auto result = server.client().Post(
      "/v1/recognize",
      httplib::MultipartFormDataItems{{"image", "any bytes", "x.png", "image/png"}});
  ASSERT_TRUE(result);
  ASSERT_EQ(result->status, 200) << result->body;
  const json body = json_of(result);
  EXPECT_EQ(body["grasp"], "medium_wrap");
  ASSERT_EQ(body["other_hands"].size(), 1u);
  const json& other = body["other_hands"][0];
  EXPECT_EQ(other["grasp"], kLabels[2]);
  EXPECT_NEAR(other["probability"].get<double>(), 0.7, 1e-9);
  expect_near_all(over_labels(other["classifier"]), {0.1, 0.1, 0.7, 0.1});
  expect_near_all(over_labels(other["fused"]), {0.1, 0.1, 0.7, 0.1});
  EXPECT_TRUE(other.contains("box"));
}

}  // namespace
}  // namespace grasp
