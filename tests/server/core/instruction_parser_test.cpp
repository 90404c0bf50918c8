#include "instruction_parser.h"

#include <gtest/gtest.h>

#include <algorithm>
#include <string>

#include "expect_error.h"
#include "fake_lexicon.h"
#include "memory_repository.h"

namespace grasp {
namespace {

class InstructionParserTest : public ::testing::Test {
 protected:
  InstructionParserTest() {
    for (const auto& [name, aliases] :
         std::vector<std::pair<std::string, std::vector<std::string>>>{
             {"mug", {"cup", "coffee mug"}},
             {"pitcher", {"kettle", "jug"}},
             {"bowl", {}},
             {"knife", {}},
             {"handle", {}},
             {"spray bottle", {}}}) {
      ObjectAffordance object;
      object.name = name;
      object.aliases = aliases;
      object.counts = {{"medium_wrap", 1}};
      repository_.add(object);
    }
    // WordNet's shape: a teacup is a kind of cup.
    lexicon_->add({"container"}, {}).add({"cup"}, {"container"}).add({"teacup"}, {"cup"});
  }

  InstructionParse parse(const std::string& text) const { return parse_instruction(text, lookup_); }
  static std::string object_of(const InstructionParse& p) {
    return p.object ? *p.object->resolved.name : "-";
  }

  test::MemoryRepository repository_;
  std::shared_ptr<test::FakeLexicon> lexicon_ = std::make_shared<test::FakeLexicon>();
  ObjectLookup lookup_{repository_, lexicon_};
};

TEST_F(InstructionParserTest, TheVerbOfTakingHoldGovernsTheObjectAndTheNextVerbTheTask) {
  const InstructionParse p = parse("pick up the mug and pour the water into the bowl");
  EXPECT_EQ(object_of(p), "mug");
  EXPECT_EQ(p.object->role, "object of 'pick'");
  EXPECT_EQ(p.task, "pour");
  EXPECT_EQ(p.task_words, "pour");
  ASSERT_EQ(p.alternatives.size(), 1u);
  EXPECT_EQ(*p.alternatives[0].resolved.name, "bowl");
}

TEST_F(InstructionParserTest, PouringHoldsTheSourceNotTheDestination) {
  const InstructionParse p = parse("pour the water from the kettle into the cup");
  EXPECT_EQ(object_of(p), "pitcher");
  EXPECT_EQ(p.object->words, "kettle");
  EXPECT_EQ(p.object->role, "'from' of 'pour'");
  EXPECT_EQ(p.task, "pour");
  // The destination alone is never the held object: the soup is the contents.
  EXPECT_EQ(object_of(parse("pour the soup into the bowl")), "-");
}

TEST_F(InstructionParserTest, ANameTheDatabaseLacksResolvesThroughTheLexicon) {
  const InstructionParse p = parse("drink from the teacup");
  EXPECT_EQ(object_of(p), "mug");
  EXPECT_EQ(p.object->resolved.method, ObjectMatch::kWordNetHypernym);
  EXPECT_EQ(p.object->resolved.path, (std::vector<std::string>{"teacup", "cup"}));
  EXPECT_EQ(p.task, "drink");
}

TEST_F(InstructionParserTest, GivingToSomeoneIsHandOver) {
  const InstructionParse p = parse("Could you hand me the knife, please?");
  EXPECT_EQ(object_of(p), "knife");
  EXPECT_EQ(p.task, "hand_over");
  EXPECT_EQ(p.task_words, "hand me");
  EXPECT_EQ(parse("bring the knife to me").task, "hand_over");
  EXPECT_EQ(parse("bring the knife to the bowl").task, std::nullopt);
}

TEST_F(InstructionParserTest, AdjectivesPluralsAndPossessivesReachTheObject) {
  EXPECT_EQ(object_of(parse("pick up the big blue coffee mug")), "mug");
  EXPECT_EQ(object_of(parse("take the knives")), "knife");
  EXPECT_EQ(object_of(parse("take the cups")), "mug");
  EXPECT_EQ(object_of(parse("grab the mug's handle")), "mug");  // a part of the mug
  EXPECT_EQ(object_of(parse("hold the handle of the kettle")), "pitcher");
  EXPECT_EQ(object_of(parse("take the cup by its handle")), "mug");
  EXPECT_EQ(object_of(parse("shake the spray bottle")), "spray bottle");
}

TEST_F(InstructionParserTest, UnknownWordsAreReportedNotGuessed) {
  const InstructionParse p = parse("pick up the zorblax");
  EXPECT_FALSE(p.object);
  EXPECT_FALSE(p.task);
  EXPECT_NE(std::find(p.evidence.begin(), p.evidence.end(), "'zorblax' names no known object"),
            p.evidence.end());
  EXPECT_FALSE(parse("").object);
  EXPECT_FALSE(parse("!!! ... ???").object);
}

TEST_F(InstructionParserTest, AnOverlongInstructionOrAControlCharacterIsInvalidInput) {
  EXPECT_GRASP_ERROR(parse(std::string(kMaxInstructionBytes + 1, 'a')), ErrorCode::kInvalidInput,
                     "longer than 1000 bytes");
  EXPECT_GRASP_ERROR(parse("pick up\x01 the mug"), ErrorCode::kInvalidInput, "control character");
  // What a name may not hold is refused as the instruction's, not as an "object" never sent.
  EXPECT_GRASP_ERROR(parse("pour\u2028the kettle"), ErrorCode::kInvalidInput,
                     "instruction has a control character");
  EXPECT_GRASP_ERROR(parse("pour the \xc2\x85kettle"), ErrorCode::kInvalidInput,
                     "instruction has a control character");
  EXPECT_GRASP_ERROR(parse("pour the \u202ekettle"), ErrorCode::kInvalidInput,
                     "instruction has a bidirectional control character");
  EXPECT_GRASP_ERROR(parse("pour the \xffkettle"), ErrorCode::kInvalidInput,
                     "instruction is not UTF-8");
  EXPECT_EQ(object_of(parse("pick up\tthe\r\nmug")), "mug");
  // A phrase of many words is never too long a name: it is tried in pieces.
  std::string long_phrase = "pick up the";
  for (int i = 0; i < 60; ++i) long_phrase += " red";
  EXPECT_EQ(object_of(parse(long_phrase + " mug")), "mug");
}

// What a parse looks up is bounded by the instruction's words, not their square: a name is read
// from a phrase's last kMaxNameWords words, and a name met again is not looked up again. Forty
// words in a phrase, eleven times over ("cut s s ... s with"), were 3 s of a thread's time on
// WordNet (a hostile-client review).
TEST_F(InstructionParserTest, WhatAParseLooksUpIsBoundedByItsWords) {
  std::string text;
  for (int phrase = 0; phrase < 11; ++phrase) {
    text += "cut";
    for (int word = 0; word < 40; ++word) text += " s";
    text += " with ";
  }
  text.resize(std::min(text.size(), kMaxInstructionBytes));
  const std::size_t before = lexicon_->noun_lookups();
  EXPECT_EQ(object_of(parse(text)), "-");
  EXPECT_LT(lexicon_->noun_lookups() - before, 400u) << lexicon_->noun_lookups() - before;
  // Phrases of distinct words share no name: past a budget of words, names are matched to the
  // database alone, and the evidence says so (0.4 s of WordNet for 1000 bytes, before).
  std::string distinct = "pick up";
  lexicon_->add({"thing"}, {}).add({"artifact"}, {"thing"});
  for (int phrase = 0; phrase < 28; ++phrase) {
    for (int word = 0; word < 6; ++word) {
      const std::string noun = "w" + std::to_string(phrase * 6 + word);
      lexicon_->add({noun}, {"artifact"});  // a dictionary noun of no known object's kind
      distinct += " " + noun;
    }
    distinct += ",";
  }
  distinct += " the mug";
  ASSERT_LE(distinct.size(), kMaxInstructionBytes);
  const std::size_t start = lexicon_->noun_lookups();
  const InstructionParse spread = parse(distinct);
  EXPECT_LT(lexicon_->noun_lookups() - start, 600u) << lexicon_->noun_lookups() - start;
  EXPECT_EQ(object_of(spread), "mug") << "a known name is found past the budget";
  EXPECT_EQ(std::count_if(spread.evidence.begin(), spread.evidence.end(),
                          [](const std::string& line) {
                            return line.find("database's names only") != std::string::npos;
                          }),
            1);
  // Within the last six words a name is still found, however long the phrase.
  EXPECT_EQ(object_of(parse("pick up the s s s s s s s s s s s s s s s s s s big blue coffee mug")),
            "mug");
}

// Verbs the rules lack are read through the lexicon where a verb stands, never in a noun phrase.
TEST_F(InstructionParserTest, AVerbTheRulesLackNamesItsTaskThroughTheLexicon) {
  lexicon_->add_verb({"act"}, {})
      .add_verb({"decant", "pour"}, {"act"})
      .add_verb({"drink"}, {"act"})
      .add_verb({"slurp"}, {"drink"})
      .add_verb({"mug", "drink"}, {"act"})
      .add_verb({"water", "drink"}, {"act"});
  const InstructionParse decant = parse("decant the wine from the jug into the bowl");
  EXPECT_EQ(decant.task, "pour");
  EXPECT_EQ(decant.task_words, "decant");
  EXPECT_EQ(decant.task_path, (std::vector<std::string>{"decant", "pour"}));
  EXPECT_EQ(object_of(decant), "pitcher") << "pour's source, as for 'pour ... from'";
  EXPECT_EQ(decant.evidence.back(),
            "task 'pour': the verb 'decant', through WordNet: decant -> pour (a WordNet synonym)");

  const InstructionParse slurp = parse("pick up the cup and slurp the tea");
  EXPECT_EQ(object_of(slurp), "mug");
  EXPECT_EQ(slurp.task, "drink");
  EXPECT_EQ(slurp.task_path, (std::vector<std::string>{"slurp", "drink"}));
  EXPECT_EQ(parse("grab the bowl to slurp from it").task, "drink") << "after 'to'";

  // A database name is the object, whatever else the lexicon says it is.
  const InstructionParse mug = parse("mug on the table, please");
  EXPECT_FALSE(mug.task);
  EXPECT_EQ(object_of(mug), "mug");
  // After the clause's verb a word is in its phrase: "water" is what is poured, not a verb.
  const InstructionParse pour = parse("pour water into the bowl");
  EXPECT_EQ(pour.task, "pour");
  EXPECT_TRUE(pour.task_path.empty()) << "a rule verb named it";
  // A rule verb is never read through the lexicon.
  EXPECT_TRUE(parse("drink from the mug").task_path.empty());
}

}  // namespace
}  // namespace grasp
