#pragma once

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
  FakeLexicon& set_scope(ObjectScope scope) {
    scope_ = std::move(scope);
    return *this;
  }
  FakeLexicon& set_unavailable(std::string reason) {
    unavailable_ = std::move(reason);
    return *this;
  }

  std::optional<std::string> unavailable_reason() const override { return unavailable_; }
  std::optional<LexicalEntry> find_noun(std::string_view word) const override {
    auto it = words_.find(std::string(word));
    if (it == words_.end()) return std::nullopt;
    return LexicalEntry{it->first, it->second};
  }
  std::optional<LexicalSense> sense(std::string_view id) const override {
    auto it = senses_.find(std::string(id));
    if (it == senses_.end()) return std::nullopt;
    return it->second;
  }
  ObjectScope object_scope() const override { return scope_; }

 private:
  std::map<std::string, LexicalSense> senses_;
  std::map<std::string, std::vector<std::string>> words_;  // senses in the order they were added
  ObjectScope scope_;
  std::optional<std::string> unavailable_;
};

}  // namespace grasp::test
