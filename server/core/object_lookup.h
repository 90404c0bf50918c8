#pragma once

#include <memory>
#include <optional>
#include <string>
#include <utility>
#include <vector>

#include "affordance.h"
#include "affordance_repository.h"
#include "object_name_resolver.h"

namespace grasp {

// How a query reached a database object.
enum class ObjectMatch {
  kName,             // it is the object's name (by name_key)
  kAlias,            // it is one of the object's aliases
  kWordNetSynonym,   // a lemma of one of its senses is a known name
  kWordNetHypernym,  // a sense it is a kind of has a known name
  kHeadNoun,         // a compound reached through its last words ("mustard bottle" -> bottle)
  kNone,             // nothing known; `reason` says why
};

// "name", "alias", "wordnet_synonym", "wordnet_hypernym", "head_noun", "none": the API's words.
const char* to_string(ObjectMatch match);

struct ObjectResolution {
  std::string query;
  std::optional<std::string> name;  // the database object the query resolved to
  bool known = false;
  ObjectMatch method = ObjectMatch::kNone;
  std::vector<std::string> path;          // WordNet words from the query to the known name
  int distance = 0;                       // hypernym steps taken
  std::vector<std::string> alternatives;  // objects as near as `name`
  std::string reason;
};

// Finds the object a name stands for: by name or alias in the database, else through the
// lexicon (when given) or a known head noun.
class ObjectLookup {
 public:
  explicit ObjectLookup(const AffordanceRepository& affordances,
                        std::shared_ptr<const Lexicon> lexicon = nullptr)
      : affordances_(affordances), lexicon_(std::move(lexicon)) {}

  // Not an error when the name resolves to nothing: the resolution says so. invalid_input when
  // it is longer than kMaxNameBytes.
  // With `through_lexicon` false, the lexicon is not read (names, aliases and known head nouns
  // only), as when there is none.
  std::pair<ObjectResolution, std::optional<ObjectAffordance>> resolve(
      const std::string& query, bool through_lexicon = true) const;
  // The lexicon it resolves names through; nullptr when there is none. The instruction parser
  // reads the verbs it does not know from it too.
  const Lexicon* lexicon() const { return lexicon_.get(); }

 private:
  const AffordanceRepository& affordances_;
  std::shared_ptr<const Lexicon> lexicon_;
};

}  // namespace grasp
