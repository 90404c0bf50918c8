#include "object_name_resolver.h"

#include <gtest/gtest.h>

#include <string>
#include <vector>

#include "fake_lexicon.h"

namespace grasp {
namespace {

using test::FakeLexicon;

std::vector<std::string> lemmas_of(const ResolvedObject& resolved) {
  std::vector<std::string> lemmas;
  for (const auto& step : resolved.path) lemmas.push_back(step.lemma);
  return lemmas;
}

// The matched object, or what was said instead, so a failed expectation shows why.
std::string object_of(const NameResolution& result) {
  return result.match ? result.match->object : "(none: " + result.reason + ")";
}

// A small upper ontology shaped like WordNet's: artifacts and people are physical entities, and
// people are living things too.
FakeLexicon ontology() {
  FakeLexicon lexicon;
  lexicon.add({"entity"}, {})
      .add({"physical entity"}, {"entity"})
      .add({"abstraction"}, {"entity"})
      .add({"artifact"}, {"physical entity"})
      .add({"container"}, {"artifact"})
      .add({"vessel"}, {"container"})
      .add({"cup"}, {"container"})
      .add({"containerful"}, {"abstraction"})
      .add({"living thing"}, {"physical entity"})
      .add({"person"}, {"living thing"})
      .set_scope({{"physical entity"}, {"living thing"}});
  return lexicon;
}

const std::vector<KnownObject> kKnown = {
    {"mug", {"coffee mug", "cup"}},
    {"pen", {"ballpoint pen", "marker"}},
    {"apple", {}},
    {"rope", {"cable", "cord"}},
};

// Names of real datasets are compounds: YCB's sugar_box, mustard_bottle, tomato_soup_can.
TEST(ObjectNameResolverCompounds, AKnownHeadNounNamesTheObjectWithItsQualifiersTriedFirst) {
  FakeLexicon lexicon = ontology();
  const std::vector<KnownObject> known = {{"bottle", {}}, {"can", {"tin can"}}, {"soup can", {}}};
  const NameResolution bottle = resolve_object_name("mustard_bottle", known, lexicon);
  EXPECT_EQ(object_of(bottle), "bottle");
  EXPECT_EQ(bottle.method, NameResolutionMethod::kHeadNoun);
  ASSERT_TRUE(bottle.match);
  EXPECT_EQ(lemmas_of(*bottle.match), (std::vector<std::string>{"mustard_bottle", "bottle"}));
  EXPECT_EQ(bottle.match->distance, 1);
  EXPECT_EQ(bottle.reason,
            "'mustard_bottle' is a kind of 'bottle', its head noun; 'bottle' is a known name of "
            "'bottle'");
  // The longest qualified head first: "soup can" before "can".
  EXPECT_EQ(object_of(resolve_object_name("tomato_soup_can", known, lexicon)), "soup can");
  EXPECT_EQ(object_of(resolve_object_name("potted-meat tin can", known, lexicon)), "can");
  // Without any lexicon too: known names need none.
  FakeLexicon none;
  none.set_unavailable("WordNet is not installed");
  EXPECT_EQ(object_of(resolve_object_name("sugar box", {{"box", {}}}, none)), "box");
  const NameResolution unknown = resolve_object_name("foam brick", {{"box", {}}}, none);
  EXPECT_EQ(unknown.method, NameResolutionMethod::kNone);
  EXPECT_EQ(unknown.reason,
            "no known object for 'foam brick' or its head noun 'brick' (WordNet is not "
            "installed)");
}

TEST(ObjectNameResolverCompounds, TheDictionarysCompoundCountsOnlyWhenItIsAKindOfItsHead) {
  FakeLexicon lexicon = ontology();
  // "wood block" read as the joined "woodblock": a woodcut, a print, which reaches "plate".
  lexicon.add({"print"}, {"artifact"})
      .add({"plate", "engraving"}, {"print"})
      .add({"woodcut", "wood block"}, {"plate"})
      .add({"coffee cup"}, {"cup"});
  const std::vector<KnownObject> known = {{"plate", {}}, {"mug", {"cup"}}};
  const NameResolution block = resolve_object_name("wood block", known, lexicon);
  EXPECT_EQ(block.method, NameResolutionMethod::kNone) << object_of(block);
  EXPECT_NE(block.reason.find("is no kind of 'block', so its match 'plate' was not taken"),
            std::string::npos)
      << block.reason;
  // A coffee cup is a cup: the dictionary's path through the head stands.
  const NameResolution cup = resolve_object_name("coffee cup", known, lexicon);
  EXPECT_EQ(object_of(cup), "mug");
  EXPECT_EQ(cup.method, NameResolutionMethod::kWordNetHypernym);
}

TEST(ObjectNameResolverCompounds, AHeadThroughTheDictionaryIsReadInItsCommonestSenseOnly) {
  FakeLexicon lexicon = ontology();
  lexicon.add({"seat"}, {"artifact"})
      .add({"stool"}, {"seat"}, "stool.n.01")
      .add({"stool", "can"}, {"artifact"}, "stool.n.04")  // the toilet
      .add({"flask"}, {"vessel"}, "flask.n.01");
  const std::vector<KnownObject> known = {{"can", {}}, {"jar", {"vessel"}}};
  EXPECT_EQ(resolve_object_name("bar stool", known, lexicon).method, NameResolutionMethod::kNone);
  // Alone, a word keeps every sense, as before.
  EXPECT_EQ(object_of(resolve_object_name("stool", known, lexicon)), "can");
  const NameResolution flask = resolve_object_name("hip flask", known, lexicon);
  EXPECT_EQ(object_of(flask), "jar");
  EXPECT_EQ(flask.method, NameResolutionMethod::kHeadNoun);
  ASSERT_TRUE(flask.match);
  EXPECT_EQ(lemmas_of(*flask.match), (std::vector<std::string>{"hip flask", "flask", "vessel"}));
  EXPECT_EQ(flask.match->distance, 2);
}

TEST(ObjectNameResolver, ClimbsHypernymsToTheNearestKnownName) {
  FakeLexicon lexicon = ontology();
  // WordNet lists teacup's measure sense first; only the second is a kind of cup.
  lexicon.add({"teacup", "teacupful"}, {"containerful"}, "teacup.n.01")
      .add({"teacup"}, {"cup"}, "teacup.n.02");

  const NameResolution result = resolve_object_name("teacup", kKnown, lexicon);

  EXPECT_EQ(result.method, NameResolutionMethod::kWordNetHypernym);
  ASSERT_TRUE(result.match.has_value());
  EXPECT_EQ(result.match->object, "mug");
  EXPECT_EQ(result.match->matched_name, "cup");
  EXPECT_EQ(result.match->distance, 1);
  ASSERT_EQ(lemmas_of(*result.match), (std::vector<std::string>{"teacup", "cup"}));
  EXPECT_EQ(result.match->path[0].sense_id, "teacup.n.02");
  EXPECT_EQ(result.match->path[0].gloss, "gloss of teacup.n.02");
  EXPECT_EQ(result.match->path[1].gloss, "gloss of cup");
  EXPECT_TRUE(result.alternatives.empty());
  EXPECT_EQ(result.reason, "teacup -> cup (1 hypernym step), a known name of 'mug'");
}

TEST(ObjectNameResolver, ASynonymInTheQuerysOwnSenseIsDistanceZero) {
  FakeLexicon lexicon = ontology();
  lexicon.add({"writing implement"}, {"artifact"})
      .add({"ballpoint", "ballpoint pen", "Biro"}, {"writing implement"});

  const NameResolution result = resolve_object_name("ballpoint", kKnown, lexicon);

  EXPECT_EQ(result.method, NameResolutionMethod::kWordNetSynonym);
  ASSERT_TRUE(result.match.has_value());
  EXPECT_EQ(result.match->object, "pen");
  EXPECT_EQ(result.match->matched_name, "ballpoint pen");
  EXPECT_EQ(result.match->distance, 0);
  EXPECT_EQ(lemmas_of(*result.match), (std::vector<std::string>{"ballpoint pen"}));
  EXPECT_EQ(result.reason, "'ballpoint' has the synonym 'ballpoint pen', a known name of 'pen'");
}

TEST(ObjectNameResolver, TheNearestMatchWinsOverAnEarlierSense) {
  FakeLexicon lexicon = ontology();
  // Sense 1 reaches the known "vessel" in three steps, sense 2 the known "cup" in one.
  lexicon.add({"flask"}, {"vessel"})
      .add({"beaker"}, {"flask"})
      .add({"thing"}, {"beaker"}, "thing.n.01")
      .add({"thing"}, {"cup"}, "thing.n.02");
  const std::vector<KnownObject> known = {{"mug", {"cup"}}, {"jar", {"vessel"}}};

  const NameResolution result = resolve_object_name("thing", known, lexicon);

  ASSERT_TRUE(result.match.has_value());
  EXPECT_EQ(result.match->object, "mug");
  EXPECT_EQ(result.match->distance, 1);
  EXPECT_TRUE(result.alternatives.empty());  // jar is three steps away, not equally near
}

TEST(ObjectNameResolver, StopsAtTheDepthLimit) {
  FakeLexicon lexicon = ontology();
  // widget -> a -> b -> c -> vessel: four steps; widget2 one more.
  lexicon.add({"c"}, {"vessel"}).add({"b"}, {"c"}).add({"a"}, {"b"});
  lexicon.add({"widget"}, {"a"}).add({"widget2"}, {"widget"});
  const std::vector<KnownObject> known = {{"jar", {"vessel"}}};

  const NameResolution four = resolve_object_name("widget", known, lexicon);
  ASSERT_TRUE(four.match.has_value());
  EXPECT_EQ(four.match->distance, 4);
  EXPECT_EQ(lemmas_of(*four.match), (std::vector<std::string>{"widget", "a", "b", "c", "vessel"}));

  const NameResolution five = resolve_object_name("widget2", known, lexicon);
  EXPECT_EQ(five.method, NameResolutionMethod::kNone);
  EXPECT_FALSE(five.match.has_value());
  EXPECT_EQ(five.reason, "no known object within 4 hypernym steps of the 1 sense of 'widget2'");

  NameResolverOptions wider;
  wider.max_distance = 5;
  const NameResolution allowed = resolve_object_name("widget2", known, lexicon, wider);
  ASSERT_TRUE(allowed.match.has_value());
  EXPECT_EQ(allowed.match->distance, 5);

  NameResolverOptions synonyms_only;
  synonyms_only.max_distance = 0;
  EXPECT_FALSE(resolve_object_name("widget", known, lexicon, synonyms_only).match.has_value());
}

TEST(ObjectNameResolver, TiesGoBySenseOrderThenNameAndAreReported) {
  FakeLexicon lexicon = ontology();
  lexicon.add({"zither"}, {"artifact"})
      .add({"banjo"}, {"artifact"})
      .add({"aardvark"}, {"artifact"})
      .add({"gizmo"}, {"zither", "banjo"}, "gizmo.n.01")  // sense 1: two parents, one step
      .add({"gizmo"}, {"aardvark"}, "gizmo.n.02");        // sense 2: one step too
  const std::vector<KnownObject> known = {
      {"aardvark", {}}, {"banjo", {}}, {"zither", {}}, {"artifact", {}}};

  const NameResolution result = resolve_object_name("gizmo", known, lexicon);

  ASSERT_TRUE(result.match.has_value());
  // Sense 1 before sense 2, whatever the names; within sense 1, "banjo" before "zither".
  EXPECT_EQ(result.match->object, "banjo");
  ASSERT_EQ(result.alternatives.size(), 2u);
  EXPECT_EQ(result.alternatives[0].object, "zither");
  EXPECT_EQ(result.alternatives[1].object, "aardvark");
  EXPECT_EQ(result.alternatives[1].distance, 1);
  EXPECT_EQ(result.alternatives[1].path[0].sense_id, "gizmo.n.02");
  EXPECT_NE(result.reason.find("equally near: 'zither' (gizmo -> zither), 'aardvark'"),
            std::string::npos)
      << result.reason;
}

TEST(ObjectNameResolver, TwoNamesOfOneObjectAreNotATie) {
  FakeLexicon lexicon = ontology();
  lexicon.add({"mug", "cup"}, {"container"}, "mug.n.01").add({"stein"}, {"mug.n.01"});

  const NameResolution result = resolve_object_name("stein", kKnown, lexicon);

  ASSERT_TRUE(result.match.has_value());
  EXPECT_EQ(result.match->object, "mug");
  EXPECT_EQ(result.match->matched_name, "mug");  // the synset's first lemma that is known
  EXPECT_TRUE(result.alternatives.empty());
}

TEST(ObjectNameResolver, NeverGuessesDownwardFromACategory) {
  FakeLexicon lexicon = ontology();
  lexicon.add({"natural object"}, {"physical entity"})
      .add({"fruit"}, {"natural object"})
      .add({"apple"}, {"fruit"});

  const NameResolution fruit = resolve_object_name("fruit", kKnown, lexicon);
  EXPECT_EQ(fruit.method, NameResolutionMethod::kNone);
  EXPECT_FALSE(fruit.match.has_value());
  // Upward the same link works: an apple-like word finds the apple.
  lexicon.add({"crab apple"}, {"apple"});
  EXPECT_EQ(object_of(resolve_object_name("crab apple", kKnown, lexicon)), "apple");
}

TEST(ObjectNameResolver, AMatchMustBeAThingAHandCanHold) {
  FakeLexicon lexicon = ontology();
  lexicon.add({"message"}, {"abstraction"})
      .add({"cablegram", "cable"}, {"message"})
      .add({"beauty", "dish", "peach"}, {"person"}, "peach.n.02")
      .add({"dishware"}, {"artifact"})
      .add({"dish"}, {"dishware"}, "dish.n.01");
  const std::vector<KnownObject> known = {{"rope", {"cable"}}, {"plate", {"dish"}}};

  EXPECT_EQ(resolve_object_name("cablegram", known, lexicon).method, NameResolutionMethod::kNone);
  EXPECT_EQ(resolve_object_name("peach", known, lexicon).method, NameResolutionMethod::kNone);
  // A person who is also a physical entity is still outside: one excluded ancestor is enough.
  lexicon.add({"stunner", "dish"}, {"person", "artifact"}, "stunner");
  EXPECT_EQ(resolve_object_name("stunner", known, lexicon).method, NameResolutionMethod::kNone);
  // The in-scope sense of the same word still matches.
  lexicon.add({"platter"}, {"dish.n.01"});
  EXPECT_EQ(object_of(resolve_object_name("platter", known, lexicon)), "plate");

  lexicon.set_scope({});  // a lexicon that draws no bounds: nothing is filtered
  const NameResolution unfiltered = resolve_object_name("cablegram", known, lexicon);
  ASSERT_TRUE(unfiltered.match.has_value());
  EXPECT_EQ(unfiltered.match->object, "rope");
  EXPECT_EQ(object_of(resolve_object_name("peach", known, lexicon)), "plate");
}

TEST(ObjectNameResolver, AKnownNameNeedsNoLexicon) {
  FakeLexicon lexicon;
  lexicon.set_unavailable("WordNet not installed");

  const NameResolution result = resolve_object_name("Coffee-Mug", kKnown, lexicon);

  EXPECT_EQ(result.method, NameResolutionMethod::kKnown);
  ASSERT_TRUE(result.match.has_value());
  EXPECT_EQ(result.match->object, "mug");
  EXPECT_EQ(result.match->matched_name, "coffee mug");
  EXPECT_TRUE(result.match->path.empty());
}

TEST(ObjectNameResolver, SaysWhyNothingWasFound) {
  FakeLexicon lexicon = ontology();
  lexicon.add({"happiness"}, {"abstraction"});

  const NameResolution unknown = resolve_object_name("blorft", kKnown, lexicon);
  EXPECT_EQ(unknown.method, NameResolutionMethod::kNone);
  EXPECT_EQ(unknown.query, "blorft");
  EXPECT_EQ(unknown.reason, "'blorft' is not a noun in the lexicon");

  const NameResolution abstract = resolve_object_name("happiness", kKnown, lexicon);
  EXPECT_EQ(abstract.method, NameResolutionMethod::kNone);
  EXPECT_FALSE(abstract.match.has_value());
  EXPECT_TRUE(abstract.alternatives.empty());

  EXPECT_EQ(resolve_object_name(" -- ", kKnown, lexicon).reason,
            "the name has no letters or digits");

  lexicon.set_unavailable("WordNet not installed: cannot read /x/index.noun");
  const NameResolution offline = resolve_object_name("teacup", kKnown, lexicon);
  EXPECT_EQ(offline.method, NameResolutionMethod::kNone);
  EXPECT_EQ(offline.reason, "WordNet not installed: cannot read /x/index.noun");
}

TEST(ObjectNameResolver, SurvivesCyclesAndMissingSenses) {
  FakeLexicon lexicon = ontology();
  lexicon.add({"loop a"}, {"loop b", "nowhere"}).add({"loop b"}, {"loop a"});

  const NameResolution result = resolve_object_name("loop a", kKnown, lexicon);
  EXPECT_EQ(result.method, NameResolutionMethod::kNone);
}

TEST(ObjectNameResolver, MethodNames) {
  EXPECT_STREQ(to_string(NameResolutionMethod::kKnown), "known");
  EXPECT_STREQ(to_string(NameResolutionMethod::kWordNetSynonym), "wordnet_synonym");
  EXPECT_STREQ(to_string(NameResolutionMethod::kWordNetHypernym), "wordnet_hypernym");
  EXPECT_STREQ(to_string(NameResolutionMethod::kNone), "none");
}

}  // namespace
}  // namespace grasp
