#pragma once

#include <string_view>
#include <vector>

// The rule data of the instruction parser (instruction_rules.cpp): verbs, their tasks and which
// of their arguments the hand holds, and the closed word classes of English the parser needs.
// The project owns these; no model or download is involved.
namespace grasp::instruction_rules {

struct VerbRule {
  std::string_view verb;  // base form, one word ("pick"; its particles are words the parser skips)
  std::string_view task;  // the task it names; empty for a verb of taking or moving alone
  // The arguments that are the held object, most telling first: "dobj" (the direct object) or a
  // preposition ("from", "with", "out of").
  std::vector<std::string_view> held;
  bool takes_hold = false;  // a verb of taking hold (pick up, grab): its object is the one grasped
  bool gives = false;       // with a recipient (me, to Anna) the task is hand_over
  // Its direct object is most often what is held inside something ("pour the soup"): taken as
  // the held object only when it is a database name or alias, never through WordNet.
  bool moves_contents = false;
  // The object the verb itself names ("hammer the nail": a hammer), when no argument is known.
  std::string_view names_tool = {};
};

// Every verb the parser knows, by base form.
const std::vector<VerbRule>& verb_rules();
// The rule of `verb` (a base form); nullptr when there is none.
const VerbRule* find_verb(std::string_view verb);
// Whether a verb the rules do not know may take this rule verb's task through the lexicon:
// false for verbs whose senses reach far beyond the task ("turn" is also to change state, "draw"
// to pull, "give" and "offer" almost anything, "pass" to guide): "empty" or "scrape" would
// otherwise open, write or hand over.
bool lexicon_may_reach(std::string_view verb);
// Verbs that take a verbal noun as their object: "take a sip", "have a bite".
bool is_light_verb(std::string_view verb);
// The base form of an irregular inflection ("drank" -> "drink"); empty when it is not one.
std::string_view irregular_base(std::string_view word);

// Word classes, each compared with a lowercase word.
bool is_determiner(std::string_view word);   // the, a, my, some, two, ...
bool is_preposition(std::string_view word);  // one-word prepositions: from, into, with, ...
// Two-word prepositions ("out of", "next to"): the joined form, or empty.
std::string_view two_word_preposition(std::string_view first, std::string_view second);
bool is_boundary(std::string_view word);  // and, then, so, ...: a clause or phrase ends
bool is_filler(std::string_view word);    // please, could, you, carefully, up, ...: skipped
// up, down, away, back, open: a verb's particle, wherever it stands ("pick the pan up").
bool is_particle(std::string_view word);
bool is_recipient(std::string_view word);  // me, us, him, her, them: a person to give to
bool is_pronoun(std::string_view word);    // it, this one: an object named before
bool is_part(std::string_view word);       // handle, lid, blade: a part of the object named with it
// Prepositions of where something goes (into, onto, on): their objects receive, not the hand.
bool is_goal(std::string_view preposition);

}  // namespace grasp::instruction_rules
