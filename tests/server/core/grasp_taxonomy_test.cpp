#include "grasp_taxonomy.h"

#include <gtest/gtest.h>

#include <algorithm>
#include <fstream>
#include <map>
#include <nlohmann/json.hpp>
#include <set>
#include <string>
#include <vector>

#include "error.h"
#include "expect_error.h"
#include "name_key.h"

namespace grasp {
namespace {

// tools/grasp_types.json is the training scripts' copy of the taxonomy; it must be this one.
TEST(GraspTaxonomy, TheTrainingScriptsFileListsTheSameIdsAndAliases) {
  std::ifstream file(GRASP_TYPES_JSON);
  ASSERT_TRUE(file) << GRASP_TYPES_JSON;
  const nlohmann::json listed = nlohmann::json::parse(file);
  std::vector<std::string> ids;
  std::map<std::string, std::string> aliases;
  for (const auto& type : grasp_taxonomy()) {
    ids.emplace_back(type.id);
    for (std::string_view alias : grasp_aliases(type)) aliases[std::string(alias)] = type.id;
  }
  EXPECT_EQ(listed.at("grasp_types").get<std::vector<std::string>>(), ids);
  EXPECT_EQ((listed.at("aliases").get<std::map<std::string, std::string>>()), aliases);
}

TEST(GraspTaxonomy, HasThe33FeixTypesInOrderWithUniqueIds) {
  const auto& types = grasp_taxonomy();
  ASSERT_EQ(types.size(), 33u);
  std::set<std::string_view> ids;
  std::set<std::string> keys;
  for (std::size_t i = 0; i < types.size(); ++i) {
    EXPECT_EQ(types[i].feix_number, static_cast<int>(i + 1));
    EXPECT_TRUE(ids.insert(types[i].id).second) << "id repeats: " << types[i].id;
    // Distinct folded names too, or two types would shadow each other in lookups.
    EXPECT_TRUE(keys.insert(name_key(types[i].id)).second) << types[i].id;
  }
}

TEST(GraspTaxonomy, IdsAreSnakeCase) {
  for (const auto& type : grasp_taxonomy()) {
    for (char c : type.id) {
      EXPECT_TRUE((c >= 'a' && c <= 'z') || (c >= '0' && c <= '9') || c == '_') << type.id;
    }
    EXPECT_NE(type.id.front(), '_');
    EXPECT_NE(type.id.back(), '_');
  }
}

TEST(GraspTaxonomy, CarriesThePublishedAttributes) {
  const auto& types = grasp_taxonomy();
  const auto check = [&](std::string_view id, PowerLevel power, Opposition opposition,
                         ThumbPosition thumb) {
    const GraspType* type = find_grasp_type(id);
    ASSERT_NE(type, nullptr) << id;
    EXPECT_EQ(type->power, power) << id;
    EXPECT_EQ(type->opposition, opposition) << id;
    EXPECT_EQ(type->thumb, thumb) << id;
  };
  check("large_diameter", PowerLevel::kPower, Opposition::kPalm, ThumbPosition::kAbducted);
  check("adducted_thumb", PowerLevel::kPower, Opposition::kPalm, ThumbPosition::kAdducted);
  check("prismatic_2_finger", PowerLevel::kPrecision, Opposition::kPad, ThumbPosition::kAbducted);
  check("lateral", PowerLevel::kIntermediate, Opposition::kSide, ThumbPosition::kAdducted);
  check("writing_tripod", PowerLevel::kPrecision, Opposition::kSide, ThumbPosition::kAbducted);
  check("parallel_extension", PowerLevel::kPrecision, Opposition::kPad, ThumbPosition::kAdducted);
  check("sphere_4_finger", PowerLevel::kPower, Opposition::kPad, ThumbPosition::kAbducted);
  int power = 0, intermediate = 0, precision = 0;
  for (const auto& type : types) {
    power += type.power == PowerLevel::kPower;
    intermediate += type.power == PowerLevel::kIntermediate;
    precision += type.power == PowerLevel::kPrecision;
  }
  EXPECT_EQ(power, 15);
  EXPECT_EQ(intermediate, 6);
  EXPECT_EQ(precision, 12);
  EXPECT_STREQ(to_string(PowerLevel::kIntermediate), "intermediate");
  EXPECT_STREQ(to_string(Opposition::kSide), "side");
  EXPECT_STREQ(to_string(ThumbPosition::kAdducted), "adducted");
}

TEST(CheckName, RefusesNamesThatAreNotUtf8AndNamesTheByte) {
  EXPECT_NO_THROW(check_name("über 🍎apple", "object"));
  EXPECT_GRASP_ERROR(check_name("\xff\xfe\xfd", "object"), ErrorCode::kInvalidInput,
                     "object is not UTF-8 (byte 1 of 3)");
  EXPECT_GRASP_ERROR(check_name("mu\xed\xa0\x80g", "alias"), ErrorCode::kInvalidInput,
                     "alias is not UTF-8 (byte 3");  // a surrogate
  EXPECT_GRASP_ERROR(check_name("caf\xe9", "subject"), ErrorCode::kInvalidInput,
                     "byte 4");  // Latin-1
  EXPECT_GRASP_ERROR(check_name(std::string(101, 'a'), "object"), ErrorCode::kInvalidInput,
                     "longer than 100 bytes");
}

TEST(CheckName, RefusesControlCharactersWhichNameKeyWouldDrop) {
  EXPECT_GRASP_ERROR(check_name(std::string("mu\0g", 4), "object"), ErrorCode::kInvalidInput,
                     "object has a control character");
  EXPECT_GRASP_ERROR(check_name("mug\t", "task"), ErrorCode::kInvalidInput,
                     "task has a control character");
  EXPECT_GRASP_ERROR(check_name("mu\x7fg", "subject"), ErrorCode::kInvalidInput,
                     "control character");
  EXPECT_NO_THROW(check_name("coffee mug", "object"));
  EXPECT_NO_THROW(check_name("", "task"));  // no task given
  // C1 controls and the line separators too, and the bidirectional overrides and isolates.
  EXPECT_GRASP_ERROR(check_name("mu\xc2\x85g", "object"), ErrorCode::kInvalidInput,
                     "control character");
  EXPECT_GRASP_ERROR(check_name("mu\xe2\x80\xa8g", "object"), ErrorCode::kInvalidInput,
                     "control character");
  EXPECT_GRASP_ERROR(check_name("\xe2\x80\xae"
                                "gnp.exe",
                                "object"),
                     ErrorCode::kInvalidInput, "bidirectional control character");
  EXPECT_GRASP_ERROR(check_name("a\xe2\x81\xa6"
                                "b",
                                "object"),
                     ErrorCode::kInvalidInput, "bidirectional");
  EXPECT_NO_THROW(check_name("\xd7\xa1\xd7\xa4\xd7\x9c", "object"));  // Hebrew letters are fine
}

TEST(NameKey, FoldsCaseAndDropsSeparators) {
  EXPECT_EQ(name_key("Prismatic_2-finger"), "prismatic2finger");
  EXPECT_EQ(name_key("  Medium Wrap "), "mediumwrap");
  EXPECT_EQ(name_key("-_ "), "");
}

// Non-ASCII letters are letters: dropping them let "ber" overwrite "über" and "🍎apple" edit
// "apple".
TEST(NameKey, KeepsNonAsciiLettersAndSymbolsAndFoldsTheirCase) {
  EXPECT_NE(name_key("über"), name_key("ber"));
  EXPECT_EQ(name_key("Über"), name_key("über"));
  EXPECT_EQ(name_key("ÜBER"), "über");
  EXPECT_NE(name_key("🍎apple"), name_key("apple"));
  EXPECT_EQ(name_key("🍎 Apple"), "🍎apple");
  EXPECT_EQ(name_key("Ёлка"), name_key("ёлка"));
  EXPECT_EQ(name_key("ΟΔΟΣ"), name_key("οδος")) << "final sigma folds with sigma";
  EXPECT_EQ(name_key("Straße"), name_key("STRAẞE"));
  EXPECT_NE(name_key("咖啡杯"), name_key("杯"));
  EXPECT_EQ(name_key("ｍｕｇ"), name_key("ＭＵＧ")) << "fullwidth letters fold among themselves";
  EXPECT_NE(name_key("ｍｕｇ"), name_key("mug"));
}

TEST(NameKey, DropsUnicodeSpacesAndPunctuationButKeepsOtherSymbols) {
  for (const char* spelling :
       {"coffee\u00a0mug", "coffee\u2014mug", "«coffee mug»", "coffee\u3000mug", "coffee\u200bmug",
        "¡coffee mug!", "coffee\u2010mug", "\ufeffcoffee mug"}) {
    EXPECT_EQ(name_key(spelling), "coffeemug") << spelling;
  }
  EXPECT_EQ(name_key("C++"), "c++") << "a symbol is not punctuation";
  EXPECT_EQ(name_key("5€"), "5€");
  EXPECT_EQ(name_key("¿—…»"), "");
}

TEST(NameKey, KeepsInvalidUtf8BytesAsTheyAre) {
  EXPECT_EQ(name_key("\xffMug"), "\xffmug");
  EXPECT_EQ(name_key("Mug\xc3"), "mug\xc3") << "a truncated sequence";
  EXPECT_EQ(name_key("\xc0\xaf"
                     "A"),
            "\xc0\xaf"
            "a")
      << "an overlong '/' is not a '/'";
  EXPECT_EQ(name_key("\xed\xa0\x80"), "\xed\xa0\x80") << "an encoded surrogate";
  EXPECT_EQ(name_key("\xe2\x80"
                     "A"),
            "\xe2\x80"
            "a")
      << "a sequence cut short by ASCII";
}

// Keys are stored; a key that folds a non-ASCII letter onto an ASCII one could make two stored
// objects collide when the keys are recomputed, so those letters keep their own key.
TEST(NameKey, NoNonAsciiLetterFoldsOntoAnAsciiOne) {
  EXPECT_EQ(name_key("\u212a"), "\u212a");  // KELVIN SIGN, whose lowercase is 'k'
  EXPECT_EQ(name_key("\u0130"), "\u0130");  // İ, whose lowercase is 'i'
  EXPECT_EQ(name_key("\u0131"), "\u0131");  // ı, whose uppercase is 'I'
  EXPECT_EQ(name_key("\u017f"), "\u017f");  // ſ, whose uppercase is 'S'
}

TEST(FindGraspType, MatchesForgivingly) {
  for (const char* name : {"medium_wrap", "Medium Wrap", "MEDIUM-WRAP", "medium wrap",
                           " mediumWrap ", "Medium_Wrap", "medium__wrap"}) {
    const GraspType* type = find_grasp_type(name);
    ASSERT_NE(type, nullptr) << name;
    EXPECT_EQ(type->id, "medium_wrap") << name;
  }
}

TEST(FindGraspType, ResolvesEveryIdAndDisplayName) {
  for (const auto& type : grasp_taxonomy()) {
    EXPECT_EQ(find_grasp_type(type.id), &type);
    EXPECT_EQ(find_grasp_type(type.display_name), &type);
  }
}

TEST(FindGraspType, ResolvesTheReferenceImplementationsNames) {
  const std::pair<const char*, const char*> names[] = {
      {"AdductedThumb", "adducted_thumb"},
      {"ExtensionType", "extension_type"},
      {"LargeDiameter", "large_diameter"},
      {"MediumWrap", "medium_wrap"},
      {"PowerDisk", "power_disk"},
      {"PowerSphere", "power_sphere"},
      {"PrecisionSphere", "precision_sphere"},
      {"Prismatic_2-finger", "prismatic_2_finger"},
      {"Prismatic_3-finger", "prismatic_3_finger"},
      {"Prismatic_4-finger", "prismatic_4_finger"},
      {"Sphere_4-finger", "sphere_4_finger"},
      {"Tripod", "tripod"},
  };
  for (const auto& [name, id] : names) {
    const GraspType* type = find_grasp_type(name);
    ASSERT_NE(type, nullptr) << name;
    EXPECT_EQ(type->id, id) << name;
  }
}

TEST(FindGraspType, ResolvesThePapersThumbTwoFinger) {
  const GraspType* type = find_grasp_type("Thumb-2 finger");
  ASSERT_NE(type, nullptr);
  EXPECT_EQ(type->id, "prismatic_2_finger");
  EXPECT_EQ(find_grasp_type("thumb 2 finger"), type);
  const auto aliases = grasp_aliases(*type);
  EXPECT_NE(std::find(aliases.begin(), aliases.end(), "Thumb-2 finger"), aliases.end());
}

TEST(FindGraspType, UnknownNamesAreNull) {
  EXPECT_EQ(find_grasp_type(""), nullptr);
  EXPECT_EQ(find_grasp_type("---"), nullptr);
  EXPECT_EQ(find_grasp_type("medium"), nullptr);
  EXPECT_EQ(find_grasp_type("mediumwrapx"), nullptr);
}

TEST(ResolveGraspType, AnUnknownNameIsNamedAndAnOverLongOneIsNotEchoed) {
  EXPECT_GRASP_ERROR(resolve_grasp_type("spock grip"), ErrorCode::kInvalidInput, "'spock grip'");
  try {
    resolve_grasp_type(std::string(1 << 20, 'x'));
    FAIL() << "a megabyte resolved to a grasp type";
  } catch (const Error& e) {
    EXPECT_EQ(std::string(e.what()), "grasp type is longer than 100 bytes (1048576)");
  }
}

TEST(ResolveGraspType, UnknownIsInvalidInputNamingIt) {
  EXPECT_EQ(resolve_grasp_type("Tripod").id, "tripod");
  try {
    resolve_grasp_type("Spock Grip");
    FAIL() << "no error";
  } catch (const Error& e) {
    EXPECT_EQ(e.code(), ErrorCode::kInvalidInput);
    EXPECT_NE(std::string(e.what()).find("Spock Grip"), std::string::npos);
  }
}

TEST(GraspAliases, EveryAliasResolvesToItsType) {
  for (const auto& type : grasp_taxonomy()) {
    for (auto alias : grasp_aliases(type)) EXPECT_EQ(find_grasp_type(alias), &type) << alias;
  }
}

}  // namespace
}  // namespace grasp

namespace grasp {
namespace {

TEST(GraspTaxonomySuggestions, AMisspelledGraspIsRefusedWithTheNearestType) {
  try {
    resolve_grasp_type("tripdo");
    ADD_FAILURE() << "a misspelled grasp type was accepted";
  } catch (const Error& e) {
    EXPECT_EQ(e.code(), ErrorCode::kInvalidInput);
    EXPECT_NE(std::string(e.what()).find("unknown grasp type 'tripdo': did you mean 'tripod'?"),
              std::string::npos)
        << e.what();
  }
  try {
    resolve_grasp_type("spaceship");
    ADD_FAILURE() << "an unknown grasp type was accepted";
  } catch (const Error& e) {
    EXPECT_EQ(std::string(e.what()).find("did you mean"), std::string::npos) << e.what();
  }
}

TEST(NearestName, WithinAQuarterOfTheLengthAndOnlyWhenUnambiguous) {
  const std::vector<std::string> names = {"mustard bottle", "bottle", "mug", "cup"};
  EXPECT_EQ(nearest_name("Musturd_Bottle", names), "mustard bottle");
  EXPECT_EQ(nearest_name("mug", names), std::nullopt);           // known: nothing to suggest
  EXPECT_EQ(nearest_name("mux", {"mug", "mud"}), std::nullopt);  // as near as each other
  EXPECT_EQ(nearest_name("xylophone", names), std::nullopt);
  EXPECT_EQ(nearest_name("", names), std::nullopt);
}

}  // namespace
}  // namespace grasp
