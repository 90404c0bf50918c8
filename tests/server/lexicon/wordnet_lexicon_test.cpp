#include "wordnet_lexicon.h"

#include <gtest/gtest.h>
#include <stdlib.h>

#include <algorithm>
#include <cctype>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <map>
#include <string>
#include <thread>
#include <utility>
#include <vector>

#include "error.h"
#include "seed_affordances.h"
#include "task_verb_resolver.h"

namespace grasp {
namespace {

namespace fs = std::filesystem;

// A WordNet database in wndb format, written by the test with offsets computed as WordNet's are.
class MiniWordNet {
 public:
  struct Synset {
    std::string key;  // the test's name for it
    std::vector<std::string> words;
    std::vector<std::pair<std::string, std::string>> pointers;  // symbol, target key
    std::string gloss;
    std::string raw;  // when set, written as the line after the offset, as it is
  };

  MiniWordNet() {
    char pattern[] = "/tmp/grasp-wordnet-XXXXXX";
    dir_ = ::mkdtemp(pattern);
  }
  ~MiniWordNet() { fs::remove_all(dir_); }

  MiniWordNet& add(Synset synset) {
    synsets_.push_back(std::move(synset));
    return *this;
  }
  MiniWordNet& add_index_only(const std::string& lemma, const std::string& target_key) {
    extra_index_.emplace_back(lemma, target_key);
    return *this;
  }

  // Writes index.noun, data.noun and noun.exc; returns the directory.
  std::string write() {
    const std::string header = "  1 This is a licence header line.  \n  2 \n";
    // Every offset is eight digits, so lines can be measured before the offsets are known.
    long long offset = static_cast<long long>(header.size());
    for (const auto& synset : synsets_) {
      offsets_[synset.key] = offset;
      offset += static_cast<long long>(line(synset).size());
    }
    std::ofstream data(dir_ + "/data.noun", std::ios::binary);
    data << header;
    for (const auto& synset : synsets_) data << line(synset);

    std::map<std::string, std::vector<std::string>> index;
    for (const auto& synset : synsets_) {
      for (auto word : synset.words) {
        std::transform(word.begin(), word.end(), word.begin(),
                       [](unsigned char c) { return static_cast<char>(std::tolower(c)); });
        index[word].push_back(id(synset.key));
      }
    }
    for (const auto& [lemma, key] : extra_index_) index[lemma].push_back(id(key));
    std::ofstream out(dir_ + "/index.noun", std::ios::binary);
    out << header;
    for (const auto& [lemma, ids] : index) {
      out << lemma << " n " << ids.size() << " 2 @ ~ " << ids.size() << " 0";
      for (const auto& i : ids) out << ' ' << i;
      out << "  \n";
    }
    std::ofstream(dir_ + "/noun.exc") << "geese goose\nmice mouse\n";
    return dir_;
  }

  std::string id(const std::string& key) const {
    char text[16];
    std::snprintf(text, sizeof text, "%08lld", offsets_.count(key) ? offsets_.at(key) : 0LL);
    return text;
  }
  std::string dir() const { return dir_; }

 private:
  std::string line(const Synset& synset) const {
    std::string text = id(synset.key);
    if (!synset.raw.empty()) return text + synset.raw + "\n";
    char count[8];
    std::snprintf(count, sizeof count, "%02zx", synset.words.size());
    text += std::string(" 06 n ") + count;
    for (const auto& word : synset.words) text += " " + word + " 0";
    std::snprintf(count, sizeof count, "%03zu", synset.pointers.size());
    text += std::string(" ") + count;
    for (const auto& [symbol, target] : synset.pointers) {
      text += " " + symbol + " " + id(target) + " n 0000";
    }
    return text + " | " + synset.gloss + "  \n";
  }

  std::string dir_;
  std::vector<Synset> synsets_;
  std::vector<std::pair<std::string, std::string>> extra_index_;
  std::map<std::string, long long> offsets_;
};

MiniWordNet kitchen() {
  MiniWordNet wordnet;
  wordnet.add({"entity", {"entity"}, {{"~", "physical"}}, "that which exists", {}})
      .add({"physical", {"physical_entity"}, {{"@", "entity"}}, "has physical existence", {}})
      .add({"container", {"container"}, {{"@", "physical"}}, "holds things", {}})
      .add({"cup",
            {"cup"},
            {{"@", "container"}, {"~", "teacup"}, {"%p", "handle"}},
            "a small open container usually used for drinking",
            {}})
      .add({"teacup", {"teacup"}, {{"@", "cup"}}, "a cup from which tea is drunk", {}})
      .add({"coffee_cup", {"coffee_cup"}, {{"@", "cup"}}, "a cup from which coffee is drunk", {}})
      .add({"tshirt", {"T-shirt", "tee_shirt"}, {{"@", "physical"}}, "a short-sleeved shirt", {}})
      .add({"box", {"box"}, {{"@", "container"}}, "a container with a flat base", {}})
      .add({"living", {"living_thing"}, {{"@", "physical"}}, "a living entity", {}})
      .add({"mouse", {"mouse"}, {{"@", "living"}}, "a small rodent", {}})
      .add({"grail", {"Holy_Grail", "Grail"}, {{"@i", "cup"}}, "the legendary cup", {}})
      .add({"handle", {"handle", "grip"}, {{"@", "physical"}}, "the part held", {}});
  return wordnet;
}

TEST(WordNetLexicon, FindsEveryLemmaOfTheSortedIndex) {
  MiniWordNet wordnet = kitchen();
  for (int i = 0; i < 300; ++i) {
    char lemma[16];
    std::snprintf(lemma, sizeof lemma, "filler%03d", i);
    wordnet.add_index_only(lemma, "box");
  }
  const WordNetLexicon lexicon(wordnet.write());
  ASSERT_FALSE(lexicon.unavailable_reason().has_value());

  // The first and the last line of the index, and everything between.
  for (const char* word : {"box", "tee_shirt", "teacup", "handle", "cup", "grip", "holy_grail"}) {
    const auto entry = lexicon.find_noun(word);
    ASSERT_TRUE(entry.has_value()) << word;
  }
  for (int i = 0; i < 300; ++i) {
    char lemma[16];
    std::snprintf(lemma, sizeof lemma, "filler%03d", i);
    const auto entry = lexicon.find_noun(lemma);
    ASSERT_TRUE(entry.has_value()) << lemma;
    EXPECT_EQ(entry->sense_ids, std::vector<std::string>{wordnet.id("box")});
  }
  for (const char* word : {"a", "boxa", "cupz", "filler300", "zzz", "~"}) {
    EXPECT_FALSE(lexicon.find_noun(word).has_value()) << word;
  }
}

TEST(WordNetLexicon, ReadsASynsetAtItsOffset) {
  MiniWordNet wordnet = kitchen();
  const WordNetLexicon lexicon(wordnet.write());

  const auto cup = lexicon.sense(wordnet.id("cup"));
  ASSERT_TRUE(cup.has_value());
  EXPECT_EQ(cup->id, wordnet.id("cup"));
  EXPECT_EQ(cup->lemmas, std::vector<std::string>{"cup"});
  EXPECT_EQ(cup->gloss, "a small open container usually used for drinking");
  // The hypernym only, not the hyponym (~) or the part (%p).
  EXPECT_EQ(cup->hypernyms, std::vector<std::string>{wordnet.id("container")});

  const auto grail = lexicon.sense(wordnet.id("grail"));
  ASSERT_TRUE(grail.has_value());
  EXPECT_EQ(grail->lemmas, (std::vector<std::string>{"Holy Grail", "Grail"}));
  EXPECT_EQ(grail->hypernyms, std::vector<std::string>{wordnet.id("cup")});  // @i, an instance

  const ObjectScope scope = lexicon.object_scope();
  EXPECT_EQ(scope.inside, std::vector<std::string>{wordnet.id("physical")});
  EXPECT_EQ(scope.outside, std::vector<std::string>{wordnet.id("living")});
}

TEST(WordNetLexicon, AnIdThatIsNoSynsetIsAbsent) {
  MiniWordNet wordnet = kitchen();
  const WordNetLexicon lexicon(wordnet.write());

  EXPECT_FALSE(lexicon.sense("00000000").has_value());  // the licence header
  EXPECT_FALSE(lexicon.sense("00000005").has_value());  // inside a line
  EXPECT_FALSE(lexicon.sense("99999999").has_value());  // past the end
  EXPECT_FALSE(lexicon.sense("cup").has_value());
  EXPECT_FALSE(lexicon.sense("").has_value());
}

TEST(WordNetLexicon, WritesNamesAsWordNetDoes) {
  MiniWordNet wordnet = kitchen();
  const WordNetLexicon lexicon(wordnet.write());

  const auto coffee = lexicon.find_noun("  Coffee   Cup ");
  ASSERT_TRUE(coffee.has_value());
  EXPECT_EQ(coffee->lemma, "coffee cup");
  EXPECT_EQ(coffee->sense_ids, std::vector<std::string>{wordnet.id("coffee_cup")});

  EXPECT_EQ(lexicon.find_noun("tea cup")->lemma, "teacup");   // joined
  EXPECT_EQ(lexicon.find_noun("T shirt")->lemma, "t-shirt");  // hyphenated
  EXPECT_EQ(lexicon.find_noun("teacups")->lemma, "teacup");   // -s
  EXPECT_EQ(lexicon.find_noun("coffee cups")->lemma, "coffee cup");
  EXPECT_EQ(lexicon.find_noun("boxes")->lemma, "box");   // -xes
  EXPECT_EQ(lexicon.find_noun("mice")->lemma, "mouse");  // noun.exc
  EXPECT_FALSE(lexicon.find_noun("cupss").has_value());
  EXPECT_FALSE(lexicon.find_noun("   ").has_value());
  EXPECT_FALSE(lexicon.find_noun(std::string(500, 'a')).has_value());
}

TEST(WordNetLexicon, AMalformedSynsetIsAnInternalError) {
  MiniWordNet wordnet = kitchen();
  wordnet.add({"broken", {}, {}, {}, " 06 n 05 broken 0 | too few words  "});
  wordnet.add({"bad_count", {}, {}, {}, " 06 n zz broken 0 000 | not a hex count  "});
  const WordNetLexicon lexicon(wordnet.write());

  for (const char* key : {"broken", "bad_count"}) {
    try {
      (void)lexicon.sense(wordnet.id(key));
      ADD_FAILURE() << key << " parsed";
    } catch (const Error& error) {
      EXPECT_EQ(error.code(), ErrorCode::kInternal);
      EXPECT_NE(std::string(error.what()).find("data.noun"), std::string::npos) << error.what();
    }
  }
}

TEST(WordNetLexicon, ATinyCacheStillAnswersCorrectly) {
  MiniWordNet wordnet = kitchen();
  const WordNetLexicon lexicon(wordnet.write(), 1);

  for (int round = 0; round < 3; ++round) {
    for (const char* key : {"cup", "teacup", "cup", "box"}) {
      const auto sense = lexicon.sense(wordnet.id(key));
      ASSERT_TRUE(sense.has_value());
      EXPECT_EQ(sense->id, wordnet.id(key));
    }
  }
}

TEST(WordNetLexicon, AMissingDatabaseMakesItUnavailableNotAnError) {
  const WordNetLexicon lexicon("/nonexistent/wordnet");

  ASSERT_TRUE(lexicon.unavailable_reason().has_value());
  EXPECT_EQ(lexicon.unavailable_reason()->rfind("WordNet not installed", 0), 0u)
      << *lexicon.unavailable_reason();
  EXPECT_FALSE(lexicon.find_noun("cup").has_value());
  EXPECT_FALSE(lexicon.sense("00000000").has_value());
  EXPECT_TRUE(lexicon.object_scope().inside.empty());

  const NameResolution result = resolve_object_name("teacup", {{"mug", {"cup"}}}, lexicon);
  EXPECT_EQ(result.method, NameResolutionMethod::kNone);
  EXPECT_EQ(result.reason, *lexicon.unavailable_reason());
}

// The verbs only name tasks: a database without them still resolves objects.
TEST(WordNetLexicon, MissingVerbFilesLeaveTheNounsAvailable) {
  MiniWordNet wordnet = kitchen();
  const WordNetLexicon lexicon(wordnet.write());  // index.noun and data.noun alone
  EXPECT_FALSE(lexicon.unavailable_reason());
  EXPECT_TRUE(lexicon.find_noun("teacup"));
  EXPECT_FALSE(lexicon.find_verb("cup"));
  EXPECT_FALSE(lexicon.verb_sense(wordnet.id("cup"))) << "a noun offset is no verb sense";
}

// Debian's wordnet-base, as the server uses it.
class RealWordNet : public ::testing::Test {
 protected:
  static void SetUpTestSuite() {
    lexicon_ = new WordNetLexicon(WordNetLexicon::kDefaultDirectory);
    for (const auto& seed : seed_affordances()) known_.push_back({seed.name, seed.aliases});
  }
  static void TearDownTestSuite() {
    delete lexicon_;
    lexicon_ = nullptr;
  }
  void SetUp() override {
    if (lexicon_->unavailable_reason()) {
      GTEST_SKIP() << *lexicon_->unavailable_reason() << " - these tests need Debian's WordNet";
    }
  }
  static NameResolution resolve(const std::string& query) {
    return resolve_object_name(query, known_, *lexicon_);
  }

  static WordNetLexicon* lexicon_;
  static std::vector<KnownObject> known_;
};
WordNetLexicon* RealWordNet::lexicon_ = nullptr;
std::vector<KnownObject> RealWordNet::known_;

std::vector<std::string> lemmas_of(const NameResolution& result) {
  std::vector<std::string> lemmas;
  if (result.match) {
    for (const auto& step : result.match->path) lemmas.push_back(step.lemma);
  }
  return lemmas;
}

// "object/method/distance", or "none: reason": one string, so a failure shows the whole answer.
std::string summary(const NameResolution& result) {
  if (!result.match) return std::string(to_string(result.method)) + ": " + result.reason;
  return result.match->object + "/" + to_string(result.method) + "/" +
         std::to_string(result.match->distance);
}

TEST_F(RealWordNet, ATeacupIsACupWhichIsTheMugs) {
  const NameResolution result = resolve("teacup");
  EXPECT_EQ(summary(result), "mug/wordnet_hypernym/1");
  EXPECT_EQ(lemmas_of(result), (std::vector<std::string>{"teacup", "cup"}));
  ASSERT_TRUE(result.match.has_value());
  EXPECT_EQ(result.match->matched_name, "cup");
  ASSERT_EQ(result.match->path.size(), 2u);
  EXPECT_EQ(result.match->path[0].gloss, "a cup from which tea is drunk");
  EXPECT_EQ(result.match->path[1].gloss.rfind("a small open container", 0), 0u)
      << result.match->path[1].gloss;
  EXPECT_TRUE(result.alternatives.empty());
}

TEST_F(RealWordNet, NamesPeopleSayReachTheSeedObjects) {
  const std::vector<std::pair<std::string, std::string>> cases = {
      {"coffee cup", "mug/wordnet_hypernym/1"},
      {"Tea cups", "mug/wordnet_hypernym/1"},
      {"tennis ball", "ball/known/0"},
      {"basketball", "ball/wordnet_hypernym/1"},
      {"golf ball", "ball/wordnet_hypernym/1"},
      {"paring knife", "knife/wordnet_hypernym/1"},
      {"scalpel", "knife/wordnet_hypernym/2"},
      {"ballpoint", "pen/wordnet_synonym/0"},
      {"fountain pen", "pen/wordnet_hypernym/1"},
      {"highlighter", "pen/wordnet_hypernym/1"},
      {"wine glass", "glass/wordnet_hypernym/1"},
      {"tablespoon", "spoon/wordnet_hypernym/1"},
      {"skillet", "pan/wordnet_synonym/0"},
      {"sledgehammer", "hammer/wordnet_hypernym/1"},
      {"thermos", "bottle/wordnet_hypernym/3"},
      {"cellphone", "phone/wordnet_synonym/0"},
  };
  for (const auto& [query, expected] : cases) {
    EXPECT_EQ(summary(resolve(query)), expected) << query;
  }
  EXPECT_EQ(lemmas_of(resolve("coffee cup")), (std::vector<std::string>{"coffee cup", "cup"}));
  const NameResolution ballpoint = resolve("ballpoint");
  ASSERT_TRUE(ballpoint.match.has_value());
  EXPECT_EQ(ballpoint.match->matched_name, "ballpoint pen");
}

// The YCB objects' names as datasets write them, against the seed objects.
TEST_F(RealWordNet, DatasetCompoundNamesReachTheirHeadNoun) {
  const std::vector<std::pair<std::string, std::string>> cases = {
      {"sugar_box", "box/head_noun/1"},         {"cracker_box", "box/head_noun/1"},
      {"mustard_bottle", "bottle/head_noun/1"}, {"tomato_soup_can", "can/head_noun/1"},
      {"master_chef_can", "can/head_noun/1"},   {"large_marker", "pen/head_noun/1"},
      {"measuring cup", "mug/head_noun/1"},     {"wine bottle", "bottle/wordnet_hypernym/1"},
  };
  for (const auto& [query, expected] : cases) {
    EXPECT_EQ(summary(resolve(query)), expected) << query;
  }
  // WordNet's "wood block" is a woodcut, which would have reached the plate through "engraving".
  const NameResolution block = resolve("wood_block");
  EXPECT_EQ(block.method, NameResolutionMethod::kNone) << summary(block);
  EXPECT_NE(block.reason.find("no kind of 'block'"), std::string::npos) << block.reason;
  // Rare senses of a head do not match by accident: a bar stool is not a toilet ("can").
  EXPECT_EQ(resolve("bar stool").method, NameResolutionMethod::kNone)
      << summary(resolve("bar stool"));
}

TEST_F(RealWordNet, NothingNearIsSaidSo) {
  // A flagon is a vessel, a container, an instrumentality, an artifact: no seed object on the way.
  for (const char* query : {"flagon", "happiness", "fruit", "chisel"}) {
    const NameResolution result = resolve(query);
    EXPECT_EQ(result.method, NameResolutionMethod::kNone) << query << ": " << summary(result);
    EXPECT_EQ(result.reason.rfind("no known object within 4 hypernym steps", 0), 0u)
        << result.reason;
  }
  EXPECT_EQ(summary(resolve("blorftwidget")), "none: 'blorftwidget' is not a noun in the lexicon");
}

TEST_F(RealWordNet, PeopleAndMessagesAreNotObjects) {
  // "peach" is also a person ("dish"), "cablegram" a message ("cable"): both stay unmatched.
  EXPECT_EQ(resolve("peach").method, NameResolutionMethod::kNone) << summary(resolve("peach"));
  EXPECT_EQ(resolve("cablegram").method, NameResolutionMethod::kNone);
}

TEST_F(RealWordNet, AnswersAlikeFromManyThreadsWithATinyCache) {
  const std::vector<std::string> queries = {"teacup", "paring knife", "basketball", "ballpoint",
                                            "flagon", "happiness",    "thermos",    "scalpel"};
  std::vector<std::string> expected;
  for (const auto& query : queries) expected.push_back(summary(resolve(query)));

  const WordNetLexicon small(WordNetLexicon::kDefaultDirectory, 8);
  std::vector<std::vector<std::string>> answers(4);
  std::vector<std::thread> threads;
  for (auto& answer : answers) {
    threads.emplace_back([&] {
      for (int round = 0; round < 10; ++round) {
        for (const auto& query : queries) {
          answer.push_back(summary(resolve_object_name(query, known_, small)));
        }
      }
    });
  }
  for (auto& thread : threads) thread.join();
  for (const auto& answer : answers) {
    ASSERT_EQ(answer.size(), 10 * queries.size());
    for (std::size_t i = 0; i < answer.size(); ++i) {
      EXPECT_EQ(answer[i], expected[i % queries.size()]);
    }
  }
}

// The verbs, read from data.verb by the same reader: inflections through verb.exc and the
// suffix rules, hypernyms as verb pointers, and the tasks the brief names reached through them.
TEST_F(RealWordNet, VerbsReachTheTasksOfTheRuleVerbs) {
  const auto drank = lexicon_->find_verb("drank");
  ASSERT_TRUE(drank);
  EXPECT_EQ(drank->lemma, "drink");
  ASSERT_TRUE(lexicon_->find_verb("decanted"));
  EXPECT_EQ(lexicon_->find_verb("decanted")->lemma, "decant");
  EXPECT_EQ(lexicon_->find_verb("carving")->lemma, "carve");
  const auto sip = lexicon_->verb_sense(lexicon_->find_verb("sip")->sense_ids.front());
  ASSERT_TRUE(sip);
  ASSERT_FALSE(sip->hypernyms.empty());
  const auto up = lexicon_->verb_sense(sip->hypernyms.front());
  ASSERT_TRUE(up);
  EXPECT_EQ(up->lemmas.front(), "drink");
  EXPECT_FALSE(lexicon_->sense(sip->id) && lexicon_->sense(sip->id)->lemmas == sip->lemmas)
      << "verb and noun offsets are apart";

  const std::vector<std::pair<std::string, std::string>> expected = {
      {"decant", "pour"},  {"sip", "drink"},    {"gulp", "drink"},    {"guzzle", "drink"},
      {"slice", "cut"},    {"carve", "cut"},    {"dice", "cut"},      {"deliver", "hand"},
      {"dribble", "pour"}, {"suspend", "hang"}, {"scribble", "write"}};
  for (const auto& [word, verb] : expected) {
    const auto found = resolve_task_verb(word, *lexicon_);
    ASSERT_TRUE(found) << word;
    EXPECT_EQ(found->verb, verb) << word << ": " << describe(*found);
  }
  EXPECT_EQ(describe(*resolve_task_verb("decant", *lexicon_)),
            "decant -> pour (a WordNet synonym)");
  EXPECT_EQ(describe(*resolve_task_verb("sip", *lexicon_)),
            "sip -> drink (WordNet: a way to 'drink', 1 step)");
  // Too general or too far: no task rather than a wrong one.
  for (const char* word : {"empty", "think", "exist", "tip"}) {
    const auto found = resolve_task_verb(word, *lexicon_);
    EXPECT_FALSE(found) << word << ": " << describe(*found);
  }
}

}  // namespace
}  // namespace grasp
