#include "instruction_rules.h"

#include <algorithm>
#include <map>
#include <set>
#include <string>

namespace grasp::instruction_rules {
namespace {

using Words = std::set<std::string_view>;

bool in(const Words& words, std::string_view word) { return words.count(word) > 0; }

}  // namespace

// One verb a line: base form, task, the held arguments, whether it takes hold, whether it gives,
// whether its direct object is the contents, and the tool the verb names.
// A verb of taking (pick, grab) names no task: the task is what is done with the object next.
const std::vector<VerbRule>& verb_rules() {
  static const std::vector<VerbRule> kRules = {
      // Taking hold, moving, holding: the direct object is what the hand holds.
      {"pick", "", {"dobj"}, true, false},
      {"grab", "", {"dobj"}, true, true},
      {"take", "", {"dobj"}, true, false},
      {"grasp", "", {"dobj"}, true, false},
      {"hold", "", {"dobj"}, true, false},
      {"lift", "", {"dobj"}, true, false},
      {"get", "", {"dobj"}, true, true},
      {"fetch", "", {"dobj"}, true, true},
      {"bring", "", {"dobj"}, true, true},
      {"carry", "", {"dobj"}, true, false},
      {"move", "", {"dobj"}, true, false},
      {"put", "", {"dobj"}, true, false},
      {"place", "", {"dobj"}, true, false},
      {"set", "", {"dobj"}, true, false},
      {"use", "", {"dobj"}, true, false},
      {"pull", "", {"dobj"}, true, false},
      {"push", "", {"dobj"}, true, false},
      // Giving: the task is hand_over, with or without a recipient.
      {"hand", "hand_over", {"dobj"}, true, true},
      {"give", "hand_over", {"dobj"}, true, true},
      {"pass", "hand_over", {"dobj"}, true, true},
      {"offer", "hand_over", {"dobj"}, true, true},
      // Tasks: the held object is the source, the instrument or the direct object.
      {"pour", "pour", {"from", "out of", "dobj"}, false, false, true},
      {"fill", "pour", {"from", "out of"}, false, false, true},
      {"empty", "pour", {"dobj", "from", "out of"}, false, false},
      {"drink", "drink", {"from", "out of", "dobj"}, false, false, true},
      {"sip", "drink", {"from", "out of", "dobj"}, false, false, true},
      {"cut", "cut", {"with", "using", "dobj"}, false, false},
      {"slice", "cut", {"with", "using", "dobj"}, false, false},
      {"chop", "cut", {"with", "using", "dobj"}, false, false},
      {"trim", "cut", {"with", "using", "dobj"}, false, false},
      {"hang", "hang", {"dobj"}, false, false},
      {"write", "write", {"with", "using"}, false, false},
      {"sign", "write", {"with", "using"}, false, false},
      {"draw", "write", {"with", "using"}, false, false},
      {"stir", "stir", {"with", "using"}, false, false},
      {"mix", "stir", {"with", "using"}, false, false},
      {"eat", "eat", {"with", "using"}, false, false},
      {"scoop", "scoop", {"with", "using"}, false, false, true},
      {"open", "open", {"dobj", "with"}, false, false},
      {"unscrew", "open", {"dobj", "with"}, false, false},
      {"twist", "open", {"dobj"}, false, false},
      {"turn", "open", {"dobj"}, false, false},
      {"throw", "throw", {"dobj"}, false, false},
      {"toss", "throw", {"dobj"}, false, false},
      {"wipe", "wipe", {"with", "using"}, false, false},
      {"clean", "wipe", {"with", "using"}, false, false},
      {"scrub", "wipe", {"with", "using"}, false, false},
      {"hammer", "hammer", {"with", "using"}, false, false, false, "hammer"},
      {"drive", "hammer", {"with", "using"}, false, false},
      {"nail", "hammer", {"with", "using"}, false, false},
      {"tighten", "screw", {"with", "using"}, false, false},
      {"loosen", "screw", {"with", "using"}, false, false},
      {"screw", "screw", {"with", "using"}, false, false},
      {"spray", "spray", {"with", "using", "from"}, false, false, true},
      {"call", "call", {"on", "with", "using"}, false, false},
      {"phone", "call", {"with", "using"}, false, false, false, "phone"},
      {"flip", "flip", {"with", "using"}, false, false},
      {"squeeze", "squeeze", {"dobj"}, false, false},
      {"shake", "shake", {"dobj"}, false, false},
      {"peel", "peel", {"dobj"}, false, false},
  };
  return kRules;
}

const VerbRule* find_verb(std::string_view verb) {
  static const std::map<std::string_view, const VerbRule*> kByVerb = [] {
    std::map<std::string_view, const VerbRule*> out;
    for (const VerbRule& rule : verb_rules()) out.emplace(rule.verb, &rule);
    return out;
  }();
  auto it = kByVerb.find(verb);
  return it == kByVerb.end() ? nullptr : it->second;
}

bool lexicon_may_reach(std::string_view verb) {
  static const Words kTooGeneral = {"turn",  "draw", "drive", "call", "phone", "open", "twist",
                                    "offer", "give", "pass",  "sign", "flip",  "fill", "mix"};
  return !in(kTooGeneral, verb);
}

bool is_light_verb(std::string_view verb) { return verb == "take" || verb == "have"; }

std::string_view irregular_base(std::string_view word) {
  static const std::map<std::string_view, std::string_view> kIrregular = {
      {"drank", "drink"},  {"drunk", "drink"}, {"hung", "hang"},     {"threw", "throw"},
      {"thrown", "throw"}, {"wrote", "write"}, {"written", "write"}, {"took", "take"},
      {"taken", "take"},   {"gave", "give"},   {"given", "give"},    {"brought", "bring"},
      {"held", "hold"},    {"got", "get"},     {"gotten", "get"},    {"ate", "eat"},
      {"eaten", "eat"},    {"drove", "drive"}, {"driven", "drive"},  {"drew", "draw"},
      {"drawn", "draw"},   {"shook", "shake"}, {"shaken", "shake"},  {"mixed", "mix"},
  };
  auto it = kIrregular.find(word);
  return it == kIrregular.end() ? std::string_view() : it->second;
}

bool is_determiner(std::string_view word) {
  static const Words kWords = {
      "the",   "a",    "an",    "this",  "that",  "these", "those",   "my",     "your",
      "his",   "her",  "its",   "our",   "their", "some",  "any",     "one",    "two",
      "three", "four", "five",  "all",   "each",  "every", "another", "other",  "both",
      "few",   "more", "much",  "many",  "no",    "which", "what",    "whose",  "several",
      "bit",   "lot",  "piece", "slice", "sip",   "drop",  "pair",    "couple",
  };
  return in(kWords, word);
}

bool is_preposition(std::string_view word) {
  static const Words kWords = {
      "from",  "into",   "in",      "on",      "onto",    "to",     "with",    "using",
      "by",    "of",     "under",   "over",    "at",      "off",    "for",     "inside",
      "near",  "beside", "behind",  "toward",  "towards", "across", "through", "around",
      "above", "below",  "against", "between", "upon",    "within", "along",   "out",
  };
  return in(kWords, word);
}

std::string_view two_word_preposition(std::string_view first, std::string_view second) {
  static const std::map<std::pair<std::string_view, std::string_view>, std::string_view> kPairs = {
      {{"out", "of"}, "out of"},     {{"next", "to"}, "next to"},
      {{"close", "to"}, "close to"}, {{"instead", "of"}, "instead of"},
      {{"on", "top"}, "on"},         {{"in", "front"}, "in front of"},
  };
  auto it = kPairs.find({first, second});
  return it == kPairs.end() ? std::string_view() : it->second;
}

bool is_boundary(std::string_view word) {
  static const Words kWords = {"and",     "then",  "or",     "but",   "so",     "that",
                               "which",   "while", "before", "after", "when",   "until",
                               "because", "if",    "once",   "as",    "without"};
  return in(kWords, word);
}

bool is_filler(std::string_view word) {
  static const Words kWords = {
      "please", "kindly",   "could",  "would",     "will",   "should",  "shall",  "might",
      "must",   "you",      "i",      "we",        "let",    "lets",    "robot",  "want",
      "wanna",  "need",     "like",   "go",        "just",   "now",     "also",   "again",
      "here",   "there",    "gently", "carefully", "slowly", "quickly", "softly", "be",
      "able",   "try",      "do",     "some",      "hey",    "ok",      "okay",   "thanks",
      "thank",  "very",     "really", "it's",      "is",     "are",     "am",     "not",
      "don't",  "yourself", "i'm",    "i'd",       "i'll",   "we'll",   "you'll",
  };
  return in(kWords, word);
}

bool is_particle(std::string_view word) {
  static const Words kWords = {"up", "down", "away", "back", "open", "apart", "aside"};
  return in(kWords, word);
}

bool is_recipient(std::string_view word) {
  static const Words kWords = {"me", "us", "him", "her", "them"};
  return in(kWords, word);
}

bool is_pronoun(std::string_view word) {
  static const Words kWords = {"it", "this", "that", "them", "these", "those", "one"};
  return in(kWords, word);
}

bool is_part(std::string_view word) {
  static const Words kWords = {"handle", "handles", "blade", "tip",    "rim",   "edge",
                               "spout",  "neck",    "base",  "bottom", "top",   "side",
                               "end",    "stem",    "body",  "grip",   "shaft", "head"};
  return in(kWords, word);
}

bool is_goal(std::string_view preposition) {
  static const Words kWords = {"into",   "in",     "on",     "onto",    "to",          "at",
                               "over",   "under",  "inside", "next to", "close to",    "near",
                               "beside", "behind", "toward", "towards", "in front of", "against",
                               "for",    "upon",   "above",  "below",   "between"};
  return in(kWords, preposition);
}

}  // namespace grasp::instruction_rules
