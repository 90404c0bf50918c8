// The pure pieces of access control: key comparison, bearer parsing, request ids, CORS origins.
#include "access_control.h"

#include <gtest/gtest.h>

#include <set>

#include "error.h"

namespace grasp::api {
namespace {

TEST(SameSecret, AcceptsOnlyTheExactKey) {
  EXPECT_TRUE(same_secret("s3cret", "s3cret"));
  EXPECT_FALSE(same_secret("s3cre", "s3cret"));    // a prefix
  EXPECT_FALSE(same_secret("s3cretx", "s3cret"));  // longer
  EXPECT_FALSE(same_secret("S3cret", "s3cret"));   // one byte differs, first
  EXPECT_FALSE(same_secret("s3creT", "s3cret"));   // one byte differs, last
  EXPECT_FALSE(same_secret("", "s3cret"));
  EXPECT_FALSE(same_secret(std::string("s3cret\0", 7), "s3cret"));
  // An unset key matches nothing, not even an empty one (and does not divide by zero).
  EXPECT_FALSE(same_secret("", ""));
  EXPECT_FALSE(same_secret("x", ""));
  // A key that repeats the expected one (the loop wraps modulo its length) still differs.
  EXPECT_FALSE(same_secret("abab", "ab"));
}

TEST(SameSecret, ReadsEveryByteOfTheGivenKey) {
  // Constant time in the content: a difference at any position is found, so the loop cannot
  // stop early at the first mismatch or match.
  const std::string key(64, 'k');
  for (std::size_t i = 0; i < key.size(); ++i) {
    std::string given = key;
    given[i] = 'x';
    EXPECT_FALSE(same_secret(given, key)) << "difference at " << i;
  }
}

TEST(BearerKey, ParsesOnlyTheBearerSchemeInAnyCase) {
  EXPECT_EQ(bearer_key("Bearer abc"), "abc");
  EXPECT_EQ(bearer_key("Bearer "), "");
  EXPECT_FALSE(bearer_key("Basic abc"));
  EXPECT_FALSE(bearer_key("abc"));
  EXPECT_FALSE(bearer_key("Bearer"));
  EXPECT_FALSE(bearer_key("Bearerabc"));
  EXPECT_EQ(bearer_key("bearer abc"), "abc");  // a scheme's case does not matter (RFC 9110 11.1)
  EXPECT_EQ(bearer_key("BEARER Abc"), "Abc");  // the key's does
  EXPECT_EQ(basic_credentials("basic dTpw"), "u:p");
  EXPECT_FALSE(bearer_key(""));
}

TEST(RequestId, SaneIdsOnly) {
  EXPECT_TRUE(is_sane_request_id("abc-123_x.y:z"));
  EXPECT_TRUE(is_sane_request_id(std::string(128, 'a')));
  EXPECT_FALSE(is_sane_request_id(std::string(129, 'a')));
  EXPECT_FALSE(is_sane_request_id(""));
  EXPECT_FALSE(is_sane_request_id("a b"));
  EXPECT_FALSE(is_sane_request_id("a\r\nSet-Cookie: x=1"));
  EXPECT_FALSE(is_sane_request_id("<script>"));
}

TEST(RequestId, FreshIdsAreSaneAndDistinct) {
  std::set<std::string> ids;
  for (int i = 0; i < 1000; ++i) {
    const std::string id = new_request_id();
    EXPECT_TRUE(is_sane_request_id(id)) << id;
    EXPECT_EQ(id.size(), 16u);
    ids.insert(id);
  }
  EXPECT_EQ(ids.size(), 1000u);
}

TEST(CorsOrigins, RepeatedAndCommaListsCombine) {
  const auto origins =
      parse_cors_origins({"https://a.example", " http://localhost:3000 , https://b.example", ""});
  EXPECT_EQ(origins, (std::vector<std::string>{"https://a.example", "http://localhost:3000",
                                               "https://b.example"}));
  EXPECT_TRUE(origin_allowed(origins, "http://localhost:3000"));
  EXPECT_FALSE(origin_allowed(origins, "http://localhost:3001"));
  EXPECT_FALSE(origin_allowed(origins, "https://a.example.evil.org"));
  EXPECT_FALSE(origin_allowed(origins, ""));
  EXPECT_FALSE(origin_allowed({}, "https://a.example"));
  EXPECT_TRUE(origin_allowed({"*"}, "https://any.example"));
}

TEST(CorsOrigins, RefusesWhatIsNotAnOrigin) {
  for (const char* bad : {"a.example", "https://a.example/path", "://x", "https://"}) {
    EXPECT_THROW(parse_cors_origins({bad}), Error) << bad;
  }
}

}  // namespace
}  // namespace grasp::api
