// The check every API test's client runs (support/openapi_conformance.h) finds what it must: an
// undocumented status, path, media type or body fails, a documented one passes.
#include "openapi_conformance.h"

#include <gtest/gtest-spi.h>
#include <gtest/gtest.h>

#include "api_server.h"

namespace grasp {
namespace {

using test::Json;
using test::response_problems;

const Json& document() { return test::served_openapi_document(); }

std::string problems_of(const std::string& method, const std::string& path, int status,
                        const std::string& type, const std::string& body) {
  std::string out;
  for (const auto& p : response_problems(document(), method, path, status, type, body)) {
    out += p + "\n";
  }
  return out;
}

const char kError404[] = R"({"error":{"code":"not_found","message":"no object","status":404}})";

TEST(OpenApiConformanceTest, DocumentedAnswersPass) {
  EXPECT_EQ(
      problems_of("GET", "/v1/objects/mug?affordance=varied", 404, "application/json", kError404),
      "");
  EXPECT_EQ(problems_of("DELETE", "/v1/annotations/7", 204, "", ""), "");
  EXPECT_EQ(problems_of("GET", "/v2/health/ready", 400, "application/json", R"({"ready":false})"),
            "");
  EXPECT_EQ(problems_of("GET", "/ls/health", 503, "application/json; charset=utf-8",
                        R"({"status":"LOADING","model_class":"grasp-server"})"),
            "");
  EXPECT_EQ(problems_of("GET", "/app.js", 200, "text/javascript", "let x;"), "");
  EXPECT_EQ(problems_of("GET", "/nowhere", 404, "application/json", kError404), "");
  EXPECT_EQ(problems_of("GET", "/v2/nowhere", 404, "application/json", R"({"error":"no route"})"),
            "");
}

TEST(OpenApiConformanceTest, UndocumentedStatusesPathsAndMediaTypesFail) {
  EXPECT_NE(problems_of("GET", "/v1/grasp-types", 201, "application/json", "{}")
                .find("does not document this status"),
            std::string::npos);
  // "default" is no licence: DELETE /v1/annotations/{id} documents 204, not 200.
  EXPECT_NE(problems_of("DELETE", "/v1/annotations/7", 200, "application/json", "{}"), "");
  EXPECT_NE(problems_of("GET", "/v1/unknown", 200, "application/json", "{}")
                .find("no operation in the document"),
            std::string::npos);
  EXPECT_NE(problems_of("GET", "/v1/annotations/seven", 200, "application/json", "{}"), "");
  EXPECT_NE(problems_of("GET", "/v1/affordances.csv", 200, "application/json", "{}")
                .find("is not one the document names"),
            std::string::npos);
  EXPECT_NE(
      problems_of("DELETE", "/v1/objects/mug", 204, "application/json", "{}").find("says no body"),
      std::string::npos);
}

TEST(OpenApiConformanceTest, BodiesAreCheckedAgainstTheirSchemas) {
  // The other error shape on a /v1 path; the /v1 shape on a /v2 path.
  EXPECT_NE(problems_of("GET", "/v1/objects/mug", 404, "application/json", R"({"error":"x"})"), "");
  EXPECT_NE(problems_of("GET", "/v2/models/m", 404, "application/json", kError404), "");
  const std::string unknown_code =
      problems_of("GET", "/v1/objects/mug", 404, "application/json",
                  R"({"error":{"code":"unsupported_media","message":"m","status":404}})");
  EXPECT_NE(unknown_code.find("body.error.code: \"unsupported_media\" is not in the enum"),
            std::string::npos)
      << unknown_code;
  const std::string missing =
      problems_of("GET", "/v1/objects", 200, "application/json", R"({"count": 0, "objects": []})");
  EXPECT_NE(missing.find("lacks the required revision"), std::string::npos) << missing;
  const std::string typed =
      problems_of("GET", "/v2/health/ready", 200, "application/json", R"({"ready":"yes"})");
  EXPECT_NE(typed.find("body.ready: \"yes\" is not of type boolean"), std::string::npos) << typed;
  const std::string range = problems_of(
      "GET", "/v1/objects/mug", 200, "application/json",
      R"({"name":"mug","aliases":[],"affordance":{"tripod":1.5},"counts":{},"revision":1})");
  EXPECT_NE(range.find("body.affordance.tripod: 1.5 is over the maximum"), std::string::npos)
      << range;
  EXPECT_NE(problems_of("GET", "/v1/objects", 200, "application/json", "not json"), "");
}

// What README's edits send is what the request schemas allow: an affordance of weights the server
// normalizes (above 1 too), and null to clear it, on an object as on a task.
TEST(OpenApiConformanceTest, TheEditsReadmeSendsSatisfyTheirRequestSchemas) {
  for (const char* name : {"ObjectEdit", "TaskEdit"}) {
    SCOPED_TRACE(name);
    const Json schema = {{"$ref", std::string("#/components/schemas/") + name}};
    for (const char* body :
         {R"({"affordance": null})", R"({"affordance": {"lateral": 3, "tripod": 1}})",
          R"({"counts": {"tripod": 2}})"}) {
      EXPECT_TRUE(test::schema_problems(document(), schema, Json::parse(body)).empty()) << body;
    }
    EXPECT_FALSE(
        test::schema_problems(document(), schema, Json::parse(R"({"affordance": {"tripod": -1}})"))
            .empty());
  }
}

TEST(OpenApiConformanceTest, AKeywordTheValidatorCannotReadIsAProblemNotAPass) {
  const Json schema = {{"type", "string"}, {"pattern", "^a"}};
  const auto problems = test::schema_problems(document(), schema, "b");
  ASSERT_EQ(problems.size(), 1u);
  EXPECT_NE(problems[0].find("does not read keyword pattern"), std::string::npos);
}

TEST(OpenApiConformanceTest, EveryApiServerClientChecksWhatItReceives) {
  GRASP_REQUIRE_MODEL(test::colour_model_dir());
  test::ApiServer server;
  const long before = test::conformance_checks();
  auto client = server.client();
  ASSERT_TRUE(client.Get("/v1/grasp-types"));
  EXPECT_EQ(test::conformance_checks(), before + 1);

  // Against a document that lacks the answer, the same response fails the test.
  Json narrower = document();
  narrower["paths"]["/v1/grasp-types"]["get"]["responses"].erase("200");
  auto strict = server.client();
  test::check_responses_against_openapi(strict, narrower);
  EXPECT_NONFATAL_FAILURE(strict.Get("/v1/grasp-types"), "does not document this status");
}

}  // namespace
}  // namespace grasp
