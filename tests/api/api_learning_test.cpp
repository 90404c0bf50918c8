// The learning loop over HTTP, on the colour test network: its features are the image's mean RGB,
// so a generated set whose labels depend on the colour is one a learned head can learn and the
// untrained network gets wrong.
#include <gtest/gtest.h>

#include <cmath>
#include <map>
#include <mutex>
#include <thread>

#include "api_server.h"
#include "fake_classifier.h"
#include "learned_heads.h"
#include "test_images.h"
#include "test_paths.h"

namespace grasp {
namespace {

using nlohmann::json;
using test::ApiServer;
using test::json_of;

httplib::Result annotate(httplib::Client& client, const cv::Scalar& bgr, const std::string& object,
                         const std::string& grasp, const std::string& subject,
                         const std::string& purpose = "") {
  httplib::MultipartFormDataItems form = {
      {"image", test::encode(test::solid(24, 24, bgr), ".png"), "a.png", "image/png"},
      {"object", object, "", ""},
      {"grasp", grasp, "", ""},
      {"subject", subject, "", ""}};
  if (!purpose.empty()) form.push_back({"purpose", purpose, "", ""});
  return client.Post("/v1/annotations", form);
}

// Reddish images are labelled power_sphere and bluish ones tripod; the untrained network calls
// red medium_wrap and blue lateral_tripod, so it gets every one wrong.
void annotate_colour_set(httplib::Client& client, int per_class) {
  for (int i = 0; i < per_class; ++i) {
    const double shade = 150 + 100.0 * i / per_class;
    ASSERT_EQ(
        annotate(client, {20, 30, shade}, "widget", "power_sphere", "s" + std::to_string(i % 3))
            ->status,
        201);
    ASSERT_EQ(
        annotate(client, {shade, 30, 20}, "widget", "tripod", "s" + std::to_string(i % 3))->status,
        201);
  }
}

json wait_for_training(httplib::Client& client) {
  for (int i = 0; i < 500; ++i) {
    json status = json_of(client.Get("/v1/models/train"));
    if (status["state"] != "running") return status;
    std::this_thread::sleep_for(std::chrono::milliseconds(20));
  }
  return nullptr;
}

class LearningApiTest : public ::testing::Test {
 protected:
  void SetUp() override { GRASP_REQUIRE_MODEL(test::colour_model_dir()); }
};

TEST_F(LearningApiTest, AnnotationsMoveCountsAndADeleteUndoesThem) {
  ApiServer server;
  auto client = server.client();
  const json first = json_of(annotate(client, test::kRed, "widget", "medium_wrap", "alice"));
  EXPECT_EQ(first["grasp"], "medium_wrap");
  EXPECT_EQ(first["features"], 3);     // the mean RGB the network computed
  EXPECT_EQ(first["mirrored"], true);  // and the mirror image's, to train on too
  EXPECT_EQ(first["recognition"]["grasp"], "medium_wrap");
  EXPECT_EQ(first["image_sha256"].get<std::string>().size(), 64u);
  annotate(client, test::kRed, "widget", "MediumWrap", "bob");
  const json third = json_of(annotate(client, test::kBlue, "widget", "tripod", "bob"));
  EXPECT_EQ(json_of(client.Get("/v1/objects/widget"))["counts"],
            (json{{"medium_wrap", 2.0}, {"tripod", 1.0}}));

  EXPECT_EQ(client.Delete("/v1/annotations/" + std::to_string(first["id"].get<int>()))->status,
            204);
  EXPECT_EQ(client.Delete("/v1/annotations/" + std::to_string(third["id"].get<int>()))->status,
            204);
  EXPECT_EQ(json_of(client.Get("/v1/objects/widget"))["counts"], (json{{"medium_wrap", 1.0}}));
  EXPECT_TRUE(
      test::is_error(client.Delete("/v1/annotations/" + std::to_string(third["id"].get<int>())),
                     404, "not_found"));
  const json listed = json_of(client.Get("/v1/annotations?subject=bob"));
  EXPECT_EQ(listed["count"], 1);
}

// A filter given with nothing in it is refused, not read as no filter (an unset variable in
// "?subject=$WHO" listed every label); an object the table lacks finds the labels written under
// its name in any spelling (training ones, or those of an object deleted since).
TEST_F(LearningApiTest, AListFilterFindsWhatItNamesAndNeverWidensToEverything) {
  ApiServer server;
  auto client = server.client();
  annotate(client, test::kRed, "widget", "medium_wrap", "alice");
  httplib::MultipartFormDataItems training = {
      {"image", test::encode(test::solid(32, 32, test::kBlue), ".png"), "b.png", "image/png"},
      {"object", "gizmo", "", ""},
      {"grasp", "tripod", "", ""},
      {"purpose", "training", "", ""}};
  ASSERT_EQ(client.Post("/v1/annotations", training)->status, 201);
  ASSERT_EQ(client.Get("/v1/objects/gizmo")->status, 404) << "a training label creates nothing";
  EXPECT_EQ(json_of(client.Get("/v1/annotations?object=gizmo"))["count"], 1);
  EXPECT_EQ(json_of(client.Get("/v1/annotations?object=Gizmo"))["count"], 1)
      << "the name as a known object's is compared, up to case, spaces and punctuation";
  ASSERT_EQ(client.Delete("/v1/objects/widget")->status, 204);
  EXPECT_EQ(json_of(client.Get("/v1/annotations?object=widget"))["count"], 1);
  EXPECT_EQ(json_of(client.Get("/v1/annotations?object=nothing"))["count"], 0);
  for (const char* query : {"subject=", "source=,", "exclude_subject=", "purpose="}) {
    SCOPED_TRACE(query);
    EXPECT_TRUE(test::is_error(client.Get(std::string("/v1/annotations?") + query), 400,
                               "invalid_input", "names no value"));
  }
  EXPECT_TRUE(test::is_error(client.Get("/v1/annotations?object="), 400, "invalid_input",
                             "object is empty"));
  for (const char* query : {"object=%20", "subject=%20%20", "source=-"}) {
    SCOPED_TRACE(query);
    EXPECT_TRUE(test::is_error(client.Get(std::string("/v1/annotations?") + query), 400,
                               "invalid_input", "names nothing"));
  }
  // The same in a body: an empty list is no filter the client meant.
  EXPECT_TRUE(test::is_error(
      client.Post("/v1/objects/gizmo/rebuild", R"({"subjects": []})", "application/json"), 400,
      "invalid_input", "\"subjects\" is empty"));
  EXPECT_TRUE(test::is_error(client.Post("/v1/evaluate", R"({"sources": []})", "application/json"),
                             400, "invalid_input", "\"sources\" is empty"));
  EXPECT_TRUE(test::is_error(
      client.Put("/v1/models/prior", R"({"from": "annotations", "filter": {"subjects": []}})",
                 "application/json"),
      400, "invalid_input", "\"subjects\" is empty"));
  EXPECT_TRUE(
      test::is_error(client.Post("/v1/models/train", R"({"object": ""})", "application/json"), 400,
                     "invalid_input", "object is empty"));
  // A training on labels it never trains on is refused now, not by the job it would start.
  EXPECT_TRUE(test::is_error(
      client.Post("/v1/models/train", R"({"purposes": ["evaluation"]})", "application/json"), 400,
      "invalid_input", "never trained on"));
  EXPECT_EQ(json_of(client.Get("/v1/models/train"))["state"], "idle");
}

TEST_F(LearningApiTest, BadAnnotationsAreRefusedAndChangeNothing) {
  ApiServer server;
  auto client = server.client();
  const auto before = json_of(client.Get("/v1/objects"))["revision"];
  EXPECT_TRUE(test::is_error(annotate(client, test::kRed, "widget", "no_such_grasp", "a"), 400,
                             "invalid_input", "no_such_grasp"));
  httplib::MultipartFormDataItems broken = {{"image", "not an image", "a.png", "image/png"},
                                            {"object", "widget", "", ""},
                                            {"grasp", "tripod", "", ""}};
  EXPECT_TRUE(
      test::is_error(client.Post("/v1/annotations", broken), 415, "unsupported_media_type"));
  EXPECT_EQ(json_of(client.Get("/v1/objects"))["revision"], before);
  EXPECT_EQ(json_of(client.Get("/v1/annotations"))["count"], 0);
}

// The three forms /v1/recognize takes, as /openapi.json documents them for annotations too.
TEST_F(LearningApiTest, AnAnnotationComesAsAFormAsJsonOrAsTheImageWithTheFieldsInTheQuery) {
  ApiServer server;
  auto client = server.client();
  const std::string png = test::encode(test::solid(24, 24, test::kRed), ".png");
  const json body = {{"image", test::base64(png)},
                     {"object", "widget"},
                     {"grasp", "Power Sphere"},
                     {"subject", "alice"}};
  auto from_json = client.Post("/v1/annotations", body.dump(), "application/json");
  ASSERT_TRUE(from_json);
  EXPECT_EQ(from_json->status, 201) << from_json->body;
  EXPECT_EQ(json_of(from_json)["grasp"], "power_sphere");
  EXPECT_EQ(json_of(from_json)["subject"], "alice");
  auto raw =
      client.Post("/v1/annotations?object=widget&grasp=tripod&source=camera-2", png, "image/png");
  ASSERT_TRUE(raw);
  EXPECT_EQ(raw->status, 201) << raw->body;
  EXPECT_EQ(json_of(raw)["grasp"], "tripod");
  EXPECT_EQ(json_of(raw)["source"], "camera-2");
  EXPECT_EQ(json_of(client.Get("/v1/objects/widget"))["counts"],
            json({{"power_sphere", 1.0}, {"tripod", 1.0}}));

  // Each form refuses what is missing or mistyped, and nothing is stored.
  EXPECT_TRUE(test::is_error(client.Post("/v1/annotations?object=widget", png, "image/png"), 400,
                             "invalid_input", "grasp"));
  EXPECT_TRUE(
      test::is_error(client.Post("/v1/annotations", R"({"object": "widget", "grasp": "tripod"})",
                                 "application/json"),
                     400, "invalid_input", "\"image\""));
  EXPECT_TRUE(test::is_error(
      client.Post("/v1/annotations", json{{"image", test::base64(png)}, {"grasp", 3}}.dump(),
                  "application/json"),
      400, "invalid_input", "\"grasp\" must be a string"));
  EXPECT_TRUE(test::is_error(client.Post("/v1/annotations?grasp=tripod", "", "image/png"), 400,
                             "invalid_input", "empty"));
  EXPECT_TRUE(test::is_error(client.Post("/v1/annotations?grasp=tripod", png, "text/plain"), 415,
                             "unsupported_media_type"));
  EXPECT_EQ(json_of(client.Get("/v1/annotations"))["count"], 2);

  // One annotation per image: relabelling with replace swaps it, count and all.
  auto relabel = client.Post(
      "/v1/annotations?object=widget&grasp=lateral&source=camera-2&replace=true", png, "image/png");
  ASSERT_TRUE(relabel);
  EXPECT_EQ(relabel->status, 201) << relabel->body;
  EXPECT_EQ(json_of(client.Get("/v1/annotations?source=camera-2"))["count"], 1);
  EXPECT_EQ(json_of(client.Get("/v1/objects/widget"))["counts"],
            json({{"lateral", 1.0}, {"power_sphere", 1.0}}));
  EXPECT_GT(json_of(relabel)["id"].get<long>(), json_of(raw)["id"].get<long>());
  EXPECT_TRUE(
      test::is_error(client.Post("/v1/annotations?grasp=tripod&replace=true", png, "image/png"),
                     400, "invalid_input", "replace needs a source"));
}

TEST_F(LearningApiTest, AnnotationNamesOverTheLimitAre400NamingTheField) {
  ApiServer server;
  auto client = server.client();
  const std::string over(101, 'x');
  EXPECT_TRUE(test::is_error(annotate(client, test::kRed, over, "tripod", "alice"), 400,
                             "invalid_input", "object is longer than 100 bytes"));
  EXPECT_TRUE(test::is_error(annotate(client, test::kRed, "widget", "tripod", over), 400,
                             "invalid_input", "subject is longer than 100 bytes"));
  EXPECT_EQ(json_of(client.Get("/v1/annotations"))["count"], 0);
}

TEST_F(LearningApiTest, RebuildFromOtherSubjectsKeepsTestLabelsOutOfTheAffordance) {
  ApiServer server;
  auto client = server.client();
  annotate(client, test::kRed, "widget", "medium_wrap", "alice");
  annotate(client, test::kBlue, "widget", "tripod", "bob");
  const json rebuilt = json_of(client.Post(
      "/v1/objects/widget/rebuild", R"({"exclude_subjects": ["alice"]})", "application/json"));
  EXPECT_EQ(rebuilt["counts"], (json{{"tripod", 1.0}}));
}

TEST_F(LearningApiTest, ARebuildThatMatchesNoAnnotationIsRefusedAndChangesNothing) {
  ApiServer server;
  auto client = server.client();
  annotate(client, test::kRed, "widget", "medium_wrap", "alice");
  // An imported distribution, as a CSV import leaves it: the object's affordance until rebuilt.
  ASSERT_EQ(client.Put("/v1/affordances.csv", ",widget\ntripod,1\n", "text/csv")->status, 200);
  const json before = json_of(client.Get("/v1/objects/widget"));
  const std::string csv = client.Get("/v1/affordances.csv")->body;

  // A typo in the filter matches no label: emptying the counts and dropping the distribution
  // would leave an all-zero object that the CSV export omits and a replace import then deletes.
  EXPECT_TRUE(test::is_error(
      client.Post("/v1/objects/widget/rebuild", R"({"subjects": ["alcie"]})", "application/json"),
      409, "conflict", "no annotations match"));
  EXPECT_EQ(json_of(client.Get("/v1/objects/widget")), before);
  EXPECT_EQ(client.Get("/v1/affordances.csv")->body, csv);
}

// A rebuild is a write of the object: If-Match holds it to the revision its client read, and a
// filter key it does not know (the query's spelling, a typo) is refused, not read as no filter.
TEST_F(LearningApiTest, ARebuildHonoursIfMatchAndRefusesKeysItDoesNotRead) {
  ApiServer server;
  auto client = server.client();
  annotate(client, test::kRed, "widget", "medium_wrap", "alice");
  annotate(client, test::kBlue, "widget", "tripod", "bob");
  const auto read = client.Get("/v1/objects/widget");
  const std::string tag = read->get_header_value("ETag");
  const json before = json_of(read);
  const auto post = [&](const std::string& body, const httplib::Headers& headers = {}) {
    return client.Post("/v1/objects/widget/rebuild", headers, body, "application/json");
  };
  EXPECT_TRUE(test::is_error(post("{}", {{"If-Match", "\"r1\""}}), 412, "precondition_failed",
                             "'widget' is at revision"));
  EXPECT_TRUE(test::is_error(post("{}", {{"If-Match", "foo"}}), 400, "invalid_input", "If-Match"));
  EXPECT_TRUE(test::is_error(post("{}", {{"If-None-Match", "*"}}), 412, "precondition_failed",
                             "already exists"));
  EXPECT_TRUE(test::is_error(post(R"({"exclude_subject": ["alice"]})"), 400, "invalid_input",
                             "unknown field \"exclude_subject\" (known: subjects, "
                             "exclude_subjects, sources, purposes)"));
  EXPECT_TRUE(test::is_error(post(R"({"object": "gadget"})"), 400, "invalid_input",
                             "the one its path names"));
  EXPECT_EQ(json_of(client.Get("/v1/objects/widget")), before);
  const auto rebuilt = post(R"({"exclude_subjects": ["alice"]})", {{"If-Match", tag}});
  ASSERT_EQ(rebuilt->status, 200) << rebuilt->body;
  EXPECT_EQ(json_of(rebuilt)["counts"], (json{{"tripod", 1.0}}));
  EXPECT_TRUE(
      test::is_error(client.Post("/v1/models/train", R"({"held_outt": 0.2})", "application/json"),
                     400, "invalid_input", "unknown field \"held_outt\""));
  EXPECT_TRUE(
      test::is_error(client.Post("/v1/evaluate", R"({"subject": ["bob"]})", "application/json"),
                     400, "invalid_input", "unknown field \"subject\""));
}

// What the model endpoints cannot read is refused, not read as something else.
TEST_F(LearningApiTest, TrainingEvaluationAndThePriorRefuseWhatTheyCannotRead) {
  ApiServer server;
  auto client = server.client();
  const auto post = [&](const char* path, const char* body) {
    return client.Post(path, body, "application/json");
  };
  EXPECT_TRUE(test::is_error(post("/v1/models/train", R"({"seed": 1e30})"), 400, "invalid_input",
                             "seed must be a whole number"));
  EXPECT_TRUE(test::is_error(post("/v1/models/train", R"({"seed": -1})"), 400, "invalid_input",
                             "seed must be a whole number"));
  EXPECT_TRUE(test::is_error(post("/v1/models/train", R"({"held_out": "half"})"), 400,
                             "invalid_input", "held_out must be a number"));
  EXPECT_TRUE(test::is_error(post("/v1/evaluate?format=xml", "{}"), 400, "invalid_input",
                             "format must be \"json\" or \"text\", not 'xml'"));
  EXPECT_TRUE(test::is_error(
      client.Put("/v1/models/prior", R"({"from": "annotations", "prior": {"tripod": 1}})",
                 "application/json"),
      400, "invalid_input", "not \"prior\""));
  EXPECT_EQ(json_of(client.Get("/v1/models/train"))["state"], "idle");
}

TEST_F(LearningApiTest, ALearnedHeadBeatsTheUntrainedOneOnHeldOutAnnotationsAndIsSwappedIn) {
  ApiServer server;
  auto client = server.client();
  annotate_colour_set(client, 12);
  ASSERT_EQ(client.Post("/v1/models/train", "{}", "application/json")->status, 202);
  const json status = wait_for_training(client);
  ASSERT_EQ(status["state"], "done") << status.dump();
  const json& result = status["result"];
  EXPECT_TRUE(result["accepted"].get<bool>()) << result.dump();
  EXPECT_EQ(result["current_accuracy"], 0.0);  // the untrained network is wrong on every one
  EXPECT_GT(result["held_out_accuracy"].get<double>(), 0.9);
  EXPECT_EQ(result["held_out"], 6);  // a quarter of each label, stratified
  EXPECT_EQ(result["examples"], 18);
  EXPECT_EQ(result["mirrored_examples"], 18);  // each also trained on as its mirror image
  EXPECT_EQ(result["served_examples"], 24);    // once accepted, refitted with the held-out six
  // Fitted on the cross-validation's out-of-fold predictions, within the searched range.
  EXPECT_GT(result["temperature"].get<double>(), 0.05);
  EXPECT_LT(result["temperature"].get<double>(), 20.0);
  EXPECT_GT(result["cv_log_loss"].get<double>(), 0.0);
  EXPECT_EQ(result["labels"], (json{"power_sphere", "tripod"}));

  const json models = json_of(client.Get("/v1/models"));
  EXPECT_EQ(models["active"], "colour-test-model+learned-v1");
  EXPECT_EQ(models["models"][0]["prior"], (json{{"power_sphere", 0.5}, {"tripod", 0.5}}));
  const std::string description = models["models"][0]["description"];
  EXPECT_EQ(description.rfind("softmax regression trained on 24 annotations", 0), 0u)
      << description;

  // The swapped-in head answers new images: blue is now a tripod.
  httplib::MultipartFormDataItems blue = {
      {"image", test::encode(test::solid(24, 24, {230, 30, 20}), ".png"), "b.png", "image/png"}};
  const json answer = json_of(client.Post("/v1/recognize", blue));
  EXPECT_EQ(answer["grasp"], "tripod");
  EXPECT_EQ(answer["model"]["kind"], "learned_head");

  // The Open Inference Protocol keeps the name its clients were configured with; the head's
  // version is the one served. The name GET /v1/models gives reaches it too.
  const json metadata = json_of(client.Get("/v2/models/colour-test-model"));
  EXPECT_EQ(metadata["name"], "colour-test-model");
  EXPECT_EQ(metadata["versions"], (json{"1"}));
  EXPECT_EQ(client.Get("/v2/models/colour-test-model+learned-v1/ready")->status, 200);
  EXPECT_EQ(client.Get("/v2/models/colour-test-model/versions/1/ready")->status, 200);

  // And it can be taken back: the model as shipped is served again, and stays so.
  const auto retired = client.Delete("/v1/models/head");
  ASSERT_EQ(retired->status, 200) << retired->body;
  EXPECT_EQ(json_of(retired), (json{{"retired", 1}, {"active", "colour-test-model"}}));
  EXPECT_EQ(json_of(client.Get("/v1/models"))["active"], "colour-test-model");
  EXPECT_EQ(json_of(client.Post("/v1/recognize", blue))["model"]["kind"], "image_cnn");
  EXPECT_TRUE(test::is_error(client.Delete("/v1/models/head"), 404, "not_found",
                             "no learned head is served"));

  // Trained again, the head is a new version (the retired one's is not given again), and the
  // protocol serves that version under the same name.
  ASSERT_EQ(client.Post("/v1/models/train", "{}", "application/json")->status, 202);
  ASSERT_TRUE(wait_for_training(client)["result"]["accepted"].get<bool>());
  EXPECT_EQ(json_of(client.Get("/v1/models"))["active"], "colour-test-model+learned-v2");
  EXPECT_EQ(json_of(client.Get("/v2/models/colour-test-model"))["versions"], (json{"2"}));
  EXPECT_EQ(client.Get("/v2/models/colour-test-model/versions/2/ready")->status, 200);
  EXPECT_EQ(client.Get("/v2/models/colour-test-model/versions/1/ready")->status, 404);
}

// Once the service is told to stop (the server is stopping), neither a job nor a training in the
// caller's thread starts (a job stopped part-way: training_service_test.cpp).
TEST_F(LearningApiTest, AStoppedTrainingSwapsNothingInAndNoneStartsAfter) {
  ApiServer server;
  auto client = server.client();
  annotate_colour_set(client, 12);
  server.training().stop();
  EXPECT_TRUE(test::is_error(client.Post("/v1/models/train", "{}", "application/json"), 503,
                             "unavailable", "the server is stopping"));
  try {
    server.training().train(TrainingRequest{});
    ADD_FAILURE() << "a stopped service trained";
  } catch (const Error& e) {
    EXPECT_EQ(e.code(), ErrorCode::kUnavailable);
    EXPECT_NE(std::string(e.what()).find("the server is stopping"), std::string::npos);
  }
  EXPECT_EQ(json_of(client.Get("/v1/models"))["active"], "colour-test-model");
}

// The head served learns from every label, the held-out ones too: trained again on the same
// labels, it is judged by the answers recorded when they arrived (which nothing had learned
// from), not by its own, which would have seen them and beaten every new head.
TEST_F(LearningApiTest, AServedHeadIsNotJudgedOnLabelsItLearnedFrom) {
  ApiServer server;
  auto client = server.client();
  annotate_colour_set(client, 12);
  ASSERT_EQ(client.Post("/v1/models/train", "{}", "application/json")->status, 202);
  const json first = wait_for_training(client)["result"];
  ASSERT_TRUE(first["accepted"].get<bool>()) << first.dump();
  ASSERT_EQ(client.Post("/v1/models/train", "{}", "application/json")->status, 202);
  const json second = wait_for_training(client)["result"];
  EXPECT_EQ(second["current_accuracy"], first["current_accuracy"]) << second.dump();
  EXPECT_TRUE(second["accepted"].get<bool>()) << second.dump();
  EXPECT_EQ(json_of(client.Get("/v1/models"))["active"], "colour-test-model+learned-v2");
}

// A held-out part that leaves too few labels to learn from is refused, not fitted on five.
TEST_F(LearningApiTest, AHeldOutPartThatLeavesTooFewToTrainOnIsRefused) {
  ApiServer server;
  auto client = server.client();
  annotate_colour_set(client, 6);
  ASSERT_EQ(client.Post("/v1/models/train", R"({"held_out": 0.9})", "application/json")->status,
            202);
  const json status = wait_for_training(client);
  EXPECT_EQ(status["state"], "failed") << status.dump();
  EXPECT_NE(status["error"].get<std::string>().find("annotations to train on; at least 10"),
            std::string::npos)
      << status.dump();
  EXPECT_EQ(json_of(client.Get("/v1/models"))["active"], "colour-test-model");
}

// A head stored for the fake model's features, of `dimensions` features that weigh nothing.
LearnedHead stored_head(std::size_t dimensions) {
  return test::blank_head("fake", {"medium_wrap", "tripod"}, dimensions);
}

// Retiring a head gives back the newest one before it that reads this model's features, past
// one of another layout (a server of another version trained it), not the model without a head.
TEST(RetireHeadTest, RetiringAHeadGivesBackTheNewestOneOfItsLayout) {
  auto model = std::make_shared<test::FakeClassifier>(
      std::vector<std::string>{"medium_wrap", "tripod"}, Probabilities{0.5, 0.5});
  model->set_feature_dimensions(3);
  test::ApiServer::Setup setup;
  setup.model = model;
  setup.load_colour_model = false;
  ApiServer server(setup);
  ASSERT_EQ(server.head_store().save(stored_head(3)), 1);
  ASSERT_EQ(server.head_store().save(stored_head(7)), 2);
  ASSERT_EQ(server.head_store().save(stored_head(3)), 3);
  server.serve(
      serving_model_with_head(serving_model(model, ""), *server.head_store().latest("fake", 3)));
  auto client = server.client();
  EXPECT_EQ(json_of(client.Get("/v1/models"))["active"], "fake+learned-v3");
  const auto retired = client.Delete("/v1/models/head");
  ASSERT_EQ(retired->status, 200) << retired->body;
  EXPECT_EQ(json_of(retired), (json{{"retired", 3}, {"active", "fake+learned-v1"}}));
  ASSERT_EQ(client.Delete("/v1/models/head")->status, 200);
  EXPECT_EQ(json_of(client.Get("/v1/models"))["active"], "fake");
}

TEST_F(LearningApiTest, TheHeadServedIsFittedOnEveryAnnotationTheHeldOutOnesToo) {
  ApiServer server;
  auto client = server.client();
  annotate_colour_set(client, 8);
  for (int i = 0; i < 4; ++i) {
    ASSERT_EQ(annotate(client, {20, 30, 157.0 + 20 * i}, "widget", "power_sphere", "s")->status,
              201);
  }
  ASSERT_EQ(client.Post("/v1/models/train", "{}", "application/json")->status, 202);
  const json status = wait_for_training(client);
  ASSERT_TRUE(status["result"]["accepted"].get<bool>()) << status.dump();
  EXPECT_EQ(status["result"]["examples"], 15);  // 9 + 6: a quarter of 12 and of 8 held out
  EXPECT_EQ(status["result"]["served_examples"], 20);
  // The served head's prior (Laplace over its examples) counts all 20 labels, 12 and 8; the
  // head fitted without the held-out five would say 10/17 and 7/17.
  const json prior = json_of(client.Get("/v1/models"))["models"][0]["prior"];
  EXPECT_DOUBLE_EQ(prior["power_sphere"].get<double>(), 13.0 / 22.0);
  EXPECT_DOUBLE_EQ(prior["tripod"].get<double>(), 9.0 / 22.0);
}

TEST_F(LearningApiTest, AHeadThatIsNotBetterIsNotSwappedIn) {
  ApiServer server;
  auto client = server.client();
  // Each red image labelled both ways: nothing to learn, and the untrained network already says
  // medium_wrap, right half the time.
  for (int i = 0; i < 8; ++i) {
    const cv::Scalar red{20, 30, 150.0 + 13 * i};
    annotate(client, red, "widget", "medium_wrap", "a");
    annotate(client, red, "widget", "power_sphere", "a");
  }
  client.Post("/v1/models/train", "{}", "application/json");
  const json status = wait_for_training(client);
  ASSERT_EQ(status["state"], "done") << status.dump();
  EXPECT_FALSE(status["result"]["accepted"].get<bool>());
  EXPECT_TRUE(status["result"]["served_examples"].is_null());
  EXPECT_EQ(json_of(client.Get("/v1/models"))["active"], "colour-test-model");
}

TEST_F(LearningApiTest, TrainingWithTooFewLabelsFailsAndSaysWhy) {
  ApiServer server;
  auto client = server.client();
  annotate(client, test::kRed, "widget", "medium_wrap", "a");
  client.Post("/v1/models/train", "{}", "application/json");
  const json status = wait_for_training(client);
  EXPECT_EQ(status["state"], "failed");
  EXPECT_NE(status["error"].get<std::string>().find("at least 10"), std::string::npos);
}

// One photo labelled again and again is one example: held out beside its copies, it would score
// the new head on what it trained on and swap it in for every client.
TEST_F(LearningApiTest, ThePhotoLabelledAgainCountsOnceSoCopiesCannotSwapAHeadIn) {
  ApiServer server;
  auto client = server.client();
  for (int i = 0; i < 6; ++i) {
    ASSERT_EQ(annotate(client, test::kRed, "widget", "power_sphere", "a")->status, 201);
    ASSERT_EQ(annotate(client, test::kBlue, "widget", "tripod", "a")->status, 201);
  }
  ASSERT_EQ(client.Post("/v1/models/train", "{}", "application/json")->status, 202);
  const json status = wait_for_training(client);
  EXPECT_EQ(status["state"], "failed");
  EXPECT_EQ(status["error"],
            "training needs at least 10 annotations with features from colour-test-model; there "
            "are 2 (and 10 that repeat one of them: the same image labelled again with the same "
            "grasp counts once)");
  EXPECT_EQ(json_of(client.Get("/v1/models"))["active"], "colour-test-model");
}

// A classifier with two features that notes the thread each search of an image ran on.
class ThreadNotingClassifier : public test::FakeClassifier {
 public:
  ThreadNotingClassifier() : FakeClassifier({"medium_wrap", "tripod"}, {0.7, 0.3}) {
    set_feature_dimensions(2);
  }
  ClassifierOutput classify(std::string_view encoded,
                            const std::optional<Roi>& roi) const override {
    ClassifierOutput out = FakeClassifier::classify(encoded, roi);
    out.features = {1.0f, 2.0f};
    std::lock_guard<std::mutex> lock(mutex_);
    classify_thread_ = std::this_thread::get_id();
    return out;
  }
  std::vector<float> mirrored_features(std::string_view) const override {
    std::lock_guard<std::mutex> lock(mutex_);
    mirror_thread_ = std::this_thread::get_id();
    ++mirrors_;
    return {2.0f, 1.0f};
  }
  std::thread::id classify_thread() const {
    std::lock_guard<std::mutex> lock(mutex_);
    return classify_thread_;
  }
  std::thread::id mirror_thread() const {
    std::lock_guard<std::mutex> lock(mutex_);
    return mirror_thread_;
  }
  int mirrors() const {
    std::lock_guard<std::mutex> lock(mutex_);
    return mirrors_;
  }

 private:
  mutable std::mutex mutex_;
  mutable std::thread::id classify_thread_, mirror_thread_;
  mutable int mirrors_ = 0;
};

// A label's mirror image is searched on the inference workers, as its photo is, so that the
// workers still bound how many searches run at once; a held-out label is never mirrored.
TEST(MirroredAnnotationTest, TheMirrorIsSearchedOnTheInferenceWorkers) {
  auto model = std::make_shared<ThreadNotingClassifier>();
  test::ApiServer::Setup setup;
  setup.model = model;
  setup.load_colour_model = false;
  setup.workers = true;
  setup.options.threads = 1;
  ApiServer server(setup);
  auto client = server.client();
  const json stored = json_of(annotate(client, test::kRed, "widget", "tripod", "a"));
  EXPECT_EQ(stored["mirrored"], true) << stored.dump();
  EXPECT_NE(model->classify_thread(), std::thread::id());
  EXPECT_EQ(model->mirror_thread(), model->classify_thread());  // the one worker's
  const json held_out =
      json_of(annotate(client, test::kRed, "widget", "tripod", "a", "evaluation"));
  EXPECT_EQ(held_out["mirrored"], false);
  EXPECT_EQ(model->mirrors(), 1);
}

// Annotations whose features an older version of the model computed, in another layout, are
// left out of training, and the refusal says how many and what to do.
TEST(TrainingLayoutTest, FeaturesOfAnOlderLayoutAreLeftOutAndTheRefusalSaysSo) {
  auto model = std::make_shared<test::FakeClassifier>(std::vector<std::string>{"a", "b"},
                                                      Probabilities{0.5, 0.5});
  model->set_feature_dimensions(4);
  test::ApiServer::Setup setup;
  setup.model = model;
  setup.load_colour_model = false;
  ApiServer server(setup);
  for (int i = 0; i < 12; ++i) {
    Annotation a;
    a.object = "widget";
    a.grasp = i % 2 ? "medium_wrap" : "tripod";
    a.feature_model = "fake";
    a.features = {0.1f * static_cast<float>(i), 1.0f, 2.0f};  // three, not four
    server.annotation_store().add(a);
  }
  try {
    server.training().train(TrainingRequest{});
    ADD_FAILURE() << "training ran on features of the wrong size";
  } catch (const Error& e) {
    EXPECT_EQ(e.code(), ErrorCode::kInvalidInput);
    EXPECT_NE(std::string(e.what()).find("there are 0 (12 more hold features of an older layout "
                                         "than its 4; annotate those photos again)"),
              std::string::npos)
        << e.what();
  }
}

TEST_F(LearningApiTest, EvaluateOverStoredAnnotationsMatchesACountByHand) {
  ApiServer server;
  auto client = server.client();
  annotate_colour_set(client, 5);
  annotate(client, test::kRed, "widget", "medium_wrap", "s9");  // one the network gets right
  // By hand: the network's p(g|i) stored with each annotation, its argmax against the label.
  int right = 0, total = 0;
  const json stored = json_of(client.Get("/v1/annotations?limit=100"));
  for (const auto& a : stored["annotations"]) {
    const auto& p = a["classifier"];
    std::string best;
    double top = -1;
    for (const auto& [grasp, value] : p.items()) {
      if (value.get<double>() > top) top = value.get<double>(), best = grasp;
    }
    right += best == a["grasp"];
    ++total;
  }
  const json report = json_of(client.Post("/v1/evaluate", "{}", "application/json"));
  EXPECT_EQ(report["samples"], total);
  EXPECT_TRUE(
      test::is_error(client.Post("/v1/evaluate", R"({"subjects": ["nobody"]})", "application/json"),
                     400, "invalid_input", "no stored annotation matches the filter"));
  EXPECT_DOUBLE_EQ(report["classifier"]["accuracy"].get<double>(),
                   static_cast<double>(right) / total);
  EXPECT_EQ(right, 1);
  // tripod is never predicted by the colour network: precision undefined, null in JSON.
  for (const auto& row : report["classifier"]["per_grasp"]) {
    if (row["grasp"] == "tripod") {
      EXPECT_TRUE(row["precision"].is_null());
    }
  }
  const auto text = client.Post("/v1/evaluate?format=text", "{}", "application/json");
  EXPECT_NE(text->body.find("NaN"), std::string::npos);
}

// Held-out labels change no answer, are what evaluation uses, and are never trained on.
TEST_F(LearningApiTest, HeldOutAnnotationsChangeNothingAndAreWhatEvaluationUses) {
  ApiServer server;
  auto client = server.client();
  const json before = json_of(client.Get("/v1/objects"));
  for (int i = 0; i < 6; ++i) {
    const auto held_out =
        annotate(client, test::kRed, "coffee_can", i % 2 ? "tripod" : "medium_wrap",
                 "s" + std::to_string(i), "evaluation");
    ASSERT_EQ(held_out->status, 201) << held_out->body;
    EXPECT_EQ(json_of(held_out)["purpose"], "evaluation");
    EXPECT_EQ(json_of(held_out)["mirrored"], false);  // never trained on: no mirror computed
  }
  // No object was created, no revision moved: the answers evaluated are the answers as before.
  EXPECT_EQ(json_of(client.Get("/v1/objects")), before);
  EXPECT_EQ(client.Get("/v1/objects/coffee_can")->status, 404);
  EXPECT_EQ(json_of(client.Get("/v1/annotations?purpose=evaluation"))["count"], 6);
  EXPECT_EQ(json_of(client.Get("/v1/annotations?purpose=affordance"))["count"], 0);
  EXPECT_TRUE(
      test::is_error(client.Get("/v1/annotations?purpose=later"), 400, "invalid_input", "'later'"));
  EXPECT_TRUE(test::is_error(annotate(client, test::kRed, "widget", "tripod", "a", "someday"), 400,
                             "invalid_input", "purpose must be"));

  // Training reads none of them: with only held-out labels there is nothing to train on.
  client.Post("/v1/models/train", "{}", "application/json");
  const json status = wait_for_training(client);
  EXPECT_EQ(status["state"], "failed");
  EXPECT_NE(status["error"].get<std::string>().find("there are 0"), std::string::npos)
      << status.dump();
  EXPECT_TRUE(test::is_error(
      client.Put("/v1/models/prior",
                 R"({"from": "annotations", "filter": {"purposes": ["evaluation"]}})",
                 "application/json"),
      400, "invalid_input", "never trained on"));

  // Evaluation takes the held-out labels when there are any, and says so.
  annotate_colour_set(client, 3);
  const json report = json_of(client.Post("/v1/evaluate", "{}", "application/json"));
  EXPECT_EQ(report["samples"], 6);
  EXPECT_EQ(report["notes"], json({"evaluated on the annotations held out for evaluation"}));
  const json everything = json_of(client.Post(
      "/v1/evaluate", R"({"purposes": ["affordance", "evaluation"]})", "application/json"));
  EXPECT_EQ(everything["samples"], 12);
  EXPECT_NE(everything["notes"][0].get<std::string>().find("not held out"), std::string::npos);
}

TEST_F(LearningApiTest, ThePriorCanComeFromAnnotationsOrBeSetAndReset) {
  ApiServer server;
  auto client = server.client();
  for (int i = 0; i < 3; ++i) annotate(client, test::kRed, "widget", "medium_wrap", "a");
  annotate(client, test::kRed, "widget", "power_sphere", "a");
  const json counted =
      json_of(client.Put("/v1/models/prior", R"({"from": "annotations"})", "application/json"));
  // Laplace: (3 + 1, 1 + 1, 0 + 1, 0 + 1) / 8 over the network's four labels.
  EXPECT_DOUBLE_EQ(counted["prior"]["medium_wrap"].get<double>(), 4.0 / 8.0);
  EXPECT_DOUBLE_EQ(counted["prior"]["power_sphere"].get<double>(), 2.0 / 8.0);
  EXPECT_EQ(counted["source"], "annotations");

  // Recognition now divides by this prior.
  httplib::MultipartFormDataItems red = {
      {"image", test::encode(test::solid(24, 24, test::kRed), ".png"), "r.png", "image/png"},
      {"object", "widget", "", ""}};
  const json fused = json_of(client.Post("/v1/recognize", red));
  EXPECT_DOUBLE_EQ(fused["prior"]["medium_wrap"].get<double>(), 0.5);

  EXPECT_TRUE(test::is_error(
      client.Put("/v1/models/prior", R"({"prior": {"medium_wrap": 1}})", "application/json"), 400,
      "invalid_input", "power_sphere"));
  // A share that would round to zero (or near it) is refused, not silently replaced.
  json tiny = {{"prior", json::object()}};
  for (const auto& [label, share] : counted["prior"].items()) tiny["prior"][label] = 1.0;
  tiny["prior"]["power_sphere"] = 5e-324;
  EXPECT_TRUE(test::is_error(client.Put("/v1/models/prior", tiny.dump(), "application/json"), 400,
                             "invalid_input", "power_sphere's share of the total is below 1e-12"));
  EXPECT_EQ(json_of(client.Get("/v1/models/prior"))["source"], "annotations");
  const json reset = json_of(client.Delete("/v1/models/prior"));
  EXPECT_EQ(reset["source"], "model");
  EXPECT_DOUBLE_EQ(reset["prior"]["medium_wrap"].get<double>(), 0.25);
}

}  // namespace
}  // namespace grasp
