// Task-conditioned affordances over HTTP (/v1/objects/{name}/tasks/{task}), recognition with a
// task or an instruction, and POST /v1/instructions/parse.
#include <gtest/gtest.h>

#include "api_server.h"
#include "test_images.h"

namespace grasp {
namespace {

using nlohmann::json;
using test::is_error;
using test::json_of;

std::string png(const cv::Scalar& colour) {
  return test::encode(test::solid(32, 32, colour), ".png");
}

class TasksApiTest : public ::testing::Test {
 protected:
  void SetUp() override {
    ASSERT_TRUE(server_.running());
    ObjectEdit mug;
    mug.name = "mug";
    mug.aliases = std::vector<std::string>{"cup"};
    mug.counts = NamedValues{{"medium_wrap", 3}, {"lateral_tripod", 1}};
    server_.affordances().put(mug, {});
  }

  httplib::Result put(const std::string& path, const json& body, httplib::Headers headers = {}) {
    return server_.client().Put(path.c_str(), headers, body.dump(), "application/json");
  }
  httplib::Result post(const std::string& path, const json& body) {
    return server_.client().Post(path.c_str(), body.dump(), "application/json");
  }

  test::ApiServer server_;
};

TEST_F(TasksApiTest, PutCreatesATaskThatGetReturnsAndTheObjectLists) {
  const auto created = put("/v1/objects/mug/tasks/hang", {{"counts", {{"prismatic_2_finger", 4}}}});
  ASSERT_TRUE(created);
  ASSERT_EQ(created->status, 201) << created->body;
  EXPECT_EQ(created->get_header_value("Location"), "/v1/objects/mug/tasks/hang");
  const json body = json_of(created);
  EXPECT_EQ(body["object"], "mug");
  EXPECT_EQ(body["task"], "hang");
  EXPECT_EQ(body["affordance"], (json{{"prismatic_2_finger", 1.0}}));
  EXPECT_EQ(body["observations"], 4.0);
  EXPECT_EQ(created->get_header_value("ETag"),
            "\"r" + std::to_string(body["revision"].get<int>()) + "\"");

  // Read back forgivingly, as object names are: another case, spacing, through an alias.
  const auto read = server_.client().Get("/v1/objects/cup/tasks/Hang");
  ASSERT_EQ(read->status, 200) << read->body;
  EXPECT_EQ(json_of(read)["task"], "hang");
  const json object = json_of(server_.client().Get("/v1/objects/mug"));
  EXPECT_EQ(object["tasks"], (json{"hang"}));
  ASSERT_EQ(object["task_affordances"].size(), 1u);
  EXPECT_EQ(object["task_affordances"][0]["counts"], (json{{"prismatic_2_finger", 4.0}}));
  // The object's own affordance is untouched.
  EXPECT_EQ(object["counts"], (json{{"medium_wrap", 3.0}, {"lateral_tripod", 1.0}}));
}

TEST_F(TasksApiTest, WritesFollowTheObjectsETagAndNamingRules) {
  const auto created = put("/v1/objects/mug/tasks/drink", {{"counts", {{"medium_wrap", 2}}}});
  ASSERT_EQ(created->status, 201);
  const std::string tag = created->get_header_value("ETag");
  const auto same = server_.client().Get("/v1/objects/mug/tasks/drink", {{"If-None-Match", tag}});
  EXPECT_EQ(same->status, 304);
  const auto updated = put("/v1/objects/mug/tasks/drink", {{"affordance", {{"lateral_tripod", 1}}}},
                           {{"If-Match", tag}});
  ASSERT_EQ(updated->status, 200) << updated->body;
  EXPECT_EQ(json_of(updated)["source"], "distribution");
  // The old tag no longer holds; nothing is written.
  EXPECT_TRUE(is_error(
      put("/v1/objects/mug/tasks/drink", {{"counts", {{"medium_wrap", 9}}}}, {{"If-Match", tag}}),
      412, "precondition_failed", "is at revision"));
  EXPECT_TRUE(is_error(put("/v1/objects/mug/tasks/drink", {{"counts", {{"medium_wrap", 9}}}},
                           {{"If-None-Match", "*"}}),
                       412, "precondition_failed", "already exists"));
  // A write names the object and the task exactly.
  EXPECT_TRUE(is_error(put("/v1/objects/mug/tasks/Drink", {{"counts", {{"medium_wrap", 1}}}}), 409,
                       "conflict", "another spelling of the task 'drink'"));
  EXPECT_TRUE(is_error(put("/v1/objects/cup/tasks/drink", {{"counts", {{"medium_wrap", 1}}}}), 409,
                       "conflict", "an alias of 'mug'"));
  EXPECT_TRUE(is_error(put("/v1/objects/teapot/tasks/drink", {{"counts", {{"medium_wrap", 1}}}}),
                       404, "not_found", "no object named 'teapot'"));
  const json after = json_of(server_.client().Get("/v1/objects/mug/tasks/drink"));
  EXPECT_EQ(after["distribution"], (json{{"lateral_tripod", 1.0}}));
  EXPECT_EQ(after["counts"], (json{{"medium_wrap", 2.0}}));
}

TEST_F(TasksApiTest, BadBodiesAreRefusedWithNothingWritten) {
  EXPECT_TRUE(is_error(put("/v1/objects/mug/tasks/pour", {{"counts", {{"no_such_grasp", 1}}}}), 400,
                       "invalid_input"));
  EXPECT_TRUE(is_error(put("/v1/objects/mug/tasks/pour", {{"counts", {{"medium_wrap", -1}}}}), 400,
                       "invalid_input", "negative"));
  EXPECT_TRUE(is_error(put("/v1/objects/mug/tasks/pour", {{"aliases", json::array()}}), 400,
                       "invalid_input", "unknown field \"aliases\""));
  EXPECT_TRUE(is_error(put("/v1/objects/mug/tasks/pour", json::object()), 400, "invalid_input",
                       "nothing to change"));
  EXPECT_TRUE(is_error(put("/v1/objects/mug/tasks/%20", {{"counts", {{"medium_wrap", 1}}}}), 400,
                       "invalid_input", "task is empty"));
  EXPECT_TRUE(is_error(server_.client().Get("/v1/objects/mug/tasks/pour"), 404, "not_found",
                       "'mug' has no task named 'pour' (it has none)"));
  EXPECT_EQ(json_of(server_.client().Get("/v1/objects/mug"))["tasks"], json::array());
}

TEST_F(TasksApiTest, ObservationsAddToATaskAndDeleteRemovesIt) {
  const auto first = post("/v1/objects/mug/tasks/hang/observations", {{"grasp", "distal_type"}});
  ASSERT_EQ(first->status, 201) << first->body;
  const auto second = post("/v1/objects/mug/tasks/hang/observations",
                           {{"observations", {{{"grasp", "distal_type"}, {"count", 2}}}}});
  ASSERT_EQ(second->status, 200) << second->body;
  EXPECT_EQ(json_of(second)["counts"], (json{{"distal_type", 3.0}}));
  const auto stale = server_.client().Delete("/v1/objects/mug/tasks/hang",
                                             {{"If-Match", first->get_header_value("ETag")}});
  EXPECT_TRUE(is_error(stale, 412, "precondition_failed"));
  const auto removed = server_.client().Delete("/v1/objects/mug/tasks/hang");
  ASSERT_EQ(removed->status, 204);
  EXPECT_TRUE(is_error(server_.client().Delete("/v1/objects/mug/tasks/hang"), 404, "not_found"));
  // Deleting the object deletes its tasks with it.
  ASSERT_EQ(put("/v1/objects/mug/tasks/hang", {{"counts", {{"distal_type", 1}}}})->status, 201);
  ASSERT_EQ(server_.client().Delete("/v1/objects/mug")->status, 204);
  EXPECT_TRUE(is_error(server_.client().Get("/v1/objects/mug/tasks/hang"), 404, "not_found"));
}

TEST_F(TasksApiTest, TheTaskCsvLayoutExportsAndImportsTasksAllOrNothing) {
  ASSERT_EQ(put("/v1/objects/mug/tasks/hang", {{"counts", {{"fixed_hook", 1}}}})->status, 201);
  const auto exported = server_.client().Get("/v1/affordances.csv?layout=tasks");
  ASSERT_EQ(exported->status, 200) << exported->body;
  EXPECT_EQ(exported->body,
            "object,mug,mug\ntask,,hang\nmedium_wrap,0.75,0\nfixed_hook,0,1\n"
            "lateral_tripod,0.25,0\n");
  // The reference layout is as before: no tasks.
  EXPECT_EQ(server_.client().Get("/v1/affordances.csv")->body,
            ",mug\nmedium_wrap,0.75\nlateral_tripod,0.25\n");
  EXPECT_TRUE(is_error(server_.client().Get("/v1/affordances.csv?layout=wide"), 400,
                       "invalid_input", "layout must be"));

  const auto imported =
      server_.client().Put("/v1/affordances.csv",
                           "object,Mug,mug,knife,knife\ntask,,Drink,,cut\ntripod,1,0,0,0\n"
                           "medium_wrap,0,1,1,0\nindex_finger_extension,0,0,0,1\n",
                           "text/csv");
  ASSERT_EQ(imported->status, 200) << imported->body;
  EXPECT_EQ(json_of(imported)["imported_objects"], 2);
  EXPECT_EQ(json_of(imported)["imported_tasks"], 2);
  const json mug = json_of(server_.client().Get("/v1/objects/mug"));
  EXPECT_EQ(mug["tasks"], (json{"Drink", "hang"}));
  EXPECT_EQ(json_of(server_.client().Get("/v1/objects/knife/tasks/cut"))["affordance"],
            (json{{"index_finger_extension", 1.0}}));

  // A task of an object the file and the database lack: nothing is imported.
  const std::int64_t before = json_of(server_.client().Get("/v1/objects"))["revision"];
  EXPECT_TRUE(
      is_error(server_.client().Put("/v1/affordances.csv",
                                    "object,mug,whisk\ntask,,stir\ntripod,1,1\n", "text/csv"),
               400, "invalid_input", "CSV line 1: column 3: no object named 'whisk'"));
  EXPECT_EQ(json_of(server_.client().Get("/v1/objects"))["revision"], before);
  // A stale ETag is 412 first, whatever the file holds.
  EXPECT_TRUE(
      is_error(server_.client().Put("/v1/affordances.csv",
                                    {{"If-Match", "\"r" + std::to_string(before - 1) + "\""}},
                                    "object,mug,whisk\ntask,,stir\ntripod,1,1\n", "text/csv"),
               412, "precondition_failed", "export it again"));
  EXPECT_EQ(json_of(server_.client().Get("/v1/objects/mug"))["affordance"],
            (json{{"tripod", 1.0}}));

  // Replacing deletes the tasks the file does not name.
  ASSERT_EQ(server_.client()
                .Put("/v1/affordances.csv?replace=true", "object,mug,mug\ntask,,hang\ntripod,1,1\n",
                     "text/csv")
                ->status,
            200);
  EXPECT_EQ(json_of(server_.client().Get("/v1/objects/mug"))["tasks"], (json{"hang"}));
  EXPECT_EQ(json_of(server_.client().Get("/v1/objects"))["count"], 1);
}

TEST_F(TasksApiTest, AnAnnotationWithATaskCountsTowardTheTaskUntilItIsDeleted) {
  GRASP_REQUIRE_MODEL(test::colour_model_dir());
  const auto added = post("/v1/annotations", {{"image", test::base64(png(test::kRed))},
                                              {"object", "cup"},
                                              {"task", "hang"},
                                              {"grasp", "fixed_hook"}});
  ASSERT_EQ(added->status, 201) << added->body;
  EXPECT_EQ(json_of(added)["task"], "hang");
  EXPECT_EQ(json_of(added)["object"], "mug");
  const json task = json_of(server_.client().Get("/v1/objects/mug/tasks/hang"));
  EXPECT_EQ(task["counts"], (json{{"fixed_hook", 1.0}}));
  // The object's own counts take the observation too: p(g|o) is over every task.
  EXPECT_EQ(json_of(server_.client().Get("/v1/objects/mug"))["counts"]["fixed_hook"], 1.0);
  // A second label for another spelling of the task counts toward the same task.
  ASSERT_EQ(post("/v1/annotations", {{"image", test::base64(png(test::kRed))},
                                     {"object", "mug"},
                                     {"task", "Hang"},
                                     {"grasp", "fixed_hook"}})
                ->status,
            201);
  EXPECT_EQ(json_of(server_.client().Get("/v1/objects/mug/tasks/hang"))["counts"],
            (json{{"fixed_hook", 2.0}}));
  const std::string id = std::to_string(json_of(added)["id"].get<int>());
  ASSERT_EQ(server_.client().Delete(("/v1/annotations/" + id).c_str())->status, 204);
  EXPECT_EQ(json_of(server_.client().Get("/v1/objects/mug/tasks/hang"))["counts"],
            (json{{"fixed_hook", 1.0}}));
  EXPECT_TRUE(is_error(post("/v1/annotations", {{"image", test::base64(png(test::kRed))},
                                                {"object", "mug"},
                                                {"task", "\u0001"},
                                                {"grasp", "fixed_hook"}}),
                       400, "invalid_input", "task has a control character"));
}

TEST_F(TasksApiTest, ARebuildRecountsTheTasksFromTheirLabelsInTheSameRevision) {
  GRASP_REQUIRE_MODEL(test::colour_model_dir());
  const auto label = [&](const std::string& task, const std::string& grasp,
                         const std::string& subject) {
    return post("/v1/annotations", {{"image", test::base64(png(test::kRed))},
                                    {"object", "mug"},
                                    {"task", task},
                                    {"grasp", grasp},
                                    {"subject", subject}})
        ->status;
  };
  ASSERT_EQ(label("hang", "fixed_hook", "alice"), 201);
  ASSERT_EQ(label("drink", "medium_wrap", "bob"), 201);
  ASSERT_EQ(label("drink", "lateral_tripod", "alice"), 201);
  // Set by hand since: the rebuild's labels replace it, as they replace the object's own.
  ASSERT_EQ(put("/v1/objects/mug/tasks/drink", {{"affordance", {{"power_sphere", 1}}}})->status,
            200);
  const auto rebuilt = post("/v1/objects/mug/rebuild", {{"exclude_subjects", {"alice"}}});
  ASSERT_EQ(rebuilt->status, 200) << rebuilt->body;
  const json object = json_of(rebuilt);
  EXPECT_EQ(object["tasks"], (json{"drink"})) << "only alice taught it to hang";
  const auto drink = server_.client().Get("/v1/objects/mug/tasks/drink");
  ASSERT_EQ(drink->status, 200);
  EXPECT_EQ(json_of(drink)["counts"], (json{{"medium_wrap", 1.0}}));
  EXPECT_EQ(json_of(drink)["source"], "counts");
  EXPECT_EQ(json_of(drink)["revision"], object["revision"]);
  EXPECT_EQ(drink->get_header_value("ETag"), rebuilt->get_header_value("ETag"));
  EXPECT_EQ(server_.client().Get("/v1/objects/mug/tasks/hang")->status, 404);
}

TEST_F(TasksApiTest, RecognitionUsesTheTasksAffordanceAndSaysWhich) {
  GRASP_REQUIRE_MODEL(test::colour_model_dir());
  ASSERT_EQ(put("/v1/objects/mug/tasks/hang", {{"counts", {{"prismatic_2_finger", 1}}}})->status,
            201);
  const auto with_task = server_.client().Post(
      "/v1/recognize",
      httplib::MultipartFormDataItems{{"image", png(test::kRed), "r.png", "image/png"},
                                      {"object", "mug", "", ""},
                                      {"task", "hang", "", ""}});
  ASSERT_EQ(with_task->status, 200) << with_task->body;
  const json body = json_of(with_task);
  EXPECT_EQ(body["task"], "hang");
  EXPECT_EQ(body["affordance_source"], (json{{"object", "mug"}, {"task", "hang"}}));
  EXPECT_EQ(body["affordance"]["prismatic_2_finger"], 1.0);
  EXPECT_EQ(body["grasp"], "prismatic_2_finger");

  // A task the object lacks falls back to p(g|o), and says so.
  const auto missing =
      post("/v1/recognize",
           {{"image", test::base64(png(test::kRed))}, {"object", "mug"}, {"task", "throw"}});
  ASSERT_EQ(missing->status, 200) << missing->body;
  const json fallback = json_of(missing);
  EXPECT_EQ(fallback["affordance_source"], (json{{"object", "mug"}, {"task", nullptr}}));
  EXPECT_EQ(fallback["affordance"]["medium_wrap"], 0.75);
  bool noted = false;
  for (const auto& note : fallback["notes"]) {
    noted |= note.get<std::string>().find("'mug' has no task 'throw' (its tasks: hang)") !=
             std::string::npos;
  }
  EXPECT_TRUE(noted) << fallback["notes"].dump();
}

TEST_F(TasksApiTest, RecognitionReadsTheObjectAndTaskFromAnInstruction) {
  GRASP_REQUIRE_MODEL(test::colour_model_dir());
  ASSERT_EQ(put("/v1/objects/mug/tasks/hang", {{"counts", {{"prismatic_2_finger", 1}}}})->status,
            201);
  const auto result = post("/v1/recognize", {{"image", test::base64(png(test::kRed))},
                                             {"instruction", "Pick up the cup and hang it up"}});
  ASSERT_EQ(result->status, 200) << result->body;
  const json body = json_of(result);
  EXPECT_EQ(body["object"]["name"], "mug");
  EXPECT_EQ(body["object"]["query"], "cup");
  EXPECT_EQ(body["task"], "hang");
  EXPECT_EQ(body["affordance_source"]["task"], "hang");
  EXPECT_EQ(body["instruction"]["object"]["phrase"], "cup");
  // The object field wins over the instruction's.
  const auto form = server_.client().Post(
      "/v1/recognize",
      httplib::MultipartFormDataItems{{"image", png(test::kRed), "r.png", "image/png"},
                                      {"instruction", "hand me the zorblax", "", ""},
                                      {"object", "mug", "", ""}});
  ASSERT_EQ(form->status, 200) << form->body;
  EXPECT_EQ(json_of(form)["object"]["name"], "mug");
  EXPECT_EQ(json_of(form)["task"], "hand_over");
  EXPECT_EQ(json_of(form)["affordance_source"]["task"], nullptr);
  EXPECT_TRUE(is_error(
      post("/v1/recognize", {{"image", test::base64(png(test::kRed))}, {"instruction", 7}}), 400,
      "invalid_input", "\"instruction\" has the wrong type"));
  EXPECT_TRUE(is_error(post("/v1/recognize", {{"image", test::base64(png(test::kRed))},
                                              {"instruction", std::string(1001, 'a')}}),
                       400, "invalid_input", "longer than 1000 bytes"));
}

TEST_F(TasksApiTest, ParseNamesTheObjectTheTaskAndTheEvidence) {
  const auto result = post("/v1/instructions/parse",
                           {{"instruction", "pour the water from the cup into the bowl"}});
  ASSERT_TRUE(result);
  ASSERT_EQ(result->status, 200) << result->body;
  const json body = json_of(result);
  EXPECT_EQ(body["object"]["name"], "mug");
  EXPECT_EQ(body["object"]["words"], "cup");
  EXPECT_EQ(body["object"]["method"], "alias");
  EXPECT_EQ(body["object"]["role"], "'from' of 'pour'");
  EXPECT_EQ(body["task"], "pour");
  EXPECT_EQ(body["task_words"], "pour");
  EXPECT_EQ(body["task_path"], json::array()) << "a rule verb named it, not the lexicon";
  EXPECT_FALSE(body["evidence"].empty());

  const json none =
      json_of(post("/v1/instructions/parse", {{"instruction", "pick up the zorblax"}}));
  EXPECT_EQ(none["object"], nullptr);
  EXPECT_EQ(none["task"], nullptr);

  EXPECT_TRUE(is_error(post("/v1/instructions/parse", json::object()), 400, "invalid_input",
                       "send {\"instruction\""));
  EXPECT_TRUE(is_error(post("/v1/instructions/parse", {{"instruction", " "}}), 400, "invalid_input",
                       "instruction is empty"));
  EXPECT_TRUE(is_error(post("/v1/instructions/parse", {{"instruction", "a"}, {"object", "b"}}), 400,
                       "invalid_input", "unknown field \"object\""));
  EXPECT_TRUE(is_error(post("/v1/instructions/parse", {{"instruction", "pick\x01up"}}), 400,
                       "invalid_input", "control character"));
}

}  // namespace
}  // namespace grasp
