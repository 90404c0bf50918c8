#pragma once

#include <cstddef>
#include <map>
#include <optional>
#include <string>
#include <string_view>
#include <utility>
#include <vector>

#include "object_name_resolver.h"

namespace grasp::test {

// A hand-built Lexicon: senses by id, words looked up by their exact spelling.
class FakeLexicon : public Lexicon {
 public:
  // Adds a sense whose id is its first lemma ("cup"), unless `id` is given.
  FakeLexicon& add(std::vector<std::string> lemmas, std::vector<std::string> hypernyms,
                   std::string id = {}) {
    LexicalSense sense;
    sense.id = id.empty() ? lemmas.front() : std::move(id);
    sense.gloss = "gloss of " + sense.id;
    sense.lemmas = std::move(lemmas);
    sense.hypernyms = std::move(hypernyms);
    for (const auto& lemma : sense.lemmas) words_[lemma].push_back(sense.id);
    senses_[sense.id] = std::move(sense);
    return *this;
  }
  // A verb sense, looked up by find_verb and verb_sense, apart from the nouns as WordNet keeps
  // them.
  FakeLexicon& add_verb(std::vector<std::string> lemmas, std::vector<std::string> hypernyms) {
    LexicalSense sense;
    // A word's later senses are "v:hack#2", ...; hypernyms name a word's first sense.
    sense.id = "v:" + lemmas.front();
    for (int n = 2; verb_senses_.count(sense.id); ++n) {
      sense.id = "v:" + lemmas.front() + "#" + std::to_string(n);
    }
    sense.lemmas = std::move(lemmas);
    for (auto& hypernym : hypernyms) sense.hypernyms.push_back("v:" + hypernym);
    for (const auto& lemma : sense.lemmas) verb_words_[lemma].push_back(sense.id);
    verb_senses_[sense.id] = std::move(sense);
    return *this;
  }
  FakeLexicon& set_scope(ObjectScope scope) {
    scope_ = std::move(scope);
    return *this;
  }
  FakeLexicon& set_unavailable(std::string reason) {
    unavailable_ = std::move(reason);
    return *this;
  }

  std::optional<std::string> unavailable_reason() const override { return unavailable_; }
  // How many times a noun or a noun's sense was looked up: what a parse or a resolution costs.
  std::size_t noun_lookups() const { return noun_lookups_; }
  std::optional<LexicalEntry> find_noun(std::string_view word) const override {
    ++noun_lookups_;
    auto it = words_.find(std::string(word));
    if (it == words_.end()) return std::nullopt;
    return LexicalEntry{it->first, it->second};
  }
  std::optional<LexicalSense> sense(std::string_view id) const override {
    ++noun_lookups_;
    auto it = senses_.find(std::string(id));
    if (it == senses_.end()) return std::nullopt;
    return it->second;
  }
  ObjectScope object_scope() const override { return scope_; }
  std::optional<LexicalEntry> find_verb(std::string_view word) const override {
    auto it = verb_words_.find(std::string(word));
    if (it == verb_words_.end()) return std::nullopt;
    return LexicalEntry{it->first, it->second};
  }
  std::optional<LexicalSense> verb_sense(std::string_view id) const override {
    auto it = verb_senses_.find(std::string(id));
    if (it == verb_senses_.end()) return std::nullopt;
    return it->second;
  }

 private:
  std::map<std::string, LexicalSense> senses_;
  std::map<std::string, std::vector<std::string>> words_;  // senses in the order they were added
  std::map<std::string, LexicalSense> verb_senses_;
  std::map<std::string, std::vector<std::string>> verb_words_;
  ObjectScope scope_;
  std::optional<std::string> unavailable_;
  mutable std::size_t noun_lookups_ = 0;
};

}  // namespace grasp::test
