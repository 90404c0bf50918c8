// The pure parts of fetching Label Studio task images: URLs, the allowed hosts, the token's form.
#include "label_studio_fetcher.h"

#include <gtest/gtest.h>

#include <string>

#include "base64.h"

namespace grasp {
namespace {

using api::host_allowed;
using api::jwt_expiry;
using api::parse_http_url;
using api::resolve_task_url;

TEST(LabelStudioFetcherTest, HttpUrlsSplitWithoutARegex) {
  const auto url = parse_http_url("HTTP://Label.Example:8081/data/upload/1/a.png?x=1#frag");
  ASSERT_TRUE(url);
  EXPECT_FALSE(url->https);
  EXPECT_EQ(url->host, "label.example");
  EXPECT_EQ(url->port, 8081);
  EXPECT_EQ(url->target, "/data/upload/1/a.png?x=1");
  EXPECT_EQ(url->origin(), "http://label.example:8081");
  const auto secure = parse_http_url("https://s3.example.com?sig=abc");
  ASSERT_TRUE(secure);
  EXPECT_EQ(secure->port, 443);
  EXPECT_EQ(secure->target, "/?sig=abc");
  for (const char* bad :
       {"ftp://x/a", "file:///etc/passwd", "http://", "http://u:p@host/", "http://host:0/",
        "http://host:99999/", "http://ho st/", "http://host:8a/", "javascript:alert(1)"}) {
    SCOPED_TRACE(bad);
    EXPECT_FALSE(parse_http_url(bad));
  }
  // A long URL is just long.
  EXPECT_TRUE(parse_http_url("http://h/" + std::string(1 << 20, 'a')));
}

TEST(LabelStudioFetcherTest, TaskUrlsResolveAsTheSdkResolvesThem) {
  const std::string ls = "http://ls:8080/";
  EXPECT_EQ(resolve_task_url("/data/upload/1/a.png", ls, 3), "http://ls:8080/data/upload/1/a.png");
  EXPECT_EQ(resolve_task_url("upload/1/a.png", ls, 3), "http://ls:8080/data/upload/1/a.png");
  EXPECT_EQ(resolve_task_url("/upload/1/a.png", ls, 3), "http://ls:8080/data/upload/1/a.png");
  EXPECT_EQ(resolve_task_url("/data/local-files/?d=a/b.png", ls, 3),
            "http://ls:8080/data/local-files/?d=a/b.png");
  EXPECT_EQ(resolve_task_url("https://cdn/x.png", ls, 3), "https://cdn/x.png");
  // label-studio's presign view decodes fileuri with base64.urlsafe_b64decode; '=' is escaped so
  // no query parser mistakes it for a separator.
  const std::string encoded = api::encode_base64url("s3://bucket/key with space.png");
  std::string escaped;
  for (char c : encoded) escaped += c == '=' ? std::string("%3D") : std::string(1, c);
  EXPECT_EQ(resolve_task_url("s3://bucket/key with space.png", ls, 42),
            "http://ls:8080/tasks/42/presign/?fileuri=" + escaped);
  EXPECT_EQ(resolve_task_url("gs://b/k.png", "http://ls/sub", 7)
                .rfind("http://ls/sub/tasks/7/presign/?fileuri=", 0),
            0u);
  EXPECT_EQ(resolve_task_url("azure-blob://c/k.png", ls, 7).rfind("http://ls:8080/tasks/7/", 0),
            0u);
  EXPECT_THROW(resolve_task_url("s3://b/k.png", ls, std::nullopt), std::runtime_error);
  EXPECT_THROW(resolve_task_url("/data/upload/1/a.png", "", 3), std::runtime_error);
  EXPECT_THROW(resolve_task_url("ftp://x/a.png", ls, 3), std::runtime_error);
}

TEST(LabelStudioFetcherTest, Base64UrlMatchesPythonsUrlsafeEncoding) {
  EXPECT_EQ(api::encode_base64url(""), "");
  EXPECT_EQ(api::encode_base64url("f"), "Zg==");
  EXPECT_EQ(api::encode_base64url("fo"), "Zm8=");
  EXPECT_EQ(api::encode_base64url("foo"), "Zm9v");
  EXPECT_EQ(api::encode_base64url("\xfb\xff"), "-_8=");
  EXPECT_EQ(api::decode_base64(api::encode_base64url("s3://bucket/a?b")), "s3://bucket/a?b");
}

TEST(LabelStudioFetcherTest, AnImageHostWithoutAPortAllowsOnlyTheDefaultOne) {
  const std::vector<std::string> hosts = {"images.example", "minio.local:9000"};
  EXPECT_TRUE(host_allowed(*parse_http_url("http://images.example/a"), hosts));
  EXPECT_TRUE(host_allowed(*parse_http_url("https://IMAGES.example/a"), hosts));
  EXPECT_FALSE(host_allowed(*parse_http_url("http://images.example:8080/a"), hosts));
  EXPECT_TRUE(host_allowed(*parse_http_url("http://minio.local:9000/a"), hosts));
  EXPECT_FALSE(host_allowed(*parse_http_url("http://minio.local/a"), hosts));
  EXPECT_FALSE(host_allowed(*parse_http_url("http://images.example.evil/a"), hosts));
  EXPECT_FALSE(host_allowed(*parse_http_url("http://127.0.0.1/a"), hosts));
}

std::string part(const std::string& json) {
  std::string out = api::encode_base64url(json);
  while (!out.empty() && out.back() == '=') out.pop_back();
  return out;
}

TEST(LabelStudioFetcherTest, OnlyAWellFormedJwtHasAnExpiry) {
  const std::string header = part(R"({"alg":"HS256","typ":"JWT"})");
  EXPECT_EQ(jwt_expiry(header + "." + part(R"({"exp":1900000000,"token_type":"refresh"})") + ".s"),
            1900000000);
  EXPECT_FALSE(jwt_expiry(header + "." + part(R"({"token_type":"refresh"})") + ".s"));  // no exp
  EXPECT_FALSE(jwt_expiry("0123456789abcdef0123456789abcdef01234567"));  // a legacy token
  EXPECT_FALSE(jwt_expiry("a.b.c"));
  EXPECT_FALSE(jwt_expiry(header + "." + part("[1]") + ".s"));
  EXPECT_FALSE(jwt_expiry(header + "." + part(R"({"exp":1})") + ".s.t"));
  EXPECT_FALSE(jwt_expiry(header + "." + part(R"({"exp":1})") + ".s=="));
}

}  // namespace
}  // namespace grasp
