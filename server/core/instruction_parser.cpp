#include "instruction_parser.h"

#include <algorithm>
#include <cctype>
#include <map>
#include <optional>
#include <string>
#include <utility>

#include "error.h"
#include "instruction_rules.h"
#include "name_key.h"
#include "task_verb_resolver.h"

namespace grasp {
namespace {

namespace rules = instruction_rules;

struct Token {
  std::string text;         // lowercase, without a possessive 's
  bool possessive = false;  // "mug's", "dads'"
  bool stop = false;        // punctuation: a phrase ends
};

// A verb as it stands in the instruction.
struct VerbUse {
  const rules::VerbRule* rule = nullptr;
  std::string word;                           // as written ("pouring")
  std::string recipient;                      // "me", "to Anna": set when it gives to someone
  std::optional<TaskVerbResolution> through;  // how the lexicon read a verb the rules lack
};

// A noun phrase and where it stands: the verb before it and the preposition it follows.
struct Phrase {
  std::vector<Token> words;
  int verb = -1;            // index into the verbs; -1 before any
  std::string preposition;  // empty: the verb's direct object
  int of_parent = -1;       // "the handle of the pan": this is "the pan", the parent "the handle"
  bool pronoun = false;     // "it", "them": an object named before
};

std::vector<Token> tokenize(std::string_view input) {
  // The typographic apostrophe (U+2019) is an apostrophe: "mug’s".
  std::string text(input);
  for (std::size_t at = text.find("\xe2\x80\x99"); at != std::string::npos;
       at = text.find("\xe2\x80\x99", at)) {
    text.replace(at, 3, "'");
  }
  std::vector<Token> out;
  std::string word;
  const auto flush = [&] {
    while (!word.empty() && (word.back() == '\'' || word.back() == '-')) {
      if (word.back() == '\'' && word.size() > 1 && word[word.size() - 2] == 's') {
        word.pop_back();
        out.push_back({word, true, false});
        word.clear();
        return;
      }
      word.pop_back();
    }
    while (!word.empty() && (word.front() == '\'' || word.front() == '-')) word.erase(0, 1);
    if (word.empty()) return;
    Token token{word, false, false};
    const std::size_t apostrophe = word.find('\'');
    if (apostrophe != std::string::npos) {
      const std::string stem = word.substr(0, apostrophe);
      const std::string tail = word.substr(apostrophe + 1);
      if (tail == "s" && stem != "it" && stem != "let" && stem != "that" && stem != "what" &&
          stem != "there" && stem != "he" && stem != "she") {
        token = {stem, true, false};
      } else if (tail == "d" || tail == "ll" || tail == "m" || tail == "re" || tail == "ve") {
        token.text = stem;  // "i'd" -> "i"
      } else if (tail == "t") {
        token.text = "not";  // "don't"
      }
    }
    out.push_back(std::move(token));
    word.clear();
  };
  for (char raw : text) {
    const unsigned char c = static_cast<unsigned char>(raw);
    if (std::isalnum(c) || c == '\'' || c == '-' || c >= 0x80) {
      word.push_back(static_cast<char>(std::tolower(c)));
    } else {
      flush();
      if (std::ispunct(c)) out.push_back({std::string(1, raw), false, true});
    }
  }
  flush();
  return out;
}

// The base forms a verb may have been inflected from, likeliest first.
std::vector<std::string> verb_bases(const std::string& word) {
  std::vector<std::string> out = {word};
  if (auto base = rules::irregular_base(word); !base.empty()) out.emplace_back(base);
  const auto ends = [&](const char* tail) {
    const std::string t(tail);
    return word.size() > t.size() + 1 && word.compare(word.size() - t.size(), t.size(), t) == 0;
  };
  const auto stem = [&](std::size_t cut) { return word.substr(0, word.size() - cut); };
  if (ends("ing") || ends("ed")) {
    const std::string base = stem(ends("ing") ? 3 : 2);
    out.push_back(base);
    out.push_back(base + "e");  // using -> use
    if (base.size() > 2 && base[base.size() - 1] == base[base.size() - 2]) {
      out.push_back(base.substr(0, base.size() - 1));  // cutting -> cut
    }
    if (ends("ied")) out.push_back(stem(3) + "y");  // emptied -> empty
  }
  if (ends("ies")) out.push_back(stem(3) + "y");
  if (ends("es")) out.push_back(stem(2));
  if (ends("s")) out.push_back(stem(1));
  return out;
}

const rules::VerbRule* verb_rule(const std::string& word) {
  for (const std::string& base : verb_bases(word)) {
    if (const rules::VerbRule* rule = rules::find_verb(base)) return rule;
  }
  return nullptr;
}

// Singular forms of a noun to try after the word itself ("knives" -> "knife").
std::vector<std::string> singulars(const std::string& word) {
  std::vector<std::string> out;
  const auto ends = [&](const std::string& tail) {
    return word.size() > tail.size() + 1 &&
           word.compare(word.size() - tail.size(), tail.size(), tail) == 0;
  };
  if (ends("ies")) out.push_back(word.substr(0, word.size() - 3) + "y");
  if (ends("ives")) out.push_back(word.substr(0, word.size() - 4) + "ife");
  if (ends("es")) out.push_back(word.substr(0, word.size() - 2));
  if (ends("s") && !ends("ss")) out.push_back(word.substr(0, word.size() - 1));
  return out;
}

bool is_content(const std::vector<Token>& tokens, std::size_t i) {
  if (i >= tokens.size() || tokens[i].stop) return false;
  const std::string& w = tokens[i].text;
  return !rules::is_filler(w) && !rules::is_boundary(w) && !rules::is_preposition(w) &&
         !rules::is_recipient(w) && !rules::is_particle(w) && w != "it";
}

// Words of the closed classes, which are never a verb the lexicon reads.
bool is_function_word(const std::string& w) {
  return rules::is_determiner(w) || rules::is_preposition(w) || rules::is_filler(w) ||
         rules::is_particle(w) || rules::is_recipient(w) || rules::is_pronoun(w) ||
         rules::is_boundary(w) || rules::is_part(w) || w == "it" || w == "them" || w == "not";
}

class Reader {
 public:
  Reader(std::vector<Token> tokens, const ObjectLookup& objects)
      : tokens_(std::move(tokens)), objects_(objects) {}

  void read() {
    for (i_ = 0; i_ < tokens_.size(); ++i_) step();
    close();
  }

  std::vector<VerbUse> verbs;
  std::vector<Phrase> phrases;

 private:
  const Token& at(std::size_t i) const {
    static const Token kEnd{"", false, true};
    return i < tokens_.size() ? tokens_[i] : kEnd;
  }

  void close() {
    if (open_ && !current_.words.empty()) phrases.push_back(std::move(current_));
    open_ = false;
    current_ = Phrase{};
  }
  void open() {
    if (open_) return;
    current_ = Phrase{};
    current_.verb = verbs.empty() ? -1 : static_cast<int>(verbs.size()) - 1;
    current_.preposition = preposition_;
    current_.of_parent = of_parent_;
    of_parent_ = -1;
    open_ = true;
  }

  // The lexicon's reading of a word as a verb near a rule verb with a task; nullopt for a word of
  // a closed class or a database name or alias ("mug" is also a verb).
  const std::optional<TaskVerbResolution>& lexicon_verb(const std::string& w) {
    if (auto it = lexicon_verbs_.find(w); it != lexicon_verbs_.end()) return it->second;
    std::optional<TaskVerbResolution>& found = lexicon_verbs_[w];
    const Lexicon* lexicon = objects_.lexicon();
    if (!lexicon || w.size() < 3 || is_function_word(w) || w.size() > kMaxNameBytes) return found;
    found = resolve_task_verb(w, *lexicon);
    if (found) {
      const ObjectMatch method = objects_.resolve(w).first.method;
      if (method == ObjectMatch::kName || method == ObjectMatch::kAlias) found.reset();
    }
    return found;
  }

  void push_verb(const rules::VerbRule* rule, const std::string& w,
                 std::optional<TaskVerbResolution> through = std::nullopt) {
    close();
    verbs.push_back({rule, w, "", std::move(through)});
    preposition_.clear();
    just_verb_ = true;
    clause_has_verb_ = true;
  }

  void step() {
    const Token& token = tokens_[i_];
    const std::string& w = token.text;
    const bool was_after_verb = just_verb_;
    just_verb_ = false;
    if (token.stop || rules::is_boundary(w)) {
      // "so that I can", "and then": a boundary; "that pen" is a determiner, below.
      if (!(w == "that" && is_content(tokens_, i_ + 1))) {
        close();
        preposition_.clear();
        clause_has_verb_ = false;
        return;
      }
    }
    const bool forced = force_verb_;
    force_verb_ = false;
    const std::string& next = at(i_ + 1).text;
    // "to drink": an infinitive, even after a phrase.
    if (w == "to" && (verb_rule(next) || (!next.empty() && lexicon_verb(next)))) {
      close();
      force_verb_ = true;
      return;
    }
    const bool pronoun_next = next == "you" || next == "i" || next == "we" || next == "u";
    if (w == "can" && (pronoun_next || verb_rule(next))) {
      close();  // "can you", "I can drink": a modal, not the object
      force_verb_ = !pronoun_next;
      return;
    }
    // "take a sip": the verbal noun is the verb that names the task.
    if ((w == "a" || w == "an") && was_after_verb && !verbs.empty() &&
        rules::is_light_verb(verbs.back().rule->verb)) {
      if (const rules::VerbRule* noun = verb_rule(next); noun && !noun->task.empty()) {
        force_verb_ = true;
        return;
      }
    }
    const bool after_determiner = open_ && current_.words.empty();
    if (forced || (!after_determiner && !token.possessive && !(open_ && !current_.words.empty()))) {
      if (const rules::VerbRule* rule = verb_rule(w)) {
        push_verb(rule, w);
        return;
      }
      // A verb the rules lack, where a verb stands: first in its clause, or after "to".
      if ((forced || !clause_has_verb_) && !token.possessive) {
        if (const auto& through = lexicon_verb(w)) {
          push_verb(rules::find_verb(through->verb), w, through);
          return;
        }
      }
    }
    if ((w == "over" || w == "off" || w == "out") && was_after_verb &&
        rules::two_word_preposition(w, at(i_ + 1).text).empty()) {
      just_verb_ = true;  // "hand over the", "pour out the": a particle
      return;
    }
    if (rules::is_particle(w)) {
      close();
      just_verb_ = was_after_verb;
      return;
    }
    if (rules::is_recipient(w) && !verbs.empty() &&
        (was_after_verb || preposition_ == "to" || preposition_ == "for")) {
      close();
      std::string& recipient = verbs.back().recipient;
      if (recipient.empty()) recipient = (preposition_.empty() ? "" : preposition_ + " ") + w;
      preposition_.clear();
      just_verb_ = was_after_verb;
      return;
    }
    if (w == "it" || w == "them") {
      close();
      open();
      current_.pronoun = true;
      current_.words.push_back(token);
      close();
      return;
    }
    if (auto two = rules::two_word_preposition(w, at(i_ + 1).text); !two.empty()) {
      close();
      preposition_ = std::string(two);
      i_ += two == "in front of" ? 2 : 1;
      return;
    }
    if (rules::is_preposition(w)) {
      const bool had_phrase = open_ && !current_.words.empty();
      close();
      if (w == "of" && had_phrase) {
        of_parent_ = static_cast<int>(phrases.size()) - 1;  // the preposition stays the parent's
        return;
      }
      preposition_ = w;
      return;
    }
    if (rules::is_determiner(w) && !token.possessive) {
      if (open_ && !current_.words.empty()) close();
      open();
      return;
    }
    if (rules::is_filler(w)) {
      close();
      just_verb_ = was_after_verb;
      return;
    }
    open();
    current_.words.push_back(token);
  }

  std::vector<Token> tokens_;
  const ObjectLookup& objects_;
  std::map<std::string, std::optional<TaskVerbResolution>> lexicon_verbs_;
  bool clause_has_verb_ = false;  // since the last boundary
  std::size_t i_ = 0;
  bool open_ = false;
  bool just_verb_ = false;
  bool force_verb_ = false;  // the next word is a verb ("to drink", "can pour")
  Phrase current_;
  std::string preposition_;
  int of_parent_ = -1;
};

std::string join(const std::vector<Token>& words, std::size_t from, std::size_t to) {
  std::string out;
  for (std::size_t i = from; i < to; ++i) out += (out.empty() ? "" : " ") + words[i].text;
  return out;
}

// The most words an object's name is read from: the last ones of a phrase. Every name tried
// costs a dictionary walk for it and each of its final parts, so 40 words in one phrase ("cut s s
// s ... with", repeated) were 3 s of one thread's time; six cover any name a person says.
constexpr std::size_t kMaxNameWords = 6;

// Of the words of the names a parse tries, how many are read through the lexicon: each costs a
// dictionary walk of its own (a name is also tried by its final parts), about 0.3 ms on WordNet.
// Past it, names are matched to the database's names, aliases and head nouns only, so 1000 bytes
// of six-word phrases of distinct nouns cost tens of milliseconds, not 0.4 s.
constexpr std::size_t kLexiconWords = 96;

// What a parse has resolved, by name, so that a name met in several phrases is looked up once,
// and how much of its lexicon budget is left.
struct Resolved {
  std::map<std::string, std::pair<ObjectResolution, std::optional<ObjectAffordance>>> names;
  std::size_t lexicon_words = kLexiconWords;
  bool spent = false;  // a name was matched without the lexicon for want of budget

  const std::pair<ObjectResolution, std::optional<ObjectAffordance>>& resolve(
      const std::string& name, std::size_t words, const ObjectLookup& objects) {
    if (auto known = names.find(name); known != names.end()) return known->second;
    const bool through_lexicon = words <= lexicon_words;
    if (through_lexicon) {
      lexicon_words -= words;
    } else {
      spent = true;
    }
    return names.emplace(name, objects.resolve(name, through_lexicon)).first->second;
  }
};

// The longest final words of words[from, to) (at most kMaxNameWords) that name a known object,
// tried as written and then with the last word singular.
std::optional<InstructionObject> resolve_words(const std::vector<Token>& words, std::size_t from,
                                               std::size_t to, const ObjectLookup& objects,
                                               Resolved& resolved) {
  for (std::size_t start = std::max(from, to - std::min(to, kMaxNameWords)); start < to; ++start) {
    const std::string text = join(words, start, to);
    std::vector<std::string> tries = {text};
    const std::string head = words[to - 1].text;
    const std::string before = join(words, start, to - 1);
    for (const std::string& singular : singulars(head)) {
      tries.push_back(before.empty() ? singular : before + " " + singular);
    }
    for (const std::string& attempt : tries) {
      if (attempt.size() > kMaxNameBytes || name_key(attempt).empty()) continue;
      const auto& [resolution, object] = resolved.resolve(attempt, to - start, objects);
      if (!object) continue;
      InstructionObject out;
      out.phrase = join(words, from, to);
      out.words = attempt;
      out.resolved = resolution;
      return out;
    }
  }
  return std::nullopt;
}

// The object a phrase names: a part of something named with it ("the mug's handle") is that
// thing; otherwise the words after a possessive, then the possessor.
std::optional<InstructionObject> resolve_phrase(const Phrase& phrase, const ObjectLookup& objects,
                                                Resolved& resolved) {
  const auto& words = phrase.words;
  if (words.empty() || phrase.pronoun) return std::nullopt;
  for (std::size_t k = 0; k + 1 < words.size(); ++k) {
    if (!words[k].possessive) continue;
    if (!rules::is_part(words.back().text)) {
      if (auto owned = resolve_words(words, k + 1, words.size(), objects, resolved)) return owned;
    }
    return resolve_words(words, 0, k + 1, objects, resolved);
  }
  return resolve_words(words, 0, words.size(), objects, resolved);
}

std::string role_of(const Phrase& phrase, const std::vector<VerbUse>& verbs) {
  const std::string verb = phrase.verb >= 0 ? verbs[phrase.verb].word : "";
  if (phrase.preposition.empty()) {
    return verb.empty() ? "mentioned first" : "object of '" + verb + "'";
  }
  return "'" + phrase.preposition + "'" + (verb.empty() ? "" : " of '" + verb + "'");
}

struct Candidate {
  const Phrase* phrase;
  InstructionObject object;
};

}  // namespace

void check_instruction(std::string_view instruction) {
  if (instruction.size() > kMaxInstructionBytes) {
    throw Error(ErrorCode::kInvalidInput, "instruction is longer than " +
                                              std::to_string(kMaxInstructionBytes) + " bytes (" +
                                              std::to_string(instruction.size()) + ")");
  }
  // What a name may not hold the instruction may not either, or a phrase of it would be refused
  // as an "object" the client never sent.
  check_characters(instruction, "instruction", true);
}

InstructionParse parse_instruction(std::string_view instruction, const ObjectLookup& objects) {
  check_instruction(instruction);
  InstructionParse out;
  out.instruction = std::string(instruction);
  Reader reader(tokenize(instruction), objects);
  reader.read();
  const std::vector<VerbUse>& verbs = reader.verbs;
  std::vector<Phrase> phrases = reader.phrases;

  // "the handle of the pan" is the pan where the parent is a part; "a glass of water" the glass.
  std::vector<Candidate> candidates;
  Resolved resolved;
  std::vector<bool> dropped(phrases.size(), false);
  for (std::size_t i = 0; i < phrases.size(); ++i) {
    Phrase& phrase = phrases[i];
    if (phrase.of_parent < 0) continue;
    Phrase& parent = phrases[phrase.of_parent];
    phrase.verb = parent.verb;
    phrase.preposition = parent.preposition;
    if (!parent.words.empty() && rules::is_part(parent.words.back().text)) {
      dropped[phrase.of_parent] = true;
    }
  }
  for (std::size_t i = 0; i < phrases.size(); ++i) {
    const Phrase& phrase = phrases[i];
    if (dropped[i]) continue;
    // "by its handle", "by the handle": how it is held, not another object.
    if (phrase.preposition == "by" && phrase.words.size() == 1 &&
        rules::is_part(phrase.words.back().text)) {
      continue;
    }
    if (auto object = resolve_phrase(phrase, objects, resolved)) {
      object->role = role_of(phrase, verbs);
      candidates.push_back({&phrase, std::move(*object)});
    } else if (!phrase.pronoun && !phrase.words.empty()) {
      out.evidence.push_back("'" + join(phrase.words, 0, phrase.words.size()) +
                             "' names no known object");
    }
  }
  if (resolved.spent) {
    out.evidence.push_back("the instruction names more than " + std::to_string(kLexiconWords) +
                           " words' worth of things: the later ones were matched to the "
                           "database's names only, not looked up in the lexicon");
  }

  std::optional<std::size_t> chosen;
  std::string why;
  // A phrase of one of the parent's children ("a glass of water": water) is never the held one
  // while its parent is known.
  const auto held_by = [&](int verb, const std::string& slot) -> std::optional<std::size_t> {
    const bool contents = slot == "dobj" && verbs[verb].rule->moves_contents;
    for (std::size_t c = 0; c < candidates.size(); ++c) {
      const Phrase& phrase = *candidates[c].phrase;
      if (phrase.verb != verb) continue;
      const std::string preposition = slot == "dobj" ? "" : slot;
      if (phrase.preposition != preposition) continue;
      const ObjectMatch method = candidates[c].object.resolved.method;
      // "pour the soup": the soup is the contents, whatever WordNet's "dish" says.
      if (contents && method != ObjectMatch::kName && method != ObjectMatch::kAlias) continue;
      return c;
    }
    return std::nullopt;
  };
  for (int v = 0; v < static_cast<int>(verbs.size()) && !chosen; ++v) {
    if (!verbs[v].rule->takes_hold) continue;
    if ((chosen = held_by(v, "dobj"))) {
      why = "the object of '" + verbs[v].word + "', a verb of taking hold";
    }
  }
  for (int v = 0; v < static_cast<int>(verbs.size()) && !chosen; ++v) {
    if (verbs[v].rule->takes_hold) continue;
    for (const auto slot : verbs[v].rule->held) {
      if ((chosen = held_by(v, std::string(slot)))) {
        why =
            std::string(slot == "dobj" ? "the object" : "the '" + std::string(slot) + "' object") +
            " of '" + verbs[v].word + "', which holds what it " +
            (slot == "dobj" ? "acts on" : "names");
        break;
      }
    }
  }
  for (int v = 0; v < static_cast<int>(verbs.size()) && !chosen; ++v) {
    const std::string_view tool = verbs[v].rule->names_tool;
    if (tool.empty()) continue;
    auto [resolution, object] = objects.resolve(std::string(tool));
    if (!object) continue;
    static const Phrase kVerbPhrase;
    candidates.push_back({&kVerbPhrase, {verbs[v].word, std::string(tool), "", resolution}});
    candidates.back().object.role = "named by the verb '" + verbs[v].word + "'";
    chosen = candidates.size() - 1;
    why = "the tool the verb '" + verbs[v].word + "' names";
  }
  for (std::size_t c = 0; c < candidates.size() && !chosen; ++c) {
    if (!rules::is_goal(candidates[c].phrase->preposition) &&
        !(candidates[c].phrase->verb >= 0 &&
          verbs[candidates[c].phrase->verb].rule->moves_contents &&
          candidates[c].phrase->preposition.empty())) {
      chosen = c;
      why = "the first known object that is not only a destination";
    }
  }
  if (chosen) {
    InstructionObject& object = candidates[*chosen].object;
    out.evidence.push_back("object '" + *object.resolved.name + "': '" + object.phrase + "', " +
                           why + " (" + object.resolved.reason + ")");
    out.object = object;
  } else if (!candidates.empty()) {
    out.evidence.push_back("no held object: every known object is a destination ('" +
                           candidates.front().object.phrase + "' is '" +
                           candidates.front().phrase->preposition + "')");
  } else {
    out.evidence.push_back("no known object is mentioned");
  }
  for (std::size_t c = 0; c < candidates.size(); ++c) {
    if (chosen && c == *chosen) continue;
    if (out.object && candidates[c].object.resolved.name == out.object->resolved.name) continue;
    out.alternatives.push_back(candidates[c].object);
  }

  for (const VerbUse& verb : verbs) {
    if (verb.rule->gives && !verb.recipient.empty()) {
      out.task = "hand_over";
      out.task_words = verb.word + " " + verb.recipient;
      out.evidence.push_back("task 'hand_over': '" + out.task_words + "' gives to someone");
      break;
    }
  }
  for (std::size_t v = 0; v < verbs.size() && !out.task; ++v) {
    if (verbs[v].rule->task.empty()) continue;
    out.task = std::string(verbs[v].rule->task);
    out.task_words = verbs[v].word;
    if (const auto& through = verbs[v].through) {
      out.task_path = through->path;
      out.evidence.push_back("task '" + *out.task + "': the verb '" + verbs[v].word +
                             "', through WordNet: " + describe(*through));
    } else {
      out.evidence.push_back("task '" + *out.task + "': the verb '" + verbs[v].word + "'");
    }
  }
  if (!out.task) {
    out.evidence.push_back(verbs.empty() ? "no task: no verb the rules know"
                                         : "no task: '" + verbs.front().word +
                                               "' only takes or moves the object");
  }
  return out;
}

}  // namespace grasp
