// The Label Studio flags and their GRASP_* variables.
#include <gtest/gtest.h>

#include <map>
#include <string>

#include "config.h"
#include "error.h"

namespace grasp {
namespace {

Config parse(const std::vector<std::string>& args, std::map<std::string, std::string> env = {}) {
  return parse_config(args, [env](const char* name) -> const char* {
    auto it = env.find(name);
    return it == env.end() ? nullptr : it->second.c_str();
  });
}

TEST(LabelStudioConfigTest, FlagsBeatTheirVariablesWhichBeatTheDefaults) {
  const Config defaults = parse({});
  EXPECT_EQ(defaults.label_studio_object_field, "object");
  EXPECT_TRUE(defaults.label_studio_url.empty());
  EXPECT_TRUE(defaults.label_studio_basic_auth.empty());

  const Config c =
      parse({"--label-studio-url", "http://ls:8081", "--label-studio-object-field=item"},
            {{"GRASP_LABEL_STUDIO_URL", "http://other"},
             {"GRASP_LABEL_STUDIO_TOKEN", "abc"},
             {"GRASP_LABEL_STUDIO_BASIC_AUTH", "ls:pw"}});
  EXPECT_EQ(c.label_studio_url, "http://ls:8081");
  EXPECT_EQ(c.label_studio_token, "abc");
  EXPECT_EQ(c.label_studio_object_field, "item");
  EXPECT_EQ(c.label_studio_basic_auth, "ls:pw");
}

TEST(LabelStudioConfigTest, BasicAuthMustBeUserColonPassword) {
  EXPECT_THROW(parse({"--label-studio-basic-auth", "nocolon"}), Error);
  EXPECT_THROW(parse({}, {{"GRASP_LABEL_STUDIO_BASIC_AUTH", "nocolon"}}), Error);
  EXPECT_THROW(parse({"--label-studio-object-field="}), Error);
}

// Hostile clients, item 2: which hosts task images may come from besides Label Studio itself.
TEST(LabelStudioConfigTest, ImageHostsRepeatTakeCommaListsAndComeFromTheEnvironment) {
  EXPECT_TRUE(parse({}).label_studio_image_hosts.empty());
  const Config c = parse({"--label-studio-image-host", "images.example.com",
                          "--label-studio-image-host=minio.local:9000,cdn.example.com:8443"});
  EXPECT_EQ(
      c.label_studio_image_hosts,
      (std::vector<std::string>{"images.example.com", "minio.local:9000", "cdn.example.com:8443"}));
  const Config from_env = parse({}, {{"GRASP_LABEL_STUDIO_IMAGE_HOST", "a.example,b.example:81"}});
  EXPECT_EQ(from_env.label_studio_image_hosts,
            (std::vector<std::string>{"a.example", "b.example:81"}));
  // The command line's list replaces its variable's, as --cors-origin's does: an allow-list
  // given as a flag narrows, never widens.
  EXPECT_EQ(parse({"--label-studio-image-host", "c.example"},
                  {{"GRASP_LABEL_STUDIO_IMAGE_HOST", "a.example"}})
                .label_studio_image_hosts,
            (std::vector<std::string>{"c.example"}));
  EXPECT_NE(usage().find("--label-studio-image-host"), std::string::npos);
}

TEST(LabelStudioConfigTest, AnImageHostIsAHostAndMaybeAPortNothingElse) {
  for (const char* bad : {"http://images.example.com", "images.example.com/path", ":80",
                          "images.example.com:0", "images.example.com:70000", "a b", "user@host"}) {
    SCOPED_TRACE(bad);
    EXPECT_THROW(parse({"--label-studio-image-host", bad}), Error);
  }
  EXPECT_THROW(parse({}, {{"GRASP_LABEL_STUDIO_IMAGE_HOST", "http://x"}}), Error);
}

}  // namespace
}  // namespace grasp
