#include "object_lookup.h"

#include "name_key.h"

namespace grasp {
namespace {

// The database's names, each word one indexed lookup.
class RepositoryNames : public KnownNames {
 public:
  explicit RepositoryNames(const AffordanceRepository& affordances) : affordances_(affordances) {}

  std::optional<KnownName> find(std::string_view word) const override {
    auto match = affordances_.find_name(word);
    if (!match) return std::nullopt;
    return KnownName{std::move(match->object), std::move(match->matched)};
  }

 private:
  const AffordanceRepository& affordances_;
};

// The resolver's kKnown is a name the database knows under another spelling: an alias to a client.
ObjectMatch match_of(NameResolutionMethod method) {
  switch (method) {
    case NameResolutionMethod::kKnown:
      return ObjectMatch::kAlias;
    case NameResolutionMethod::kWordNetSynonym:
      return ObjectMatch::kWordNetSynonym;
    case NameResolutionMethod::kWordNetHypernym:
      return ObjectMatch::kWordNetHypernym;
    case NameResolutionMethod::kHeadNoun:
      return ObjectMatch::kHeadNoun;
    case NameResolutionMethod::kNone:
      break;
  }
  return ObjectMatch::kNone;
}

}  // namespace

const char* to_string(ObjectMatch match) {
  switch (match) {
    case ObjectMatch::kName:
      return "name";
    case ObjectMatch::kAlias:
      return "alias";
    case ObjectMatch::kWordNetSynonym:
      return "wordnet_synonym";
    case ObjectMatch::kWordNetHypernym:
      return "wordnet_hypernym";
    case ObjectMatch::kHeadNoun:
      return "head_noun";
    case ObjectMatch::kNone:
      break;
  }
  return "none";
}

std::pair<ObjectResolution, std::optional<ObjectAffordance>> ObjectLookup::resolve(
    const std::string& query, bool through_lexicon) const {
  check_name(query, "object");
  ObjectResolution resolution;
  resolution.query = query;
  std::optional<ObjectAffordance> object;
  if (query.empty()) {
    resolution.reason = "no object given";
    return {resolution, object};
  }
  object = affordances_.find(query);
  if (object) {
    resolution.method =
        name_key(object->name) == name_key(query) ? ObjectMatch::kName : ObjectMatch::kAlias;
    resolution.reason = "'" + query + "' is " +
                        (resolution.method == ObjectMatch::kName ? "" : "an alias of ") +
                        "a known object";
  } else {
    // Without a lexicon a compound still resolves through a known head noun.
    static const NoLexicon kNone;
    const Lexicon* lexicon = through_lexicon ? lexicon_.get() : nullptr;
    const NameResolution found =
        resolve_object_name(query, RepositoryNames(affordances_), lexicon ? *lexicon : kNone);
    resolution.method = match_of(found.method);
    resolution.reason = lexicon || found.match
                            ? found.reason
                            : "unknown object '" + query + "' (no lexicon to look it up in)";
    if (found.match) {
      object = affordances_.find(found.match->object);
      resolution.distance = found.match->distance;
      for (const auto& step : found.match->path) resolution.path.push_back(step.lemma);
      for (const auto& other : found.alternatives) resolution.alternatives.push_back(other.object);
    }
  }
  if (object) {
    resolution.known = true;
    resolution.name = object->name;
  } else {
    resolution.method = ObjectMatch::kNone;
  }
  return {resolution, object};
}

}  // namespace grasp
