#pragma once

#include <optional>
#include <string>
#include <string_view>
#include <vector>

namespace grasp {

// One noun sense (a WordNet synset): the words that name it and the senses it is a kind of.
struct LexicalSense {
  std::string id;                   // stable within one lexicon (WordNet: the data.noun offset)
  std::vector<std::string> lemmas;  // in the lexicon's order, spaces between words ("coffee cup")
  std::string gloss;
  std::vector<std::string> hypernyms;  // ids of the senses this is a kind or an instance of
};

// A word as the lexicon knows it: its base form and its noun senses, most frequent first.
struct LexicalEntry {
  std::string lemma;  // the form found ("teacups" -> "teacup"), spaces between words
  std::vector<std::string> sense_ids;
};

// Where in a lexicon things a hand can hold live: a matched sense must descend from one of
// `inside` (unless it is empty) and from none of `outside`.
struct ObjectScope {
  std::vector<std::string> inside;   // WordNet: physical_entity
  std::vector<std::string> outside;  // WordNet: living_thing (people, animals, plants)
};

// What the resolver needs from a dictionary such as WordNet. Implementations are thread-safe.
class Lexicon {
 public:
  virtual ~Lexicon() = default;

  // Why the lexicon cannot answer ("WordNet not installed: ..."); nullopt when it can.
  virtual std::optional<std::string> unavailable_reason() const = 0;
  // The noun entry for a name as people write it ("Coffee cups"); nullopt if there is none.
  virtual std::optional<LexicalEntry> find_noun(std::string_view word) const = 0;
  // The sense with this id; nullopt if there is none.
  virtual std::optional<LexicalSense> sense(std::string_view id) const = 0;
  // The senses that bound what may be matched; empty lists when the lexicon has none.
  virtual ObjectScope object_scope() const = 0;
  // The verb entry for a word as written, inflected or not ("decanted"); nullopt if there is none
  // (and always for a lexicon of nouns alone). Verb senses have ids of their own: look them up with
  // verb_sense, whose hypernyms are verb senses ("sip" is a way to "drink").
  virtual std::optional<LexicalEntry> find_verb(std::string_view) const { return std::nullopt; }
  virtual std::optional<LexicalSense> verb_sense(std::string_view) const { return std::nullopt; }
};

// The lexicon of a server that has none: every dictionary step says so.
class NoLexicon : public Lexicon {
 public:
  std::optional<std::string> unavailable_reason() const override {
    return "no lexicon to look it up in";
  }
  std::optional<LexicalEntry> find_noun(std::string_view) const override { return std::nullopt; }
  std::optional<LexicalSense> sense(std::string_view) const override { return std::nullopt; }
  ObjectScope object_scope() const override { return {}; }
};

// An object of the affordance database as the resolver sees it.
struct KnownObject {
  std::string name;
  std::vector<std::string> aliases;
};

// A name or alias the database knows, and the object it names.
struct KnownName {
  std::string object;  // the object's name ("mug")
  std::string name;    // the name or alias that matched, as stored ("cup")
};

// The known names, asked one word at a time, so that a resolution costs one lookup per word it
// tries (the query, then each lemma on the way up), not a read of every object. Implementations
// are thread-safe.
class KnownNames {
 public:
  virtual ~KnownNames() = default;
  // The object with a name or alias whose name_key() is name_key(word); nullopt if none.
  virtual std::optional<KnownName> find(std::string_view word) const = 0;
};

enum class NameResolutionMethod {
  kKnown,            // the query is itself a known name or alias (by name_key)
  kWordNetSynonym,   // a lemma of one of the query's own senses is a known name (distance 0)
  kWordNetHypernym,  // a sense the query's sense is a kind of has a known name (distance >= 1)
  kHeadNoun,  // a compound reached through its last words ("mustard bottle" -> bottle), known or
              // through the dictionary; distance counts the step to the head (>= 1)
  kNone,      // nothing known within the limit; `reason` says why
};

// "known", "wordnet_synonym", "wordnet_hypernym", "head_noun", "none".
const char* to_string(NameResolutionMethod method);

// One sense along the path, from the query's own sense up to the matched one.
struct ResolutionStep {
  std::string lemma;  // the word for this sense on the path: the query's, an intermediate
                      // sense's first lemma, or the known name at the end
  std::vector<std::string> lemmas;  // all lemmas of the sense
  std::string gloss;
  std::string sense_id;
};

// A known object reached by the resolution.
struct ResolvedObject {
  std::string object;        // the object's name in the database ("mug")
  std::string matched_name;  // the name or alias that matched, as stored ("cup")
  std::vector<ResolutionStep> path;
  int distance = 0;  // hypernym steps: path.size() - 1
};

struct NameResolution {
  std::string query;
  NameResolutionMethod method = NameResolutionMethod::kNone;
  std::optional<ResolvedObject> match;  // set unless method is kNone
  // Other objects exactly as near as `match`, in tie-break order; the caller should say so.
  std::vector<ResolvedObject> alternatives;
  std::string reason;  // one line a person can read, for every outcome
};

struct NameResolverOptions {
  int max_distance = 4;  // hypernym steps; beyond that the nearest known object is too general
};

// Resolves a name the database does not know to the nearest known object, upward only: the
// query's senses (distance 0: a synonym is a known name), then the senses they are a kind of, one
// hypernym step at a time, up to max_distance. Never downward: "fruit" does not become "apple",
// because a fruit need not be held like one. A matched sense must lie in the lexicon's
// object_scope(), so neither "cablegram" (a message) reaches the rope alias "cable" nor "peach"
// (also a person) the plate alias "dish". Known names are matched as words, not senses: a
// homonym still matches ("saloon" -> bar -> the handle), which the path's glosses show. Ties at the
// nearest distance are broken by the query's sense order (most frequent first), then object name;
// the others are returned as alternatives. A name of several words (spaces, underscores or
// hyphens: "tomato_soup_can") is a compound: the dictionary's sense of the whole is taken only
// when it is a kind of the last word, its head noun ("coffee cup" -> cup); otherwise the head with
// its modifiers as qualifiers, longest first ("soup can", then "can"), as a known name and then
// through the dictionary; a whole-word sense of another kind ("wood block" read as "woodblock", a
// woodcut) is refused and said so. Known names of parts work without a lexicon.
// Pure: all I/O is behind the Lexicon and KnownNames.
NameResolution resolve_object_name(std::string_view query, const KnownNames& known,
                                   const Lexicon& lexicon, const NameResolverOptions& options = {});

// The same over a list, indexed once per call; where two entries share a key the first wins.
NameResolution resolve_object_name(std::string_view query, const std::vector<KnownObject>& known,
                                   const Lexicon& lexicon, const NameResolverOptions& options = {});

}  // namespace grasp
