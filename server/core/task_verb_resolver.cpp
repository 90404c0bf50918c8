#include "task_verb_resolver.h"

#include <set>
#include <utility>

#include "instruction_rules.h"

namespace grasp {
namespace {

namespace rules = instruction_rules;

std::string lowercase(std::string text) {
  for (char& c : text) {
    if (c >= 'A' && c <= 'Z') c = static_cast<char>(c - 'A' + 'a');
  }
  return text;
}

// The rule verb this lemma is, when the lexicon may reach it and its rule names a task.
const rules::VerbRule* task_rule(const std::string& lemma) {
  const rules::VerbRule* rule = rules::find_verb(lowercase(lemma));
  if (!rule || rule->task.empty() || !rules::lexicon_may_reach(rule->verb)) return nullptr;
  return rule;
}

struct Frontier {
  std::string sense_id;
  std::vector<std::string> path;  // the words of the senses before this one
};

}  // namespace

std::optional<TaskVerbResolution> resolve_task_verb(std::string_view word, const Lexicon& lexicon,
                                                    const TaskVerbOptions& options) {
  const std::optional<LexicalEntry> entry = lexicon.find_verb(word);
  if (!entry || entry->sense_ids.empty()) return std::nullopt;
  // One frontier per sense, kept apart so that a nearer hit in a rarer sense still loses to none
  // and an equally near one goes to the more frequent sense.
  std::vector<std::vector<Frontier>> frontiers;
  for (std::size_t s = 0; s < entry->sense_ids.size() && s < options.max_senses; ++s) {
    frontiers.push_back({{entry->sense_ids[s], {entry->lemma}}});
  }
  std::set<std::string> seen;
  for (int distance = 0; distance <= options.max_distance; ++distance) {
    for (auto& frontier : frontiers) {
      std::vector<Frontier> next;
      for (const Frontier& at : frontier) {
        const std::optional<LexicalSense> sense = lexicon.verb_sense(at.sense_id);
        if (!sense || sense->lemmas.empty()) continue;
        std::vector<std::string> path = at.path;
        if (distance > 0) path.push_back(lowercase(sense->lemmas.front()));
        for (const std::string& lemma : sense->lemmas) {
          if (lowercase(lemma) == lowercase(entry->lemma)) continue;
          if (const rules::VerbRule* rule = task_rule(lemma)) {
            TaskVerbResolution out;
            out.lemma = entry->lemma;
            out.verb = std::string(rule->verb);
            out.path = std::move(path);
            if (out.path.back() != out.verb) out.path.push_back(out.verb);
            out.distance = distance;
            return out;
          }
        }
        for (const std::string& hypernym : sense->hypernyms) {
          if (seen.insert(hypernym).second) next.push_back({hypernym, path});
        }
      }
      frontier = std::move(next);
    }
  }
  return std::nullopt;
}

std::string describe(const TaskVerbResolution& resolution) {
  std::string path;
  for (const std::string& step : resolution.path) path += (path.empty() ? "" : " -> ") + step;
  if (resolution.distance == 0) return path + " (a WordNet synonym)";
  return path + " (WordNet: a way to '" + resolution.verb + "', " +
         std::to_string(resolution.distance) + (resolution.distance == 1 ? " step)" : " steps)");
}

}  // namespace grasp
