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

}  // namespace

std::pair<ObjectResolution, std::optional<ObjectAffordance>> ObjectLookup::resolve(
    const std::string& query) const {
  check_name_length(query, "object");
  ObjectResolution resolution;
  resolution.query = query;
  std::optional<ObjectAffordance> object;
  if (query.empty()) {
    resolution.reason = "no object given";
    return {resolution, object};
  }
  object = affordances_.find(query);
  if (object) {
    resolution.method = name_key(object->name) == name_key(query) ? "name" : "alias";
    resolution.reason = "'" + query + "' is " +
                        (resolution.method == "name" ? "" : "an alias of ") + "a known object";
  } else {
    // Without a lexicon a compound still resolves through a known head noun.
    static const NoLexicon kNone;
    const NameResolution found =
        resolve_object_name(query, RepositoryNames(affordances_), lexicon_ ? *lexicon_ : kNone);
    resolution.method = to_string(found.method);
    resolution.reason = lexicon_ || found.match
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
    resolution.method = "none";
  }
  return {resolution, object};
}

}  // namespace grasp
