// The HTTP layer's pure parts: base64, ETags and preconditions, the error body and status map,
// and decoding of request JSON.
#include <gtest/gtest.h>

#include "base64.h"
#include "expect_error.h"
#include "http_errors.h"
#include "http_util.h"
#include "json_codec.h"

namespace grasp::api {
namespace {

using nlohmann::json;

TEST(DecodeBase64, DecodesStandardUrlSafeAndDataUrls) {
  EXPECT_EQ(decode_base64("aGVsbG8="), "hello");
  EXPECT_EQ(decode_base64("aGVsbG8"), "hello");
  EXPECT_EQ(decode_base64("aGVs\nbG8h"), "hello!");
  EXPECT_EQ(decode_base64("-_8="), std::string("\xFB\xFF", 2));
  EXPECT_EQ(decode_base64("+/8="), std::string("\xFB\xFF", 2));
  EXPECT_EQ(decode_base64("data:image/png;base64,aGk="), "hi");
  EXPECT_EQ(decode_base64(""), "");
}

TEST(DecodeBase64, RefusesOtherCharactersAndBadLengths) {
  EXPECT_GRASP_ERROR(decode_base64("aGVs*G8="), ErrorCode::kInvalidInput, "not valid base64");
  EXPECT_GRASP_ERROR(decode_base64("aG=Vs"), ErrorCode::kInvalidInput, "not valid base64");
  EXPECT_GRASP_ERROR(decode_base64("a"), ErrorCode::kInvalidInput, "bad length");
  EXPECT_GRASP_ERROR(decode_base64("aGk==="), ErrorCode::kInvalidInput, "bad length");
  EXPECT_GRASP_ERROR(decode_base64("data:image/png,aGk="), ErrorCode::kInvalidInput, "data: URL");
}

TEST(HttpErrors, OneStatusPerCodeAndOneShape) {
  EXPECT_EQ(http_status(ErrorCode::kInvalidInput), 400);
  EXPECT_EQ(http_status(ErrorCode::kUnauthorized), 401);
  EXPECT_EQ(http_status(ErrorCode::kNotFound), 404);
  EXPECT_EQ(http_status(ErrorCode::kMethodNotAllowed), 405);
  EXPECT_EQ(http_status(ErrorCode::kConflict), 409);
  EXPECT_EQ(http_status(ErrorCode::kPreconditionFailed), 412);
  EXPECT_EQ(http_status(ErrorCode::kTooLarge), 413);
  EXPECT_EQ(http_status(ErrorCode::kUnsupportedMedia), 415);
  EXPECT_EQ(http_status(ErrorCode::kUnavailable), 503);
  EXPECT_EQ(http_status(ErrorCode::kInternal), 500);
  for (int status : {400, 401, 404, 405, 409, 412, 413, 415, 500, 503}) {
    EXPECT_EQ(http_status(code_for_status(status)), status);
  }
  EXPECT_EQ(code_for_status(418), ErrorCode::kInvalidInput);
  EXPECT_EQ(code_for_status(502), ErrorCode::kInternal);
  EXPECT_EQ(json::parse(error_body(ErrorCode::kConflict, "taken")),
            (json{{"error", {{"code", "conflict"}, {"message", "taken"}, {"status", 409}}}}));
}

TEST(HttpErrors, InvalidUtf8InAMessageIsReplacedNotFatal) {
  const json body = json::parse(error_body(ErrorCode::kInvalidInput, "bad name '\xFF\xFE'"));
  EXPECT_EQ(body["error"]["status"], 400);
}

httplib::Request with_header(const std::string& name, const std::string& value) {
  httplib::Request request;
  request.headers.emplace(name, value);
  return request;
}

TEST(PreconditionOf, ReadsTheEtagsWeIssue) {
  EXPECT_EQ(etag(12), "\"r12\"");
  EXPECT_EQ(precondition_of(httplib::Request{}).kind, Precondition::Kind::kNone);
  const Precondition strong = precondition_of(with_header("If-Match", "\"r12\""));
  EXPECT_EQ(strong.kind, Precondition::Kind::kRevision);
  EXPECT_EQ(strong.revision, 12);
  // If-Match compares strongly (RFC 9110): a weak tag of ours never matches.
  EXPECT_GRASP_ERROR(precondition_of(with_header("If-Match", "W/\"r7\"")),
                     ErrorCode::kPreconditionFailed, "send the ETag as the server sent it, \"r7\"");
  EXPECT_EQ(precondition_of(with_header("If-Match", "*")).kind, Precondition::Kind::kExists);
  EXPECT_EQ(precondition_of(with_header("If-None-Match", "*")).kind, Precondition::Kind::kAbsent);
  for (const char* bad : {"\"12\"", "r", "\"r\"", "\"r-1\"", "\"r1x\"", "abc", "", "W/\"x\"",
                          "\"r+2\"", "\"r 2\"", "\"r02\"", "\"r99999999999999999999\""}) {
    EXPECT_GRASP_ERROR(precondition_of(with_header("If-Match", bad)), ErrorCode::kInvalidInput,
                       "If-Match");
  }
}

// A read's If-None-Match compares weakly and may list several tags (RFC 9110 13.1.2).
TEST(NoneMatch, TakesAListStarAndWeakTags) {
  EXPECT_FALSE(none_match(httplib::Request{}, 7));
  EXPECT_TRUE(none_match(with_header("If-None-Match", "\"r7\""), 7));
  EXPECT_TRUE(none_match(with_header("If-None-Match", "W/\"r7\""), 7));
  EXPECT_TRUE(none_match(with_header("If-None-Match", "\"r5\", W/\"r7\""), 7));
  EXPECT_TRUE(none_match(with_header("If-None-Match", "*"), 7));
  EXPECT_FALSE(none_match(with_header("If-None-Match", "\"r6\""), 7));
  EXPECT_FALSE(none_match(with_header("If-None-Match", "\"r77\", r7"), 7));
  // A list on two lines reads as one.
  httplib::Request two = with_header("If-None-Match", "\"r5\"");
  two.headers.emplace("If-None-Match", "W/\"r7\"");
  EXPECT_TRUE(none_match(two, 7));
  EXPECT_FALSE(none_match(two, 6));
  // A write's precondition is one tag: on two lines it is refused, not half read.
  httplib::Request twice = with_header("If-Match", "\"r5\"");
  twice.headers.emplace("If-Match", "\"r7\"");
  EXPECT_GRASP_ERROR(precondition_of(twice), ErrorCode::kInvalidInput, "one ETag");
}

TEST(EncodePathSegment, EscapesAllButUnreserved) {
  EXPECT_EQ(encode_path_segment("Spray bottle/2"), "Spray%20bottle%2F2");
  EXPECT_EQ(encode_path_segment("a-b_c.d~e"), "a-b_c.d~e");
}

TEST(ParseJsonObject, RefusesEmptyInvalidAndNonObjects) {
  EXPECT_EQ(parse_json_object(R"({"a": 1})")["a"], 1);
  EXPECT_GRASP_ERROR(parse_json_object(""), ErrorCode::kInvalidInput, "empty");
  EXPECT_GRASP_ERROR(parse_json_object("{"), ErrorCode::kInvalidInput, "not valid JSON");
  // The reason, without the library's own error ids.
  for (const char* body : {"{", "{\"smoothing\": 1e999}", "[1,]"}) {
    try {
      parse_json_object(body);
      ADD_FAILURE() << body;
    } catch (const Error& e) {
      EXPECT_EQ(std::string(e.what()).find("json.exception"), std::string::npos) << e.what();
      EXPECT_NE(std::string(e.what()).find(body[1] == '"' ? "1e999" : "line 1, column"),
                std::string::npos)
          << e.what();
    }
  }
  EXPECT_GRASP_ERROR(parse_json_object("[]"), ErrorCode::kInvalidInput, "JSON object");
  EXPECT_GRASP_ERROR(parse_json_object(R"({"n": 1e999})"), ErrorCode::kInvalidInput, "JSON");
}

// The body's own object is the first of the 32 levels.
TEST(ParseJsonObject, TakesThirtyTwoLevelsOfNestingAndNoMore) {
  const auto nested = [](std::size_t levels) {
    return "{\"z\":" + std::string(levels - 1, '[') + std::string(levels - 1, ']') + "}";
  };
  EXPECT_NO_THROW(parse_json_object(nested(kMaxJsonDepth)));
  EXPECT_GRASP_ERROR(parse_json_object(nested(kMaxJsonDepth + 1)), ErrorCode::kInvalidInput,
                     "the JSON nests deeper than 32 levels");
}

// The library would keep the last of two equal keys; which one a client meant cannot be told.
TEST(ParseJsonObject, RefusesAKeyGivenTwiceInOneObject) {
  EXPECT_GRASP_ERROR(parse_json_object(R"({"object": "mug", "object": "cup"})"),
                     ErrorCode::kInvalidInput,
                     "the body gives \"object\" twice in one object; give each key once");
  EXPECT_GRASP_ERROR(parse_json_object(R"({"a": [{"k": 1, "k": 2}]})"), ErrorCode::kInvalidInput,
                     "\"k\" twice");
  // The same key in different objects, or in an object nested in it, is no repeat.
  const auto value = parse_json_object(R"({"k": {"k": 1}, "list": [{"k": 2}, {"k": 3}]})");
  EXPECT_EQ(value["list"][1]["k"], 3);
  EXPECT_GRASP_ERROR(parse_json_limited(R"([{"from": 0, "from": 1}])", "objects"),
                     ErrorCode::kInvalidInput, "objects gives \"from\" twice");
}

TEST(DecodeObjectEdit, ReadsEveryFieldAndRefusesUnknownOnes) {
  const ObjectEdit edit = decode_object_edit(
      "mug", json::parse(R"({"name": "Beaker", "aliases": ["cup"], "counts": {"tripod": 2},
                              "affordance": null})"));
  EXPECT_EQ(edit.name, "mug");
  EXPECT_EQ(edit.rename_to, "Beaker");
  EXPECT_EQ(edit.aliases, std::vector<std::string>{"cup"});
  ASSERT_TRUE(edit.counts);
  EXPECT_EQ(edit.counts->at(0), (std::pair<std::string, double>{"tripod", 2.0}));
  ASSERT_TRUE(edit.distribution);
  EXPECT_FALSE(*edit.distribution) << "null clears the explicit affordance";
  EXPECT_GRASP_ERROR(decode_object_edit("mug", json::parse(R"({"colour": "red"})")),
                     ErrorCode::kInvalidInput, "unknown field \"colour\"");
}

TEST(DecodeObservations, ReadsOneOrAList) {
  const auto one = decode_observations(json::parse(R"({"grasp": "tripod", "count": 3})"));
  ASSERT_EQ(one.size(), 1u);
  EXPECT_EQ(one[0].grasp, "tripod");
  EXPECT_EQ(one[0].count, 3.0);
  EXPECT_EQ(decode_observations(json::parse(R"({"grasp": "tripod"})"))[0].count, 1.0);
  const auto list = decode_observations(
      json::parse(R"({"observations": [{"grasp": "a"}, {"grasp": "b", "count": 2}]})"));
  ASSERT_EQ(list.size(), 2u);
  EXPECT_EQ(list[1].count, 2.0);
}

}  // namespace
}  // namespace grasp::api
