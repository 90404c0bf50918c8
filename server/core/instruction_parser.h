#pragma once

#include <optional>
#include <string>
#include <string_view>
#include <vector>

#include "object_lookup.h"

namespace grasp {

// An object an instruction mentions, and how it was read.
struct InstructionObject {
  std::string phrase;         // the noun phrase as written, without its determiner ("blue mug")
  std::string words;          // the words that resolved ("blue mug", or "mug" after "blue" failed)
  std::string role;           // where it stands: "object of 'pick'", "'from' of 'pour'"
  ObjectResolution resolved;  // the database object and the path (name, alias, WordNet)
};

// What an instruction asks to be done with what; each choice comes with the words it rests on.
struct InstructionParse {
  std::string instruction;
  std::optional<InstructionObject> object;      // the object the hand holds; nullopt if none known
  std::vector<InstructionObject> alternatives;  // the other known objects mentioned, in order
  std::optional<std::string> task;              // "pour", "hand_over"; nullopt when none is named
  std::string task_words;                       // the words that named it ("drink", "hand me")
  // The lexicon's words from a verb the rules do not know to the one that names the task
  // ("decant", "pour"); empty when a rule verb named it.
  std::vector<std::string> task_path;
  std::vector<std::string> evidence;  // one line per decision, in order
};

// The longest instruction taken, in bytes: a few sentences, far more than a request needs.
constexpr std::size_t kMaxInstructionBytes = 1000;

// Reads an English instruction with rules the project owns (instruction_rules.h): its verbs, the
// noun phrases each governs and under which preposition, and the objects those phrases name (the
// longest words that resolve through `objects`, as a recognition's object would: names, aliases,
// WordNet). The held object is the one a verb of taking governs ("pick up the mug and pour it"),
// else the one a task verb holds ("pour ... from the kettle", "cut ... with the knife"), else the
// first known one not only a destination ("into the bowl"). The task is hand_over for a verb of
// giving or one with a recipient ("bring me"), else the first task verb's. A word the rules do
// not know, first in its clause or after "to", is a verb when the lookup's lexicon reads it as one
// near a rule verb with a task (resolve_task_verb: "decant the wine" pours), unless it is a
// database name or alias. Never throws for
// words it does not know; invalid_input for an instruction longer than kMaxInstructionBytes or
// with control characters.
// invalid_input when the instruction is longer than kMaxInstructionBytes or has a control
// character (tabs and line breaks are text).
void check_instruction(std::string_view instruction);

InstructionParse parse_instruction(std::string_view instruction, const ObjectLookup& objects);

}  // namespace grasp
