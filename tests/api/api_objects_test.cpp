// The read endpoints and the affordance database over HTTP: objects CRUD with ETag / If-Match,
// observations, and the CSV import and export.
#include <gtest/gtest.h>

#include "api_server.h"
#include "seed_affordances.h"
#include "test_images.h"

namespace grasp {
namespace {

using nlohmann::json;
using test::is_error;
using test::json_of;

class ObjectsApiTest : public ::testing::Test {
 protected:
  ObjectsApiTest() : server_(setup()) {}

  static test::ApiServer::Setup setup() {
    test::ApiServer::Setup s;
    s.seed = true;
    return s;
  }

  httplib::Result put(const std::string& path, const json& body, httplib::Headers headers = {}) {
    return server_.client().Put(path.c_str(), headers, body.dump(), "application/json");
  }
  httplib::Result observe(const std::string& name, const json& body) {
    return server_.client().Post(("/v1/objects/" + name + "/observations").c_str(), body.dump(),
                                 "application/json");
  }
  std::int64_t revision() { return json_of(server_.client().Get("/v1/objects"))["revision"]; }

  test::ApiServer server_;
};

TEST_F(ObjectsApiTest, HealthIsOkOnceTheModelIsSet) {
  GRASP_REQUIRE_MODEL(test::colour_model_dir());
  const auto health = server_.client().Get("/health");
  ASSERT_TRUE(health);
  EXPECT_EQ(health->status, 200);
  EXPECT_EQ(json_of(health)["status"], "ok");
  EXPECT_EQ(json_of(health)["model"], "colour-test-model");
}

TEST_F(ObjectsApiTest, GraspTypesListsThe33WithAttributesAndAliases) {
  const auto result = server_.client().Get("/v1/grasp-types");
  ASSERT_TRUE(result);
  ASSERT_EQ(result->status, 200);
  const json body = json_of(result);
  EXPECT_EQ(body["count"], 33);
  ASSERT_EQ(body["grasp_types"].size(), 33u);
  const json& first = body["grasp_types"][0];
  EXPECT_EQ(first["id"], "large_diameter");
  EXPECT_EQ(first["name"], "Large Diameter");
  EXPECT_EQ(first["feix_number"], 1);
  EXPECT_EQ(first["power"], "power");
  EXPECT_EQ(first["opposition"], "palm");
  EXPECT_EQ(first["thumb"], "abducted");
  const json& pinch = body["grasp_types"][7];
  EXPECT_EQ(pinch["id"], "prismatic_2_finger");
  EXPECT_NE(std::find(pinch["aliases"].begin(), pinch["aliases"].end(), "Thumb-2 finger"),
            pinch["aliases"].end());
}

TEST_F(ObjectsApiTest, ModelsDescribesWhatIsLoaded) {
  GRASP_REQUIRE_MODEL(test::colour_model_dir());
  const json body = json_of(server_.client().Get("/v1/models"));
  EXPECT_EQ(body["active"], "colour-test-model");
  ASSERT_EQ(body["models"].size(), 1u);
  const json& model = body["models"][0];
  EXPECT_EQ(model["kind"], "image_cnn");
  EXPECT_EQ(model["labels"],
            (json{"medium_wrap", "power_sphere", "lateral_tripod", "prismatic_2_finger"}));
  EXPECT_EQ(model["prior"]["power_sphere"], 0.25);
  EXPECT_EQ(model["details"]["input"], "32x32 RGB");
  EXPECT_EQ(model["details"]["output"], "logits");
}

TEST_F(ObjectsApiTest, ListsTheSeededObjectsWithTheRevision) {
  const auto result = server_.client().Get("/v1/objects");
  ASSERT_TRUE(result);
  const json body = json_of(result);
  EXPECT_EQ(body["count"], seed_affordances().size());
  EXPECT_EQ(body["objects"].size(), seed_affordances().size());
  EXPECT_EQ(body["revision"], 1);
  EXPECT_EQ(result->get_header_value("ETag"), "\"r1\"");
  const json& first = body["objects"][0];
  for (const char* key : {"name", "aliases", "affordance", "source", "revision"}) {
    EXPECT_TRUE(first.contains(key)) << key;
  }
  EXPECT_FALSE(body.contains("limit"));

  // A page of the same list: count is still the whole table's.
  ASSERT_GE(body["objects"].size(), 3u);
  const json page = json_of(server_.client().Get("/v1/objects?limit=2&offset=1"));
  EXPECT_EQ(page["count"], body["count"]);
  EXPECT_EQ(page["limit"], 2);
  EXPECT_EQ(page["offset"], 1);
  ASSERT_EQ(page["objects"].size(), 2u);
  EXPECT_EQ(page["objects"][0], body["objects"][1]);
  EXPECT_EQ(page["objects"][1], body["objects"][2]);
  const json past = json_of(server_.client().Get("/v1/objects?offset=100000"));
  EXPECT_TRUE(past["objects"].empty());
  EXPECT_EQ(past["offset"], 100000);
  EXPECT_TRUE(is_error(server_.client().Get("/v1/objects?limit=0"), 400, "invalid_input", "limit"));
}

TEST_F(ObjectsApiTest, GetsAnObjectByNameOrAliasWithAnEtag) {
  auto client = server_.client();
  const auto result = client.Get("/v1/objects/Coffee%20Mug");
  ASSERT_TRUE(result);
  ASSERT_EQ(result->status, 200) << result->body;
  const json mug = json_of(result);
  EXPECT_EQ(mug["name"], "mug");
  EXPECT_EQ(mug["revision"], 1);
  EXPECT_EQ(result->get_header_value("ETag"), "\"r1\"");
  EXPECT_EQ(mug["source"], "counts");
  EXPECT_EQ(mug["counts"]["medium_wrap"], 4);
  EXPECT_EQ(mug["observations"], 10);
  EXPECT_DOUBLE_EQ(mug["affordance"]["medium_wrap"].get<double>(), 0.4);
  EXPECT_DOUBLE_EQ(mug["uniform"]["medium_wrap"].get<double>(), 0.2);
  EXPECT_EQ(mug["distribution"], nullptr);
  EXPECT_NE(std::find(mug["aliases"].begin(), mug["aliases"].end(), "cup"), mug["aliases"].end());
  const auto cached = client.Get("/v1/objects/mug", {{"If-None-Match", "\"r1\""}});
  ASSERT_TRUE(cached);
  EXPECT_EQ(cached->status, 304);
  EXPECT_TRUE(cached->body.empty());
}

TEST_F(ObjectsApiTest, PutCreatesThenReplacesWithEtagsAndIfMatch) {
  auto created = put("/v1/objects/Spray%20Gun",
                     {{"counts", {{"MediumWrap", 3}, {"tripod", 1}}}, {"aliases", {"sprayer"}}});
  ASSERT_TRUE(created);
  ASSERT_EQ(created->status, 201) << created->body;
  // httplib's client URL-decodes header values; the e2e test checks the raw header with curl.
  EXPECT_EQ(created->get_header_value("Location"), "/v1/objects/Spray Gun");
  const json gun = json_of(created);
  EXPECT_EQ(gun["name"], "Spray Gun");
  EXPECT_EQ(gun["counts"], (json{{"medium_wrap", 3}, {"tripod", 1}}));
  EXPECT_EQ(gun["aliases"], (json{"sprayer"}));
  const std::string etag = created->get_header_value("ETag");
  EXPECT_EQ(etag, "\"r" + std::to_string(gun["revision"].get<int>()) + "\"");

  // A write with the current ETag succeeds; the old one is then stale and changes nothing.
  const auto updated =
      put("/v1/objects/Spray%20Gun", {{"counts", {{"lateral", 2}}}}, {{"If-Match", etag}});
  ASSERT_EQ(updated->status, 200) << updated->body;
  EXPECT_EQ(json_of(updated)["counts"], (json{{"lateral", 2}}));
  EXPECT_NE(updated->get_header_value("ETag"), etag);
  const std::int64_t before = revision();
  EXPECT_TRUE(
      is_error(put("/v1/objects/Spray%20Gun", {{"counts", {{"tripod", 9}}}}, {{"If-Match", etag}}),
               412, "precondition_failed", "reload it"));
  EXPECT_EQ(revision(), before);
  EXPECT_EQ(json_of(server_.client().Get("/v1/objects/spray%20gun"))["counts"],
            (json{{"lateral", 2}}));
  // The current revision as a weak tag does not match (If-Match compares strongly); * does.
  EXPECT_TRUE(is_error(put("/v1/objects/Spray%20Gun", {{"aliases", json::array()}},
                           {{"If-Match", "W/" + updated->get_header_value("ETag")}}),
                       412, "precondition_failed", "compares ETags strongly"));
  EXPECT_EQ(revision(), before);
  EXPECT_EQ(
      put("/v1/objects/Spray%20Gun", {{"counts", {{"tripod", 1}}}}, {{"If-Match", "*"}})->status,
      200);
  EXPECT_TRUE(
      is_error(put("/v1/objects/teapot", {{"counts", {{"tripod", 1}}}}, {{"If-Match", "*"}}), 412,
               "precondition_failed"));
  EXPECT_EQ(
      put("/v1/objects/teapot", {{"counts", {{"tripod", 1}}}}, {{"If-None-Match", "*"}})->status,
      201);
}

// curl -d sends its body as application/x-www-form-urlencoded: a JSON body over 8 KiB sent so is
// read as any JSON body, not refused as a form too large (the HTTP library's limit for forms).
TEST_F(ObjectsApiTest, AJsonBodySentWithCurlsDefaultFormTypeIsReadWhateverItsSize) {
  const std::string body = json{{"counts", {{"tripod", 1}}}}.dump() + std::string(9000, ' ');
  auto client = server_.client();
  for (const char* type :
       {"application/x-www-form-urlencoded", "APPLICATION/x-www-form-urlencoded; charset=utf-8"}) {
    SCOPED_TRACE(type);
    const auto answer = client.Put("/v1/objects/pen", body, type);
    ASSERT_TRUE(answer);
    EXPECT_EQ(answer->status, 200) << answer->body;
    EXPECT_EQ(json_of(answer)["counts"], (json{{"tripod", 1}}));
  }
}

TEST_F(ObjectsApiTest, PutSetsAndClearsAnExplicitAffordanceAndRenames) {
  const auto set = put("/v1/objects/mug", {{"affordance", {{"tripod", 0.25}, {"lateral", 0.75}}}});
  ASSERT_EQ(set->status, 200) << set->body;
  EXPECT_EQ(json_of(set)["source"], "distribution");
  EXPECT_EQ(json_of(set)["affordance"], (json{{"tripod", 0.25}, {"lateral", 0.75}}));
  const auto cleared = put("/v1/objects/mug", {{"affordance", nullptr}});
  EXPECT_EQ(json_of(cleared)["source"], "counts");
  const auto renamed = put("/v1/objects/mug", {{"name", "Beaker"}});
  ASSERT_EQ(renamed->status, 200) << renamed->body;
  EXPECT_EQ(json_of(renamed)["name"], "Beaker");
  EXPECT_EQ(server_.client().Get("/v1/objects/mug")->status, 404);
  EXPECT_EQ(server_.client().Get("/v1/objects/cup")->status, 200) << "aliases move with it";
}

TEST_F(ObjectsApiTest, ClearingTheOnlyAffordanceOfAnObjectIsAConflictAndChangesNothing) {
  ASSERT_EQ(put("/v1/objects/quince", {{"affordance", {{"power_sphere", 1.0}}}})->status, 201);
  const auto cleared = put("/v1/objects/quince", {{"affordance", nullptr}});
  ASSERT_EQ(cleared->status, 409) << cleared->body;
  EXPECT_NE(json_of(cleared)["error"]["message"].get<std::string>().find("no affordance"),
            std::string::npos)
      << cleared->body;
  const auto quince = server_.client().Get("/v1/objects/quince");
  EXPECT_EQ(json_of(quince)["affordance"], (json{{"power_sphere", 1.0}}));
  const auto with_counts =
      put("/v1/objects/quince", {{"affordance", nullptr}, {"counts", {{"tripod", 2}}}});
  ASSERT_EQ(with_counts->status, 200) << with_counts->body;
  EXPECT_EQ(json_of(with_counts)["source"], "counts");
}

TEST_F(ObjectsApiTest, DeleteRemovesTheObjectAndHonoursIfMatch) {
  auto client = server_.client();
  const std::string etag = client.Get("/v1/objects/pen")->get_header_value("ETag");
  put("/v1/objects/pen", {{"counts", {{"tripod", 1}}}});
  EXPECT_TRUE(
      is_error(client.Delete("/v1/objects/pen", {{"If-Match", etag}}), 412, "precondition_failed"));
  const std::string fresh = client.Get("/v1/objects/pen")->get_header_value("ETag");
  const auto removed = client.Delete("/v1/objects/pen", {{"If-Match", fresh}});
  ASSERT_TRUE(removed);
  EXPECT_EQ(removed->status, 204);
  EXPECT_TRUE(is_error(client.Get("/v1/objects/pen"), 404, "not_found", "pen"));
  EXPECT_TRUE(is_error(client.Get("/v1/objects/ballpoint%20pen"), 404, "not_found"));
  EXPECT_TRUE(is_error(client.Delete("/v1/objects/pen"), 404, "not_found"));
}

// Reads match forgivingly; a write must name the object exactly, or it could hit another one
// (DELETE /v1/objects/cup used to delete the mug).
TEST_F(ObjectsApiTest, AWriteToAnAliasOrAnotherSpellingIsAConflictAndChangesNothing) {
  auto client = server_.client();
  const std::string before = client.Get("/v1/objects")->body;
  const json counts = {{"counts", {{"tripod", 1}}}};

  EXPECT_TRUE(is_error(client.Delete("/v1/objects/cup"), 409, "conflict",
                       "'cup' is an alias of 'mug'; write to /v1/objects/mug"));
  EXPECT_TRUE(is_error(put("/v1/objects/cup", counts), 409, "conflict", "alias of 'mug'"));
  EXPECT_TRUE(is_error(put("/v1/objects/cup", counts, {{"If-None-Match", "*"}}), 409, "conflict",
                       "alias of 'mug'"));
  EXPECT_TRUE(
      is_error(put("/v1/objects/cup", {{"name", "teacup"}}), 409, "conflict", "alias of 'mug'"));
  EXPECT_TRUE(is_error(put("/v1/objects/MUG", counts), 409, "conflict",
                       "'MUG' is another spelling of 'mug'; write to /v1/objects/mug"));
  EXPECT_TRUE(is_error(client.Delete("/v1/objects/Mug"), 409, "conflict", "spelling of 'mug'"));
  EXPECT_TRUE(
      is_error(observe("Coffee%20Mug", {{"grasp", "tripod"}}), 409, "conflict", "alias of 'mug'"));
  EXPECT_TRUE(is_error(client.Post("/v1/objects/cup/rebuild", "{}", "application/json"), 409,
                       "conflict", "alias of 'mug'"));
  EXPECT_EQ(client.Get("/v1/objects")->body, before) << "nothing changed, not even the revision";

  // By its own name the write goes through, and a name nothing matches is a new object.
  EXPECT_EQ(put("/v1/objects/mug", counts)->status, 200);
  EXPECT_EQ(put("/v1/objects/saucer", counts)->status, 201);
  EXPECT_EQ(json_of(client.Get("/v1/objects/cup"))["name"], "mug") << "reads stay forgiving";
}

TEST_F(ObjectsApiTest, ACsvColumnNamingAnAliasIsAConflictAndImportsNothing) {
  auto client = server_.client();
  const std::string before = client.Get("/v1/objects")->body;
  EXPECT_TRUE(is_error(client.Put("/v1/affordances.csv", ",Pen,Cup\ntripod,1,1\n", "text/csv"), 409,
                       "conflict",
                       "'Cup' matches 'cup', an alias of 'mug'; name the column 'mug'"));
  EXPECT_EQ(client.Get("/v1/objects")->body, before);
}

// name_key once dropped every non-ASCII byte: PUT /v1/objects/ber overwrote "über", and
// "🍎apple" edited, then deleted, the apple.
TEST_F(ObjectsApiTest, ANonAsciiLetterOrAnEmojiMakesADifferentName) {
  auto client = server_.client();
  const json counts = {{"counts", {{"tripod", 1}}}};
  ASSERT_EQ(put("/v1/objects/%C3%BCber", {{"counts", {{"lateral", 2}}}})->status, 201);
  const auto ber = put("/v1/objects/ber", counts);
  ASSERT_TRUE(ber);
  EXPECT_EQ(ber->status, 201) << ber->body;
  EXPECT_EQ(json_of(client.Get("/v1/objects/%C3%9Cber"))["name"], "über") << "case still folds";
  EXPECT_EQ(json_of(client.Get("/v1/objects/%C3%BCber"))["counts"], (json{{"lateral", 2}}));

  const std::string apple = client.Get("/v1/objects/apple")->body;
  const auto emoji = put("/v1/objects/%F0%9F%8D%8Eapple", counts);
  ASSERT_TRUE(emoji);
  EXPECT_EQ(emoji->status, 201) << emoji->body;
  EXPECT_EQ(json_of(emoji)["name"], "🍎apple");
  EXPECT_EQ(client.Delete("/v1/objects/%F0%9F%8D%8Eapple")->status, 204);
  EXPECT_EQ(client.Get("/v1/objects/apple")->body, apple);
  // Bytes that are not UTF-8 would list as U+FFFD, one such name like another: refused.
  const std::size_t before = json_of(client.Get("/v1/objects"))["objects"].size();
  ASSERT_GT(before, 0u);
  for (const char* path : {"/v1/objects/%FF%FE%FD", "/v1/objects/mu%ED%A0%80g"}) {
    const auto refused = put(path, counts);
    ASSERT_TRUE(refused);
    EXPECT_EQ(refused->status, 400) << path;
    EXPECT_NE(refused->body.find("not UTF-8"), std::string::npos) << refused->body;
  }
  EXPECT_EQ(json_of(client.Get("/v1/objects"))["objects"].size(), before);
}

// A name's key drops control characters, so "mu\0g" would read the mug that no write could name
// so: reads refuse them as writes do, the object's, a task's, and an annotation filter's.
TEST_F(ObjectsApiTest, ReadsRefuseNamesWithControlCharacters) {
  auto client = server_.client();
  ASSERT_EQ(client.Get("/v1/objects/mug")->status, 200);
  for (const char* path : {"/v1/objects/mu%00g", "/v1/objects/mug%09",
                           "/v1/objects/mu%7Fg/tasks/drink", "/v1/objects/mug/tasks/dr%0Aink",
                           "/v1/annotations?object=mu%00g", "/v1/annotations?subject=al%01ice"}) {
    EXPECT_TRUE(is_error(client.Get(path), 400, "invalid_input", "has a control character"))
        << path;
  }
  const auto observed =
      client.Post("/v1/objects/mu%00g/observations", R"({"grasp": "tripod"})", "application/json");
  ASSERT_TRUE(observed);
  EXPECT_EQ(observed->status, 400) << "a write refused them before, and still does";
}

TEST_F(ObjectsApiTest, ObservationsCreateAndAccumulate) {
  const auto first = observe("whisk", {{"grasp", "Medium Wrap"}, {"count", 3}});
  ASSERT_TRUE(first);
  ASSERT_EQ(first->status, 201) << first->body;
  const auto second = observe("whisk", {{"grasp", "medium_wrap"}});  // count defaults to 1
  ASSERT_EQ(second->status, 200) << second->body;
  const auto list = observe(
      "whisk",
      {{"observations", {{{"grasp", "tripod"}, {"count", 2}}, {{"grasp", "Thumb-2 finger"}}}}});
  ASSERT_EQ(list->status, 200) << list->body;
  EXPECT_EQ(json_of(list)["counts"],
            (json{{"medium_wrap", 4}, {"prismatic_2_finger", 1}, {"tripod", 2}}));
  EXPECT_EQ(json_of(list)["observations"], 7);
  EXPECT_DOUBLE_EQ(json_of(list)["affordance"]["medium_wrap"].get<double>(), 4.0 / 7);
}

TEST_F(ObjectsApiTest, CsvExportsInTheReferenceLayout) {
  auto client = server_.client();
  const auto result = client.Get("/v1/affordances.csv");
  ASSERT_TRUE(result);
  ASSERT_EQ(result->status, 200);
  EXPECT_EQ(result->get_header_value("Content-Type"), "text/csv");
  EXPECT_EQ(result->get_header_value("ETag"), "\"r1\"");
  EXPECT_EQ(result->body, server_.affordances().export_csv(AffordanceKind::kVaried));
  EXPECT_EQ(result->body.substr(0, 6), ",apple");
  const auto uniform = client.Get("/v1/affordances.csv?affordance=uniform");
  EXPECT_EQ(uniform->body, server_.affordances().export_csv(AffordanceKind::kUniform));
  EXPECT_NE(uniform->body, result->body);
}

TEST_F(ObjectsApiTest, CsvImportMergesOrReplaces) {
  auto client = server_.client();
  const std::int64_t before = revision();
  const auto merged =
      client.Put("/v1/affordances.csv",
                 "\xEF\xBB\xBF,Mug,Whisk\r\nMediumWrap,0.5,1\r\nTripod,0.5,0\r\n", "text/csv");
  ASSERT_TRUE(merged);
  ASSERT_EQ(merged->status, 200) << merged->body;
  EXPECT_EQ(json_of(merged), (json{{"imported_objects", 2},
                                   {"imported_tasks", 0},
                                   {"grasp_types", 2},
                                   {"replaced", false},
                                   {"revision", before + 1}}));
  EXPECT_EQ(revision(), before + 1);
  EXPECT_EQ(json_of(client.Get("/v1/objects/mug"))["affordance"],
            (json{{"medium_wrap", 0.5}, {"tripod", 0.5}}));
  EXPECT_EQ(json_of(client.Get("/v1/objects"))["count"], seed_affordances().size() + 1);

  const auto replaced =
      client.Put("/v1/affordances.csv?replace=true", ",Whisk\ntripod,1\n", "text/csv");
  ASSERT_EQ(replaced->status, 200) << replaced->body;
  EXPECT_EQ(json_of(replaced)["replaced"], true);
  EXPECT_EQ(json_of(client.Get("/v1/objects"))["count"], 1);
  EXPECT_EQ(client.Get("/v1/affordances.csv")->body, ",Whisk\ntripod,1\n");
}

// An export imported again, even replacing everything, must leave the database as it was: the
// objects and tasks of counts still counts (labels go on moving them), and tasks kept when the
// file's layout says nothing of them.
TEST_F(ObjectsApiTest, AnExportImportedAgainChangesNothing) {
  auto client = server_.client();
  ASSERT_EQ(observe("whisk", {{"observations",
                               {{{"grasp", "tripod"}, {"count", 2}}, {{"grasp", "lateral"}}}}})
                ->status,
            201);
  const auto task = client.Put("/v1/objects/whisk/tasks/stir",
                               json{{"counts", {{"tripod", 3}}}}.dump(), "application/json");
  ASSERT_EQ(task->status, 201) << task->body;
  const json before = json_of(client.Get("/v1/objects/whisk"));
  ASSERT_EQ(before["source"], "counts");
  for (const char* layout : {"reference", "tasks"}) {
    const std::string csv =
        client.Get((std::string("/v1/affordances.csv?layout=") + layout).c_str())->body;
    const auto imported = client.Put("/v1/affordances.csv?replace=true", csv, "text/csv");
    ASSERT_EQ(imported->status, 200) << imported->body;
    const json after = json_of(client.Get("/v1/objects/whisk"));
    EXPECT_EQ(after["source"], "counts") << layout;
    EXPECT_EQ(after["counts"], before["counts"]) << layout;
    const auto stir = client.Get("/v1/objects/whisk/tasks/stir");
    ASSERT_EQ(stir->status, 200) << layout << ": " << stir->body;
    EXPECT_EQ(json_of(stir)["source"], "counts") << layout;
    EXPECT_EQ(client.Get((std::string("/v1/affordances.csv?layout=") + layout).c_str())->body, csv);
  }
  // Still counts: one more observation moves the affordance.
  ASSERT_EQ(observe("whisk", {{"grasp", "lateral"}})->status, 200);
  EXPECT_DOUBLE_EQ(json_of(client.Get("/v1/objects/whisk"))["affordance"]["lateral"].get<double>(),
                   0.5);
}

// A replacing import from a stale export would delete what was made since: If-Match guards it.
TEST_F(ObjectsApiTest, CsvImportHonoursIfMatchOnTheTable) {
  auto client = server_.client();
  const auto exported = client.Get("/v1/affordances.csv");
  const std::string tag = exported->get_header_value("ETag");
  ASSERT_FALSE(tag.empty());
  ASSERT_EQ(put("/v1/objects/widget", {{"counts", {{"tripod", 1}}}})->status, 201);
  const auto stale = client.Put("/v1/affordances.csv?replace=true", {{"If-Match", tag}},
                                exported->body, "text/csv");
  EXPECT_TRUE(is_error(stale, 412, "precondition_failed", "the affordance table is at revision"));
  EXPECT_EQ(client.Get("/v1/objects/widget")->status, 200) << "the stale import deleted it";
  EXPECT_TRUE(is_error(
      client.Put("/v1/affordances.csv", {{"If-Match", "\"garbage"}}, exported->body, "text/csv"),
      400, "invalid_input", "If-Match"));
  const std::string now = client.Get("/v1/affordances.csv")->get_header_value("ETag");
  const auto fresh =
      client.Put("/v1/affordances.csv", {{"If-Match", now}}, ",widget\ntripod,1\n", "text/csv");
  EXPECT_EQ(fresh->status, 200) << fresh->body;
}

TEST_F(ObjectsApiTest, EditsChangeWhatRecognizeAnswers) {
  GRASP_REQUIRE_MODEL(test::colour_model_dir());
  const std::string red = test::encode(test::solid(32, 32, test::kRed), ".png");
  put("/v1/objects/widget", {{"affordance", {{"lateral_tripod", 1}}}});
  const auto result = server_.client().Post("/v1/recognize?object=widget", red, "image/png");
  ASSERT_EQ(result->status, 200) << result->body;
  EXPECT_EQ(json_of(result)["grasp"], "lateral_tripod");
  EXPECT_EQ(json_of(result)["fused"]["lateral_tripod"], 1.0);
}

}  // namespace
}  // namespace grasp
