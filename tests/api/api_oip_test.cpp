// The Open Inference Protocol v2 over HTTP, in-process. The request bodies are the protocol's own
// documented examples (Triton's docs/protocol/extension_binary_data.md and
// extension_classification.md, KServe's required_api.md), written out byte for byte with only
// the tensor names, shapes and sizes changed to this model's IMAGE and OBJECT.
#include <gtest/gtest.h>

#include <cstring>
#include <memory>
#include <string>

#include "api_server.h"
#include "fake_classifier.h"
#include "oip_codec.h"
#include "request_head.h"

namespace grasp {
namespace {

using nlohmann::json;
using namespace std::string_literals;

// After the binary data extension's request example; the 16 bytes of IMAGE hold one 12-byte
// element, the 7 of OBJECT the name "mug".
const char kBinaryRequestHeader[] = R"({
  "model_name" : "fake",
  "inputs" : [
    {
      "name" : "IMAGE",
      "shape" : [ 1 ],
      "datatype" : "BYTES",
      "parameters" : {
        "binary_data_size" : 16
      }
    },
    {
      "name" : "OBJECT",
      "shape" : [ 1 ],
      "datatype" : "BYTES",
      "parameters" : {
        "binary_data_size" : 7
      }
    }
  ],
  "outputs" : [
    {
      "name" : "FUSED",
      "parameters" : {
        "binary_data" : true
      }
    }
  ]
}
)";

// After the classification extension's request example ("fake-jpeg!!!" in base64).
const char kClassificationRequest[] = R"({
  "id" : "42",
  "inputs" : [
    {
      "name" : "IMAGE",
      "shape" : [ 1 ],
      "datatype" : "BYTES",
      "data" : [ "ZmFrZS1qcGVnISEh" ]
    }
  ],
  "outputs" : [
    {
      "name" : "FUSED",
      "parameters" : { "classification" : 2 }
    }
  ]
}
)";

// After the required API's JSON inference request: a batch of two, one object for both, and
// no "outputs", so every output comes back as JSON.
const char kJsonBatchRequest[] = R"({
  "id" : "43",
  "inputs" : [
    {
      "name" : "IMAGE",
      "shape" : [ 2 ],
      "datatype" : "BYTES",
      "data" : [ "ZmFrZS1qcGVnISEh", "ZmFrZS1qcGVnISEh" ]
    },
    {
      "name" : "OBJECT",
      "shape" : [ 1 ],
      "datatype" : "BYTES",
      "data" : [ "mug" ]
    }
  ]
}
)";

const std::string kImage = "fake-jpeg!!!";
const std::vector<std::string> kLabels = {"medium_wrap", "power_sphere", "lateral_tripod"};

float fp32_at(const std::string& data, std::size_t index) {
  std::uint32_t bits = 0;
  for (int i = 3; i >= 0; --i) {
    bits = (bits << 8) | static_cast<unsigned char>(data[index * 4 + static_cast<std::size_t>(i)]);
  }
  float value = 0.0f;
  std::memcpy(&value, &bits, sizeof value);
  return value;
}

// {"error": "..."} and nothing else, with the status.
::testing::AssertionResult is_oip_error(const httplib::Result& result, int status,
                                        const std::string& text = "") {
  if (!result) return ::testing::AssertionFailure() << "no response";
  const auto body = json::parse(result->body, nullptr, false);
  if (result->status != status || !body.is_object() || body.size() != 1 ||
      !body.contains("error") || !body["error"].is_string() ||
      body["error"].get<std::string>().find(text) == std::string::npos) {
    return ::testing::AssertionFailure()
           << "status " << result->status << " body " << result->body << "; expected " << status
           << " {\"error\": \"..." << text << "...\"}";
  }
  return ::testing::AssertionSuccess();
}

class OipApiTest : public ::testing::Test {
 protected:
  void SetUp() override {
    test::ApiServer::Setup setup;
    setup.model = std::make_shared<test::FakeClassifier>(kLabels, Probabilities{0.2, 0.5, 0.3});
    server_ = std::make_unique<test::ApiServer>(setup);
    ObjectEdit mug;
    mug.name = "mug";
    mug.counts = NamedValues{{"medium_wrap", 3}, {"power_sphere", 1}};
    server_->affordances().put(mug, {});
  }

  // What /v1/recognize answers for the same image and object.
  json v1_recognize(const std::string& object) {
    auto result =
        server_->client().Post(("/v1/recognize?object=" + object).c_str(), kImage, "image/jpeg");
    EXPECT_TRUE(result && result->status == 200);
    return test::json_of(result);
  }

  std::unique_ptr<test::ApiServer> server_;
};

TEST_F(OipApiTest, ServerMetadataNamesTheExtensions) {
  auto result = server_->client().Get("/v2");
  ASSERT_TRUE(result);
  EXPECT_EQ(result->status, 200);
  const auto body = test::json_of(result);
  EXPECT_EQ(body["name"], "grasp-server");
  EXPECT_TRUE(body["version"].is_string());
  EXPECT_EQ(body["extensions"], json({"binary_tensor_data", "classification"}));
}

TEST_F(OipApiTest, HealthAndModelReadinessAnswerWithTheStatus) {
  auto client = server_->client();
  EXPECT_EQ(client.Get("/v2/health/live")->status, 200);
  EXPECT_EQ(client.Get("/v2/health/ready")->status, 200);
  EXPECT_EQ(client.Get("/v2/models/fake/ready")->status, 200);
  EXPECT_TRUE(is_oip_error(client.Get("/v2/models/other/ready"), 404, "serves 'fake'"));
}

TEST(OipLoadingTest, NotReadyWhileTheModelLoads) {
  test::ApiServer::Setup setup;
  setup.load_colour_model = false;
  test::ApiServer server(setup);
  auto client = server.client();
  EXPECT_EQ(client.Get("/v2/health/live")->status, 200);
  auto ready = client.Get("/v2/health/ready");
  ASSERT_TRUE(ready);
  EXPECT_EQ(ready->status, 400);  // the protocol's "false" is a 4xx
  EXPECT_EQ(test::json_of(ready)["ready"], false);
  EXPECT_EQ(client.Get("/v2/models/fake/ready")->status, 400);
  EXPECT_TRUE(is_oip_error(client.Get("/v2/models/fake"), 503, "loading"));
  EXPECT_TRUE(
      is_oip_error(client.Post("/v2/models/fake/infer", kClassificationRequest, "application/json"),
                   503, "loading"));
}

TEST_F(OipApiTest, ModelMetadataListsTheLabelOrderOfTheOutputs) {
  auto result = server_->client().Get("/v2/models/fake");
  ASSERT_TRUE(result);
  EXPECT_EQ(result->status, 200);
  const auto body = test::json_of(result);
  EXPECT_EQ(body["name"], "fake");
  EXPECT_EQ(body["parameters"]["labels"], json(kLabels));
  EXPECT_EQ(body["inputs"][0], json({{"name", "IMAGE"}, {"datatype", "BYTES"}, {"shape", {-1}}}));
  EXPECT_EQ(body["inputs"][1]["name"], "OBJECT");
  ASSERT_EQ(body["outputs"].size(), 3u);
  for (std::size_t i = 0; i < 3; ++i) {
    EXPECT_EQ(body["outputs"][i]["name"], api::kOipOutputs[i]);
    EXPECT_EQ(body["outputs"][i]["datatype"], "FP32");
    EXPECT_EQ(body["outputs"][i]["shape"], json({-1, 3}));
  }
  EXPECT_TRUE(is_oip_error(server_->client().Get("/v2/models/other"), 404, "no model 'other'"));
}

// tritonclient.http with model_version="1" (the version the metadata lists) builds these paths:
// get_model_metadata -> v2/models/{m}/versions/1, is_model_ready -> .../versions/1/ready,
// infer -> POST .../versions/1/infer.
TEST_F(OipApiTest, TheListedVersionIsServedWhereTritonClientsAskForIt) {
  auto client = server_->client();
  const auto metadata = client.Get("/v2/models/fake/versions/1");
  ASSERT_TRUE(metadata);
  EXPECT_EQ(metadata->status, 200);
  EXPECT_EQ(test::json_of(metadata), test::json_of(client.Get("/v2/models/fake")));
  EXPECT_EQ(test::json_of(metadata)["versions"], json({"1"}));
  const auto ready = client.Get("/v2/models/fake/versions/1/ready");
  ASSERT_TRUE(ready);
  EXPECT_EQ(ready->status, 200);
  EXPECT_EQ(test::json_of(ready), json({{"ready", true}}));
  const auto infer =
      client.Post("/v2/models/fake/versions/1/infer", kClassificationRequest, "application/json");
  ASSERT_TRUE(infer);
  EXPECT_EQ(infer->status, 200) << infer->body;
  // The version that answered, as Triton names it.
  EXPECT_EQ(test::json_of(infer)["model_version"], "1");
  EXPECT_EQ(test::json_of(infer)["outputs"],
            test::json_of(client.Post("/v2/models/fake/infer", kClassificationRequest,
                                      "application/json"))["outputs"]);
  for (const char* path : {"/v2/models/fake/versions/2", "/v2/models/fake/versions/2/ready"}) {
    EXPECT_TRUE(is_oip_error(client.Get(path), 404, "has no version 2; it serves version 1"))
        << path;
  }
  EXPECT_TRUE(is_oip_error(
      client.Post("/v2/models/fake/versions/2/infer", kClassificationRequest, "application/json"),
      404, "has no version 2"));
  EXPECT_TRUE(is_oip_error(client.Get("/v2/models/other/versions/1"), 404, "no model 'other'"));
}

TEST_F(OipApiTest, TheRootWithASlashIsServerMetadataAndUnknownPathsAnswerInTheProtocolsShape) {
  auto client = server_->client();
  const auto slash = client.Get("/v2/");
  ASSERT_TRUE(slash);
  EXPECT_EQ(slash->status, 200);
  EXPECT_EQ(test::json_of(slash), test::json_of(client.Get("/v2")));
  EXPECT_TRUE(is_oip_error(client.Get("/v2/nothing"), 404, "no route GET /v2/nothing"));
  EXPECT_TRUE(is_oip_error(client.Get("/v2/repository/index"), 404));
  // A path it serves with another method: 405, still in the protocol's shape.
  EXPECT_TRUE(is_oip_error(client.Delete("/v2/models/fake"), 405, "it takes GET, HEAD"));
}

TEST_F(OipApiTest, BinaryDataExtensionRequestFromTheSpecification) {
  const std::string header = kBinaryRequestHeader;
  const std::string binary = "\x0c\x00\x00\x00"s + kImage +
                             "\x03\x00\x00\x00"
                             "mug"s;
  ASSERT_EQ(binary.size(), 16u + 7u);
  httplib::Headers headers = {{"Inference-Header-Content-Length", std::to_string(header.size())}};
  auto result = server_->client().Post("/v2/models/fake/infer", headers, header + binary,
                                       "application/octet-stream");
  ASSERT_TRUE(result);
  ASSERT_EQ(result->status, 200) << result->body;
  EXPECT_EQ(result->get_header_value("Content-Type"), "application/octet-stream");
  const std::size_t json_length =
      std::stoul(result->get_header_value("Inference-Header-Content-Length"));
  ASSERT_LE(json_length, result->body.size());
  const auto response = json::parse(result->body.substr(0, json_length));
  const std::string data = result->body.substr(json_length);
  EXPECT_EQ(response["model_name"], "fake");
  ASSERT_EQ(response["outputs"].size(), 1u);
  const auto& fused = response["outputs"][0];
  EXPECT_EQ(fused["name"], "FUSED");
  EXPECT_EQ(fused["datatype"], "FP32");
  EXPECT_EQ(fused["shape"], json({1, 3}));
  EXPECT_EQ(fused["parameters"]["binary_data_size"], 12);
  ASSERT_EQ(data.size(), 12u);
  // The same numbers as /v1/recognize, in the label order of the metadata: the object counted.
  const json expected = v1_recognize("mug");
  EXPECT_TRUE(expected["object"]["known"].get<bool>());
  for (std::size_t i = 0; i < kLabels.size(); ++i) {
    EXPECT_FLOAT_EQ(fp32_at(data, i), expected["fused"][kLabels[i]].get<float>()) << kLabels[i];
  }
  EXPECT_NE(expected["fused"]["power_sphere"], 0.5);  // the affordance moved it
}

TEST_F(OipApiTest, ClassificationExtensionRequestFromTheSpecification) {
  auto result =
      server_->client().Post("/v2/models/fake/infer", kClassificationRequest, "application/json");
  ASSERT_TRUE(result);
  ASSERT_EQ(result->status, 200) << result->body;
  EXPECT_EQ(result->get_header_value("Content-Type"), "application/json");
  const auto body = test::json_of(result);
  EXPECT_EQ(body["id"], "42");
  ASSERT_EQ(body["outputs"].size(), 1u);
  EXPECT_EQ(body["outputs"][0], json({{"name", "FUSED"},
                                      {"shape", {1, 2}},
                                      {"datatype", "BYTES"},
                                      {"data", {"0.5:1:power_sphere", "0.3:2:lateral_tripod"}}}));
}

TEST_F(OipApiTest, JsonBatchAnswersEveryOutputOneRowPerImage) {
  auto result =
      server_->client().Post("/v2/models/fake/infer", kJsonBatchRequest, "application/json");
  ASSERT_TRUE(result);
  ASSERT_EQ(result->status, 200) << result->body;
  const auto body = test::json_of(result);
  EXPECT_EQ(body["id"], "43");
  ASSERT_EQ(body["outputs"].size(), 3u);
  const json expected = v1_recognize("mug");
  const char* v1_names[] = {"fused", "classifier", "affordance"};
  for (std::size_t o = 0; o < 3; ++o) {
    const auto& tensor = body["outputs"][o];
    SCOPED_TRACE(tensor.dump());
    EXPECT_EQ(tensor["name"], api::kOipOutputs[o]);
    EXPECT_EQ(tensor["shape"], json({2, 3}));
    ASSERT_EQ(tensor["data"].size(), 6u);
    for (std::size_t row = 0; row < 2; ++row) {
      for (std::size_t i = 0; i < 3; ++i) {
        EXPECT_DOUBLE_EQ(tensor["data"][row * 3 + i].get<double>(),
                         expected[v1_names[o]][kLabels[i]].get<double>());
      }
    }
  }
}

TEST(OipPixelLimitTest, ABatchOverThePixelLimitInAllIs413InTheProtocolsShape) {
  auto model = std::make_shared<test::FakeClassifier>(kLabels, Probabilities{0.2, 0.5, 0.3});
  model->set_max_pixels(40'000'000);
  test::ApiServer::Setup setup;
  setup.model = model;
  test::ApiServer server(setup);
  // Four images of 20 MP ("5000x4000" in base64), each under the limit.
  json request = {{"inputs",
                   {{{"name", "IMAGE"},
                     {"shape", {4}},
                     {"datatype", "BYTES"},
                     {"data", std::vector<std::string>(4, "NTAwMHg0MDAw")}}}}};
  EXPECT_TRUE(is_oip_error(
      server.client().Post("/v2/models/fake/infer", request.dump(), "application/json"), 413,
      "the 4 images declare 80000000 pixels in all, over the limit of 40000000"));
  EXPECT_EQ(model->calls(), 0);
  request["inputs"][0]["shape"] = {2};
  request["inputs"][0]["data"] = std::vector<std::string>(2, "NTAwMHg0MDAw");
  EXPECT_EQ(
      server.client().Post("/v2/models/fake/infer", request.dump(), "application/json")->status,
      200);
}

TEST_F(OipApiTest, ErrorsUseTheProtocolShapeAndV1KeepsItsOwn) {
  auto client = server_->client();
  const auto infer = [&](const std::string& body, const httplib::Headers& headers = {}) {
    return client.Post("/v2/models/fake/infer", headers, body, "application/json");
  };
  EXPECT_TRUE(is_oip_error(infer("{"), 400, "not valid JSON"));
  EXPECT_TRUE(is_oip_error(
      infer(R"({"inputs":[{"name":"PIXELS","shape":[1],"datatype":"BYTES","data":["x"]}]})"), 400,
      "unknown input 'PIXELS'"));
  EXPECT_TRUE(is_oip_error(
      infer(R"({"inputs":[{"name":"IMAGE","shape":[1],"datatype":"BYTES","data":["YmFk"]}]})"), 400,
      "corrupt"));  // "bad", which the fake decoder refuses
  EXPECT_TRUE(
      is_oip_error(infer(kClassificationRequest, {{"Inference-Header-Content-Length", "99999"}}),
                   400, "Inference-Header-Content-Length"));
  // Past 64 bits: not quoted back as 18446744073709551615, the value strtoull clamps it to.
  EXPECT_TRUE(is_oip_error(
      infer(kClassificationRequest, {{"Inference-Header-Content-Length", "99999999999999999999"}}),
      400, "Inference-Header-Content-Length must be a byte count, not '99999999999999999999'"));
  EXPECT_TRUE(
      is_oip_error(infer(kClassificationRequest, {{"Inference-Header-Content-Length", "+5"}}), 400,
                   "must be a byte count, not '+5'"));
  EXPECT_TRUE(is_oip_error(
      infer(kClassificationRequest,
            {{"Inference-Header-Content-Length", "5"}, {"Inference-Header-Content-Length", "6"}}),
      400, "sent more than once"));
  EXPECT_TRUE(is_oip_error(
      client.Post("/v2/models/other/infer", kClassificationRequest, "application/json"), 404,
      "no model 'other'"));
  EXPECT_TRUE(is_oip_error(client.Get("/v2/models/fake/versions"), 404));
  EXPECT_TRUE(test::is_error(client.Get("/v1/objects/ghost"), 404, "not_found", "ghost"));
  // Refused with the head, before any route is known: the path still chooses the shape.
  EXPECT_TRUE(is_oip_error(infer(kClassificationRequest, {{"Content-Encoding", "gzip"}}), 415,
                           "send it uncompressed"));
  EXPECT_TRUE(api::names_oip_path("GET /v2 HTTP/1.1"));
  EXPECT_TRUE(api::names_oip_path("GET /v2?x HTTP/1.1"));
  EXPECT_FALSE(api::names_oip_path("GET /v2x HTTP/1.1"));
  EXPECT_FALSE(api::names_oip_path("GET /v1/v2/ HTTP/1.1"));
}

}  // namespace
}  // namespace grasp
