// Label Studio label configs read with an XML parser: what the predictions and webhooks use.
#include "label_config.h"

#include <gtest/gtest.h>

#include <string>

#include "error.h"

namespace grasp {
namespace {

using api::parse_label_config;

TEST(LabelConfigTest, TheReadmeConfigGivesItsNamesAndChoices) {
  const LabelConfig c = parse_label_config(
      R"(<View><Image name="image" value="$image"/><Header value="$object"/>)"
      R"(<Choices name="grasp" toName="image" choice="single" showInline="false">)"
      R"(<Choice value="Medium Wrap"/> <Choice value="Power Sphere"/></Choices></View>)");
  EXPECT_EQ(c.from_name, "grasp");
  EXPECT_EQ(c.to_name, "image");
  EXPECT_EQ(c.image_field, "image");
  EXPECT_EQ(c.choices, (std::vector<std::string>{"Medium Wrap", "Power Sphere"}));
}

TEST(LabelConfigTest, SingleQuotesTagCaseAndNestingAreXmlAsUsual) {
  const LabelConfig c = parse_label_config(
      "<view><View><image name='photo' value='$picture'/></View>"
      "<Style>.x{}</Style><choices name='g' toName='photo'><View>"
      "<choice value='Tripod'/></View><Choice value=\"Lateral &amp; Tripod\"/></choices></view>");
  EXPECT_EQ(c.from_name, "g");
  EXPECT_EQ(c.to_name, "photo");
  EXPECT_EQ(c.image_field, "picture");
  EXPECT_EQ(c.choices, (std::vector<std::string>{"Tripod", "Lateral & Tripod"}));
}

TEST(LabelConfigTest, TheChoicesThatNameAnImageWinAndTheirImageIsTheOne) {
  const LabelConfig c = parse_label_config(
      R"(<View><Image name="reference" value="$reference"/><Text name="t" value="$text"/>)"
      R"(<Choices name="quality" toName="t"><Choice value="good"/></Choices>)"
      R"(<Image name="photo" value="$picture"/>)"
      R"(<Choices name="grasp" toName="other,photo"><Choice value="Tripod"/></Choices></View>)");
  EXPECT_EQ(c.from_name, "grasp");
  EXPECT_EQ(c.to_name, "photo");
  EXPECT_EQ(c.image_field, "picture");
  EXPECT_EQ(c.choices, (std::vector<std::string>{"Tripod"}));
}

TEST(LabelConfigTest, WithoutChoicesOrImagesTheDefaultsStand) {
  const LabelConfig empty = parse_label_config("");
  EXPECT_EQ(empty.from_name, "grasp");
  EXPECT_EQ(empty.to_name, "image");
  EXPECT_EQ(empty.image_field, "image");
  EXPECT_TRUE(empty.choices.empty());
  const LabelConfig view = parse_label_config("<View></View>");
  EXPECT_EQ(view.image_field, "image");
  const LabelConfig image_only =
      parse_label_config(R"(<View><Image name="p" value="$pic"/></View>)");
  EXPECT_EQ(image_only.to_name, "p");
  EXPECT_EQ(image_only.image_field, "pic");
}

// Hostile clients, item 1: sizes and shapes std::regex could not survive.
TEST(LabelConfigTest, HugeTagsDeepNestingAndEntitiesAreHandledOrRefusedCleanly) {
  const std::string huge(1 << 20, 'a');
  const LabelConfig big = parse_label_config(R"(<View><Image name="i" value="$i" x=")" + huge +
                                             R"("/><Choices name="g" toName="i"/></View>)");
  EXPECT_EQ(big.image_field, "i");
  std::string deep;
  for (int i = 0; i < 100000; ++i) deep += "<View>";
  deep += R"(<Image name="i" value="$deep"/>)";
  for (int i = 0; i < 100000; ++i) deep += "</View>";
  EXPECT_EQ(parse_label_config(deep).image_field, "deep");
  // A DTD's entities are not expanded (no billion laughs).
  const LabelConfig dtd =
      parse_label_config(R"(<!DOCTYPE v [<!ENTITY a "aaaaaaaaaa"><!ENTITY b "&a;&a;&a;&a;&a;">]>)"
                         R"(<View><Choices name="g"><Choice value="&b;"/></Choices></View>)");
  ASSERT_EQ(dtd.choices.size(), 1u);
  EXPECT_LT(dtd.choices[0].size(), 10u);
  for (const char* broken : {"<View><Choices name=\"g\"", "<View></Choices>", "not xml <"}) {
    SCOPED_TRACE(broken);
    try {
      parse_label_config(broken);
      ADD_FAILURE() << "parsed";
    } catch (const Error& e) {
      EXPECT_EQ(e.code(), ErrorCode::kInvalidInput);
      EXPECT_NE(std::string(e.what()).find("label config"), std::string::npos);
    }
  }
}

}  // namespace
}  // namespace grasp
