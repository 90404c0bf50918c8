#include "task_verb_resolver.h"

#include <gtest/gtest.h>

#include "fake_lexicon.h"

namespace grasp {
namespace {

// WordNet's shape for a few verbs: "decant" shares a sense with "pour", sipping and gulping are
// ways to drink, carving a way to cut, and "empty" also a way to "turn" (change state).
test::FakeLexicon verbs() {
  test::FakeLexicon lexicon;
  lexicon.add_verb({"act"}, {})
      .add_verb({"consume", "ingest"}, {"act"})
      .add_verb({"drink", "imbibe"}, {"consume"})
      .add_verb({"sip"}, {"drink"})
      .add_verb({"gulp", "quaff"}, {"drink"})
      .add_verb({"swig"}, {"gulp"})
      .add_verb({"decant", "pour", "pour out"}, {"act"})
      .add_verb({"cut"}, {"act"})
      .add_verb({"carve"}, {"cut"})
      .add_verb({"turn", "change state"}, {"act"})
      .add_verb({"evacuate"}, {"turn"})
      .add_verb({"ponder"}, {"act"});
  return lexicon;
}

TEST(TaskVerbResolver, ASynonymIsDistanceZeroAndAHypernymCountsItsSteps) {
  const test::FakeLexicon lexicon = verbs();
  const auto decant = resolve_task_verb("decant", lexicon);
  ASSERT_TRUE(decant);
  EXPECT_EQ(decant->verb, "pour");
  EXPECT_EQ(decant->distance, 0);
  EXPECT_EQ(decant->path, (std::vector<std::string>{"decant", "pour"}));
  EXPECT_EQ(describe(*decant), "decant -> pour (a WordNet synonym)");

  const auto sip = resolve_task_verb("sip", lexicon);
  ASSERT_TRUE(sip);
  EXPECT_EQ(sip->verb, "drink");
  EXPECT_EQ(sip->distance, 1);
  EXPECT_EQ(describe(*sip), "sip -> drink (WordNet: a way to 'drink', 1 step)");

  const auto swig = resolve_task_verb("swig", lexicon);
  ASSERT_TRUE(swig);
  EXPECT_EQ(swig->path, (std::vector<std::string>{"swig", "gulp", "drink"}));
  EXPECT_EQ(swig->distance, 2);
  EXPECT_EQ(resolve_task_verb("carve", lexicon)->verb, "cut");
}

TEST(TaskVerbResolver, GeneralVerbsFarWordsAndUnknownWordsNameNoTask) {
  const test::FakeLexicon lexicon = verbs();
  // "turn" is a rule verb (open), but far too general a sense to be reached.
  EXPECT_FALSE(resolve_task_verb("evacuate", lexicon));
  EXPECT_FALSE(resolve_task_verb("ponder", lexicon));
  EXPECT_FALSE(resolve_task_verb("zzz", lexicon));
  TaskVerbOptions near;
  near.max_distance = 1;
  EXPECT_FALSE(resolve_task_verb("swig", lexicon, near)) << "two steps up is beyond one";
  EXPECT_FALSE(resolve_task_verb("anything", NoLexicon()));
}

TEST(TaskVerbResolver, TheNearestSenseWinsThenTheMoreFrequent) {
  test::FakeLexicon lexicon = verbs();
  // "hack": first a way to cut (1 step), then a synonym of "chop" (0 steps), then rarer ones.
  lexicon.add_verb({"hack"}, {"cut"}).add_verb({"hack", "chop"}, {"cut"});
  EXPECT_EQ(resolve_task_verb("hack", lexicon)->verb, "chop");
  // "tap": a way to cut and a way to drink, both 1 step: the first sense's.
  lexicon.add_verb({"tap"}, {"drink"}).add_verb({"tap"}, {"cut"});
  EXPECT_EQ(resolve_task_verb("tap", lexicon)->verb, "drink");
  TaskVerbOptions first_only;
  first_only.max_senses = 1;
  EXPECT_EQ(resolve_task_verb("hack", lexicon, first_only)->verb, "cut");
}

}  // namespace
}  // namespace grasp
