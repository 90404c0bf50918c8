#pragma once

#include <cstddef>
#include <list>
#include <mutex>
#include <optional>
#include <string>
#include <string_view>
#include <unordered_map>
#include <utility>
#include <vector>

#include "object_name_resolver.h"

namespace grasp {

// The Lexicon over the WordNet 3.0 noun and verb databases as Debian's wordnet-base installs them
// (index.noun, data.noun, noun.exc and the same for verbs; format in `man 5 wndb`). Nothing is
// loaded up front: a word is found by binary search in the sorted index and a sense read at its
// byte offset in the data file, both with pread(), and recent senses are kept in a small cache.
// Thread-safe.
class WordNetLexicon final : public Lexicon {
 public:
  static constexpr const char* kDefaultDirectory = "/usr/share/wordnet";

  // A missing or unreadable database is not an error: the lexicon reports itself unavailable.
  explicit WordNetLexicon(std::string directory = kDefaultDirectory,
                          std::size_t cache_capacity = 4096);
  ~WordNetLexicon() override;
  WordNetLexicon(const WordNetLexicon&) = delete;
  WordNetLexicon& operator=(const WordNetLexicon&) = delete;

  std::optional<std::string> unavailable_reason() const override;
  // Tries the name as written ("coffee cup" -> coffee_cup), with hyphens and joined
  // ("tea cup" -> teacup), then its base forms by noun.exc and WordNet's noun suffix rules
  // ("teacups" -> teacup). A malformed index line is an internal error.
  std::optional<LexicalEntry> find_noun(std::string_view word) const override;
  // `id` is an 8-digit data.noun offset; nullopt if no synset starts there.
  std::optional<LexicalSense> sense(std::string_view id) const override;
  // Inside physical_entity, outside living_thing, as this database numbers them.
  ObjectScope object_scope() const override;
  // As find_noun, with verb.exc ("drank" -> drink) and WordNet's verb suffix rules ("decanted",
  // "carving"); nullopt, never an error, when the verb files are missing.
  std::optional<LexicalEntry> find_verb(std::string_view word) const override;
  // `id` is an 8-digit data.verb offset; hypernyms are the verb pointers "@".
  std::optional<LexicalSense> verb_sense(std::string_view id) const override;

 private:
  struct File {
    int fd = -1;
    long long size = 0;
  };
  // One part of speech's files: "noun" or "verb".
  struct Part {
    std::string name;
    char pos = 'n';  // as data files mark their pointers' targets
    File index;
    File data;
    long long index_begin = 0;  // the first line after the licence header
    std::unordered_map<std::string, std::vector<std::string>> exceptions;  // <name>.exc
  };

  // Opens the part's files; the reason it cannot when they are missing.
  std::optional<std::string> open_part(Part& part);
  std::optional<std::string> index_line(const Part& part, const std::string& lemma) const;
  std::optional<LexicalEntry> entry_for(const Part& part, const std::string& lemma) const;
  std::optional<LexicalEntry> find_in(const Part& part, std::string_view word) const;
  std::optional<LexicalSense> sense_in(const Part& part, std::string_view id) const;

  std::string directory_;
  std::optional<std::string> unavailable_;
  std::optional<std::string> verbs_unavailable_;
  Part nouns_;
  Part verbs_;
  ObjectScope object_scope_;

  std::size_t cache_capacity_;
  mutable std::mutex cache_mutex_;
  // Keyed by part of speech and offset ("n03797390"), most recently used first.
  using CachedSense = std::pair<std::string, LexicalSense>;
  mutable std::list<CachedSense> cache_order_;
  mutable std::unordered_map<std::string, std::list<CachedSense>::iterator> cache_;
};

}  // namespace grasp
