#pragma once

#include <cstddef>
#include <optional>
#include <string>
#include <string_view>
#include <vector>

#include "object_name_resolver.h"

namespace grasp {

// A verb the instruction rules do not know, read through a lexicon's verb senses to one they do.
struct TaskVerbResolution {
  std::string lemma;  // the lexicon's base form of the word ("decanted" -> "decant")
  std::string verb;   // the rule verb reached ("pour"), whose rule names the task
  // The sense's words on the way: the word's lemma, then each hypernym's first lemma, then the
  // rule verb ("sip", "drink"; "decant", "pour" for a synonym).
  std::vector<std::string> path;
  int distance = 0;  // hypernym steps; 0 when the rule verb is a synonym
};

struct TaskVerbOptions {
  int max_distance = 2;        // further up, verbs are too general ("change", "act") to name a task
  std::size_t max_senses = 4;  // rarer senses of a word are rarely what a request means by it
};

// The nearest rule verb with a task (instruction_rules::find_verb, and lexicon_may_reach) among
// the lemmas of the word's verb senses (distance 0) and of the senses they are a way of doing,
// one hypernym step at a time: "decant" -> pour, "sip" -> drink, "carve" -> cut. Ties at the
// nearest distance go to the more frequent sense, then the lemma's order. nullopt when the
// lexicon has no verb entry for the word or nothing is near enough. Pure: I/O is the Lexicon's.
std::optional<TaskVerbResolution> resolve_task_verb(std::string_view word, const Lexicon& lexicon,
                                                    const TaskVerbOptions& options = {});

// "decant -> pour (a WordNet synonym)", "sip -> drink (WordNet: a way to 'drink', 1 step)".
std::string describe(const TaskVerbResolution& resolution);

}  // namespace grasp
