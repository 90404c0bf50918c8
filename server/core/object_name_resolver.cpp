#include "object_name_resolver.h"

#include <algorithm>
#include <cstddef>
#include <deque>
#include <unordered_map>
#include <unordered_set>
#include <utility>

#include "grasp_taxonomy.h"

namespace grasp {
namespace {

constexpr std::size_t kMaxAncestors = 1000;

// name_key -> the object and the name or alias that has it; the first writer of a key wins.
class IndexedNames : public KnownNames {
 public:
  explicit IndexedNames(const std::vector<KnownObject>& known) {
    for (const auto& object : known) {
      if (auto key = name_key(object.name); !key.empty()) {
        index_.emplace(std::move(key), KnownName{object.name, object.name});
      }
      for (const auto& alias : object.aliases) {
        if (auto key = name_key(alias); !key.empty()) {
          index_.emplace(std::move(key), KnownName{object.name, alias});
        }
      }
    }
  }

  std::optional<KnownName> find(std::string_view word) const override {
    auto it = index_.find(name_key(word));
    if (it == index_.end()) return std::nullopt;
    return it->second;
  }

 private:
  std::unordered_map<std::string, KnownName> index_;
};

// A sense reached by the upward walk; `parent` indexes the node it was reached from.
struct Node {
  LexicalSense sense;
  int parent = -1;
  int root = 0;  // the query's sense it started from, in sense order
  int depth = 0;
};

struct Candidate {
  int node = 0;
  std::string lemma;  // the lemma that matched
  KnownName known;
};

// Whether a sense lies in the lexicon's object scope, memoized for one resolution.
class ScopeCheck {
 public:
  explicit ScopeCheck(const Lexicon& lexicon) : lexicon_(lexicon), scope_(lexicon.object_scope()) {}

  bool holds(const LexicalSense& sense) {
    if (scope_.inside.empty() && scope_.outside.empty()) return true;
    if (auto it = memo_.find(sense.id); it != memo_.end()) return it->second;
    // Every ancestor, not just the first path up: WordNet senses may have several hypernyms.
    // WordNet's have under 50; a lexicon with far more is broken, and its sense is not matched.
    std::unordered_set<std::string> ancestors{sense.id};
    std::deque<std::string> queue(sense.hypernyms.begin(), sense.hypernyms.end());
    while (!queue.empty()) {
      if (ancestors.size() > kMaxAncestors) return memo_[sense.id] = false;
      std::string id = std::move(queue.front());
      queue.pop_front();
      if (!ancestors.insert(id).second) continue;
      if (auto parent = lexicon_.sense(id)) {
        queue.insert(queue.end(), parent->hypernyms.begin(), parent->hypernyms.end());
      }
    }
    auto any_of = [&ancestors](const std::vector<std::string>& roots) {
      return std::any_of(roots.begin(), roots.end(), [&ancestors](const std::string& root) {
        return ancestors.count(root) > 0;
      });
    };
    const bool in_scope =
        (scope_.inside.empty() || any_of(scope_.inside)) && !any_of(scope_.outside);
    memo_[sense.id] = in_scope;
    return in_scope;
  }

 private:
  const Lexicon& lexicon_;
  ObjectScope scope_;
  std::unordered_map<std::string, bool> memo_;
};

bool same_word(std::string_view a, std::string_view b) { return name_key(a) == name_key(b); }

std::vector<ResolutionStep> path_to(const std::vector<Node>& nodes, const Candidate& candidate,
                                    const std::string& query_lemma) {
  std::vector<ResolutionStep> path;
  for (int i = candidate.node; i >= 0; i = nodes[static_cast<std::size_t>(i)].parent) {
    const LexicalSense& sense = nodes[static_cast<std::size_t>(i)].sense;
    ResolutionStep step;
    if (i == candidate.node) {
      step.lemma = candidate.lemma;
    } else {
      step.lemma = sense.lemmas.empty() ? sense.id : sense.lemmas.front();
      if (nodes[static_cast<std::size_t>(i)].parent < 0) {
        for (const auto& lemma : sense.lemmas) {
          if (same_word(lemma, query_lemma)) step.lemma = lemma;
        }
      }
    }
    step.lemmas = sense.lemmas;
    step.gloss = sense.gloss;
    step.sense_id = sense.id;
    path.push_back(std::move(step));
  }
  std::reverse(path.begin(), path.end());
  return path;
}

std::string quoted(std::string_view text) { return "'" + std::string(text) + "'"; }

std::string describe(const ResolvedObject& resolved) {
  std::string text;
  for (const auto& step : resolved.path) {
    if (!text.empty()) text += " -> ";
    text += step.lemma;
  }
  return text;
}

std::string steps(int distance) {
  return std::to_string(distance) + (distance == 1 ? " hypernym step" : " hypernym steps");
}

NameResolution nothing(std::string_view query, std::string reason) {
  NameResolution result;
  result.query = std::string(query);
  result.method = NameResolutionMethod::kNone;
  result.reason = std::move(reason);
  return result;
}

}  // namespace

const char* to_string(NameResolutionMethod method) {
  switch (method) {
    case NameResolutionMethod::kKnown:
      return "known";
    case NameResolutionMethod::kWordNetSynonym:
      return "wordnet_synonym";
    case NameResolutionMethod::kWordNetHypernym:
      return "wordnet_hypernym";
    case NameResolutionMethod::kHeadNoun:
      return "head_noun";
    case NameResolutionMethod::kNone:
      return "none";
  }
  return "none";
}

NameResolution resolve_object_name(std::string_view query, const std::vector<KnownObject>& known,
                                   const Lexicon& lexicon, const NameResolverOptions& options) {
  return resolve_object_name(query, IndexedNames(known), lexicon, options);
}

namespace {

// The breadth-first walk up from a query's senses: every node reached, and the known names met
// on the first level that has any (or none, `max_distance` levels up).
struct Walk {
  std::vector<Node> nodes;
  std::vector<Candidate> candidates;
  int depth = 0;
};

// The known names the senses of one level carry, in scope, the first hit per object only.
std::vector<Candidate> known_on_level(const Walk& walk, const std::vector<int>& level,
                                      const KnownNames& known, ScopeCheck& in_scope) {
  // Nodes of a level come in order of their root sense, so the first hit per object is its best.
  std::vector<Candidate> candidates;
  std::unordered_set<std::string> objects;
  for (int n : level) {
    const LexicalSense& sense = walk.nodes[static_cast<std::size_t>(n)].sense;
    for (const auto& lemma : sense.lemmas) {
      auto found = known.find(lemma);
      if (!found || objects.count(found->object) > 0) continue;
      if (!in_scope.holds(sense)) break;
      objects.insert(found->object);
      candidates.push_back(Candidate{n, lemma, std::move(*found)});
    }
  }
  return candidates;
}

// The unvisited hypernyms of a level's nodes, added to the walk as the next level.
std::vector<int> next_level(Walk& walk, const std::vector<int>& level, const Lexicon& lexicon,
                            std::unordered_set<std::string>& visited) {
  std::vector<int> next;
  for (int n : level) {
    // Copied: push_back below may reallocate `nodes`.
    const std::vector<std::string> hypernyms =
        walk.nodes[static_cast<std::size_t>(n)].sense.hypernyms;
    const int root = walk.nodes[static_cast<std::size_t>(n)].root;
    for (const auto& id : hypernyms) {
      if (!visited.insert(id).second) continue;
      auto sense = lexicon.sense(id);
      if (!sense) continue;
      next.push_back(static_cast<int>(walk.nodes.size()));
      walk.nodes.push_back(Node{std::move(*sense), n, root, walk.depth});
    }
  }
  return next;
}

// The walk from the entry's first `tried` senses, candidates sorted by root sense, then object.
Walk walk_up(const LexicalEntry& entry, std::size_t tried, const KnownNames& known,
             const Lexicon& lexicon, int max_distance) {
  Walk walk;
  std::unordered_set<std::string> visited;
  std::vector<int> level;
  for (std::size_t i = 0; i < tried; ++i) {
    auto sense = lexicon.sense(entry.sense_ids[i]);
    if (!sense || !visited.insert(sense->id).second) continue;
    level.push_back(static_cast<int>(walk.nodes.size()));
    walk.nodes.push_back(Node{std::move(*sense), -1, static_cast<int>(i), 0});
  }
  ScopeCheck in_scope(lexicon);
  while (!level.empty()) {
    walk.candidates = known_on_level(walk, level, known, in_scope);
    if (!walk.candidates.empty() || walk.depth == max_distance) break;
    ++walk.depth;
    level = next_level(walk, level, lexicon, visited);
  }
  const std::vector<Node>& nodes = walk.nodes;
  std::stable_sort(walk.candidates.begin(), walk.candidates.end(),
                   [&nodes](const Candidate& a, const Candidate& b) {
                     const int ra = nodes[static_cast<std::size_t>(a.node)].root;
                     const int rb = nodes[static_cast<std::size_t>(b.node)].root;
                     if (ra != rb) return ra < rb;
                     return a.known.object < b.known.object;
                   });
  return walk;
}

// Why the walk's match answers the query: a synonym, or the hypernym path; then its equals.
std::string reason_for(std::string_view query, const LexicalEntry& entry,
                       const NameResolution& result, int depth) {
  const ResolvedObject& match = *result.match;
  std::string reason;
  if (depth == 0 && same_word(entry.lemma, match.path.back().lemma)) {
    reason = quoted(query) + " is WordNet's " + quoted(entry.lemma);
  } else if (depth == 0) {
    reason = quoted(entry.lemma) + " has the synonym " + quoted(match.path.back().lemma);
  } else {
    reason = describe(match) + " (" + steps(depth) + ")";
  }
  reason += ", a known name of " + quoted(match.object);
  if (!result.alternatives.empty()) {
    reason += "; equally near:";
    for (std::size_t i = 0; i < result.alternatives.size(); ++i) {
      const auto& other = result.alternatives[i];
      reason += (i == 0 ? " " : ", ") + quoted(other.object) + " (" + describe(other) + ")";
    }
  }
  return reason;
}

// The query through the dictionary alone: its senses (the first `senses`; 0: all), then the
// senses they are kinds of.
NameResolution by_dictionary(std::string_view query, const KnownNames& known,
                             const Lexicon& lexicon, const NameResolverOptions& options,
                             std::size_t senses_tried = 0) {
  if (auto why = lexicon.unavailable_reason()) return nothing(query, *why);
  const auto entry = lexicon.find_noun(query);
  if (!entry || entry->sense_ids.empty()) {
    return nothing(query, quoted(query) + " is not a noun in the lexicon");
  }
  const std::size_t senses = entry->sense_ids.size();
  const std::size_t tried = senses_tried == 0 ? senses : std::min(senses_tried, senses);
  const Walk walk = walk_up(*entry, tried, known, lexicon, options.max_distance);
  if (walk.candidates.empty()) {
    return nothing(query, "no known object within " + steps(options.max_distance) + " of the " +
                              std::to_string(senses) + (senses == 1 ? " sense" : " senses") +
                              " of " + quoted(entry->lemma));
  }
  NameResolution result;
  result.query = std::string(query);
  result.method = walk.depth == 0 ? NameResolutionMethod::kWordNetSynonym
                                  : NameResolutionMethod::kWordNetHypernym;
  for (const auto& candidate : walk.candidates) {
    ResolvedObject resolved{candidate.known.object, candidate.known.name,
                            path_to(walk.nodes, candidate, entry->lemma), walk.depth};
    if (!result.match) {
      result.match = std::move(resolved);
    } else {
      result.alternatives.push_back(std::move(resolved));
    }
  }
  result.reason = reason_for(query, *entry, result, walk.depth);
  return result;
}

// The words of a name: split at spaces, underscores and hyphens ("tomato_soup can" -> 3).
std::vector<std::string> words_of(std::string_view query) {
  std::vector<std::string> words;
  std::string word;
  for (char c : query) {
    if (c == ' ' || c == '_' || c == '-' || c == '\t') {
      if (!word.empty()) words.push_back(std::move(word));
      word.clear();
    } else {
      word.push_back(c);
    }
  }
  if (!word.empty()) words.push_back(std::move(word));
  return words;
}

std::string joined(const std::vector<std::string>& words, std::size_t from) {
  std::string out;
  for (std::size_t i = from; i < words.size(); ++i) out += (out.empty() ? "" : " ") + words[i];
  return out;
}

// Whether some sense on the path is named by `head` (or its base form): the compound's sense is
// a kind of its head noun, as a coffee cup is a cup, and not an unrelated one, as WordNet's
// "woodblock" (a woodcut) is for a wood block.
bool passes_through(const ResolvedObject& match, const std::vector<std::string>& heads) {
  for (const auto& step : match.path) {
    for (const auto& lemma : step.lemmas) {
      for (const auto& head : heads) {
        if (same_word(lemma, head)) return true;
      }
    }
    if (step.lemmas.empty()) {
      for (const auto& head : heads) {
        if (same_word(step.lemma, head)) return true;
      }
    }
  }
  return false;
}

// `query` reached through its head part `part` ("soup can", "can"): the part's own resolution
// (known, or through the dictionary), one step further from the query.
NameResolution through_head(std::string_view query, const std::string& part, NameResolution found) {
  NameResolution result;
  result.query = std::string(query);
  result.method = NameResolutionMethod::kHeadNoun;
  ResolvedObject match = std::move(*found.match);
  ResolutionStep first;
  first.lemma = std::string(query);
  match.path.insert(match.path.begin(), std::move(first));
  if (match.path.size() == 1) {  // the part is itself a known name
    ResolutionStep named;
    named.lemma = match.matched_name;
    match.path.push_back(std::move(named));
  }
  match.distance += 1;
  result.match = std::move(match);
  for (auto& other : found.alternatives) {
    other.distance += 1;
    result.alternatives.push_back(std::move(other));
  }
  result.reason = quoted(query) + " is a kind of " + quoted(part) + ", its head noun; " +
                  (found.method == NameResolutionMethod::kKnown
                       ? quoted(part) + " is a known name of " + quoted(result.match->object)
                       : found.reason);
  return result;
}

}  // namespace

NameResolution resolve_object_name(std::string_view query, const KnownNames& known,
                                   const Lexicon& lexicon, const NameResolverOptions& options) {
  if (name_key(query).empty()) return nothing(query, "the name has no letters or digits");
  if (auto found = known.find(query)) {
    NameResolution result;
    result.query = std::string(query);
    result.method = NameResolutionMethod::kKnown;
    result.reason = quoted(query) + " is a known name of " + quoted(found->object);
    result.match = ResolvedObject{std::move(found->object), std::move(found->name), {}, 0};
    return result;
  }
  const std::vector<std::string> words = words_of(query);
  NameResolution whole = by_dictionary(query, known, lexicon, options);
  if (words.size() < 2) return whole;

  // A compound ("mustard bottle", "tomato_soup_can"): the dictionary's sense of the whole when it
  // is a kind of the head noun; else the head with its modifiers as qualifiers, longest first
  // ("soup can", then "can"), each as a known name, then through the dictionary.
  std::vector<std::string> heads = {words.back()};
  if (!lexicon.unavailable_reason()) {
    if (auto entry = lexicon.find_noun(words.back())) heads.push_back(entry->lemma);
  }
  if (whole.match && passes_through(*whole.match, heads)) return whole;
  for (std::size_t from = 1; from < words.size(); ++from) {
    const std::string part = joined(words, from);
    if (auto found = known.find(part)) {
      NameResolution named;
      named.method = NameResolutionMethod::kKnown;
      named.match = ResolvedObject{found->object, found->name, {}, 0};
      return through_head(query, part, std::move(named));
    }
  }
  // Through the dictionary, a part is read in its most frequent sense only: the compound chose
  // it, and a rare one matches by accident ("stool" as a toilet is a "can", "base" as a
  // baseball base a "bag").
  for (std::size_t from = 1; from < words.size(); ++from) {
    const std::string part = joined(words, from);
    NameResolution found = by_dictionary(part, known, lexicon, options, 1);
    if (found.match) return through_head(query, part, std::move(found));
  }
  std::string reason =
      "no known object for " + quoted(query) + " or its head noun " + quoted(words.back());
  if (whole.match) {
    reason += "; the dictionary's " + quoted(whole.match->path.front().lemma) + " (" +
              whole.match->path.front().gloss + ") is no kind of " + quoted(words.back()) +
              ", so its match " + quoted(whole.match->object) + " was not taken";
  } else if (auto why = lexicon.unavailable_reason()) {
    reason += " (" + *why + ")";
  }
  return nothing(query, reason);
}

}  // namespace grasp
