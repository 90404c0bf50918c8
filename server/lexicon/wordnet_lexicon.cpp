#include "wordnet_lexicon.h"

#include <fcntl.h>
#include <sys/stat.h>
#include <unistd.h>

#include <cerrno>
#include <cstring>
#include <fstream>
#include <iterator>

#include "error.h"

namespace grasp {
namespace {

constexpr std::size_t kChunk = 1024;
constexpr std::size_t kMaxWordLength = 200;  // WordNet's longest noun lemma has under 80

// Up to `length` bytes at `offset`; fewer at the end of the file.
std::string read_at(int fd, long long offset, std::size_t length) {
  std::string buffer(length, '\0');
  std::size_t done = 0;
  while (done < length) {
    const ssize_t n = ::pread(fd, buffer.data() + done, length - done,
                              static_cast<off_t>(offset) + static_cast<off_t>(done));
    if (n < 0 && errno == EINTR) continue;
    if (n < 0) {
      throw Error(ErrorCode::kInternal, std::string("WordNet: read: ") + std::strerror(errno));
    }
    if (n == 0) break;
    done += static_cast<std::size_t>(n);
  }
  buffer.resize(done);
  return buffer;
}

// The line that starts at `start`, without its newline.
std::string line_at(int fd, long long start, long long size) {
  std::string line;
  for (long long at = start; at < size; at += static_cast<long long>(kChunk)) {
    const std::string chunk = read_at(fd, at, kChunk);
    if (const auto end = chunk.find('\n'); end != std::string::npos) {
      return line.append(chunk, 0, end);
    }
    line += chunk;
  }
  return line;
}

// The first line start at or after `pos` (`pos` itself when the previous byte is a newline).
long long line_start_from(int fd, long long pos, long long size) {
  if (pos == 0) return 0;
  for (long long at = pos - 1; at < size; at += static_cast<long long>(kChunk)) {
    const std::string chunk = read_at(fd, at, kChunk);
    if (const auto end = chunk.find('\n'); end != std::string::npos) {
      return at + static_cast<long long>(end) + 1;
    }
  }
  return size;
}

std::vector<std::string> split(std::string_view text) {
  std::vector<std::string> tokens;
  std::size_t i = 0;
  while (i < text.size()) {
    while (i < text.size() && text[i] == ' ') ++i;
    const std::size_t begin = i;
    while (i < text.size() && text[i] != ' ') ++i;
    if (i > begin) tokens.emplace_back(text.substr(begin, i - begin));
  }
  return tokens;
}

std::string spaced(std::string lemma) {
  for (char& c : lemma) {
    if (c == '_') c = ' ';
  }
  return lemma;
}

// Lowercase ASCII, whitespace runs as one underscore, trimmed: WordNet's lemma form.
std::string wordnet_form(std::string_view word) {
  std::string form;
  bool gap = false;
  for (char c : word) {
    if (c == ' ' || c == '\t' || c == '\n' || c == '\r' || c == '_') {
      gap = !form.empty();
      continue;
    }
    if (gap) form.push_back('_');
    gap = false;
    form.push_back(c >= 'A' && c <= 'Z' ? static_cast<char>(c - 'A' + 'a') : c);
  }
  return form;
}

// The name as written, then with hyphens for its gaps, then joined; no duplicates.
std::vector<std::string> spellings(const std::string& form) {
  std::vector<std::string> forms{form};
  auto add = [&forms](std::string variant) {
    for (const auto& f : forms) {
      if (f == variant) return;
    }
    forms.push_back(std::move(variant));
  };
  std::string underscored = form;
  std::string hyphenated = form;
  std::string joined;
  for (std::size_t i = 0; i < form.size(); ++i) {
    const bool gap = form[i] == '_' || form[i] == '-';
    underscored[i] = gap ? '_' : form[i];
    hyphenated[i] = gap ? '-' : form[i];
    if (!gap) joined.push_back(form[i]);
  }
  add(underscored);
  add(hyphenated);
  if (!joined.empty()) add(joined);
  return forms;
}

bool ends_with(const std::string& text, std::string_view suffix) {
  return text.size() > suffix.size() &&
         text.compare(text.size() - suffix.size(), suffix.size(), suffix) == 0;
}

[[noreturn]] void malformed(const std::string& file, const std::string& line) {
  throw Error(ErrorCode::kInternal,
              "WordNet " + file + ": malformed line '" + line.substr(0, 80) + "'");
}

std::size_t to_count(const std::string& token, int base, const std::string& file,
                     const std::string& line) {
  try {
    std::size_t used = 0;
    const unsigned long value = std::stoul(token, &used, base);
    if (used != token.size()) malformed(file, line);
    return static_cast<std::size_t>(value);
  } catch (const std::logic_error&) {
    malformed(file, line);
  }
}

}  // namespace

WordNetLexicon::WordNetLexicon(std::string directory, std::size_t cache_capacity)
    : directory_(std::move(directory)), cache_capacity_(cache_capacity) {
  nouns_.name = "noun";
  nouns_.pos = 'n';
  verbs_.name = "verb";
  verbs_.pos = 'v';
  unavailable_ = open_part(nouns_);
  // The verbs only name tasks: without them the nouns still resolve objects.
  verbs_unavailable_ = unavailable_ ? unavailable_ : open_part(verbs_);
  if (unavailable_) return;
  // Found by name, not by a WordNet 3.0 offset, so another release keeps the scope.
  if (auto root = entry_for(nouns_, "physical_entity"); root && !root->sense_ids.empty()) {
    object_scope_.inside.push_back(root->sense_ids.front());
  }
  if (auto root = entry_for(nouns_, "living_thing"); root && !root->sense_ids.empty()) {
    object_scope_.outside.push_back(root->sense_ids.front());
  }
}

std::optional<std::string> WordNetLexicon::open_part(Part& part) {
  std::optional<std::string> missing;
  auto open_file = [&](const std::string& name, File& file) {
    const std::string path = directory_ + "/" + name;
    file.fd = ::open(path.c_str(), O_RDONLY | O_CLOEXEC);
    struct stat info {};
    if (file.fd < 0 || ::fstat(file.fd, &info) != 0 || info.st_size == 0) {
      if (!missing) {
        missing = "WordNet not installed: cannot read " + path + " (apt-get install wordnet-base)";
      }
      return;
    }
    file.size = static_cast<long long>(info.st_size);
  };
  open_file("index." + part.name, part.index);
  open_file("data." + part.name, part.data);
  if (missing) return missing;

  // The licence header: lines that start with two spaces.
  while (part.index_begin < part.index.size &&
         read_at(part.index.fd, part.index_begin, 2) == "  ") {
    part.index_begin = line_start_from(part.index.fd, part.index_begin + 1, part.index.size);
  }
  std::ifstream exceptions(directory_ + "/" + part.name + ".exc");
  for (std::string line; std::getline(exceptions, line);) {
    auto tokens = split(line);
    if (tokens.size() < 2) continue;
    auto& bases = part.exceptions[tokens[0]];
    bases.assign(tokens.begin() + 1, tokens.end());
  }
  return std::nullopt;
}

WordNetLexicon::~WordNetLexicon() {
  for (const Part* part : {&nouns_, &verbs_}) {
    if (part->index.fd >= 0) ::close(part->index.fd);
    if (part->data.fd >= 0) ::close(part->data.fd);
  }
}

std::optional<std::string> WordNetLexicon::unavailable_reason() const { return unavailable_; }

ObjectScope WordNetLexicon::object_scope() const { return object_scope_; }

std::optional<std::string> WordNetLexicon::index_line(const Part& part,
                                                      const std::string& lemma) const {
  // Invariant: every line that starts in [lo, hi) may still be the one; lo is a line start.
  long long lo = part.index_begin;
  long long hi = part.index.size;
  while (lo < hi) {
    const long long mid = lo + (hi - lo) / 2;
    const long long start = line_start_from(part.index.fd, mid, part.index.size);
    if (start >= hi) {
      hi = mid;
      continue;
    }
    std::string line = line_at(part.index.fd, start, part.index.size);
    const std::string_view key = std::string_view(line).substr(0, line.find(' '));
    const int order = key.compare(lemma);
    if (order == 0) return line;
    if (order < 0) {
      lo = start + static_cast<long long>(line.size()) + 1;
    } else {
      hi = mid;
    }
  }
  return std::nullopt;
}

std::optional<LexicalEntry> WordNetLexicon::entry_for(const Part& part,
                                                      const std::string& lemma) const {
  const auto line = index_line(part, lemma);
  if (!line) return std::nullopt;
  const std::string file = "index." + part.name;
  // lemma pos synset_cnt p_cnt [ptr_symbol...] sense_cnt tagsense_cnt synset_offset...
  const auto tokens = split(*line);
  if (tokens.size() < 4) malformed(file, *line);
  const std::size_t synsets = to_count(tokens[2], 10, file, *line);
  const std::size_t pointers = to_count(tokens[3], 10, file, *line);
  const std::size_t first = 4 + pointers + 2;
  if (tokens.size() != first + synsets) malformed(file, *line);
  LexicalEntry entry;
  entry.lemma = spaced(tokens[0]);
  entry.sense_ids.assign(tokens.begin() + static_cast<std::ptrdiff_t>(first), tokens.end());
  return entry;
}

std::optional<LexicalEntry> WordNetLexicon::find_noun(std::string_view word) const {
  if (unavailable_) return std::nullopt;
  return find_in(nouns_, word);
}

std::optional<LexicalEntry> WordNetLexicon::find_verb(std::string_view word) const {
  if (verbs_unavailable_) return std::nullopt;
  return find_in(verbs_, word);
}

std::optional<LexicalEntry> WordNetLexicon::find_in(const Part& part, std::string_view word) const {
  if (word.size() > kMaxWordLength) return std::nullopt;
  const std::string form = wordnet_form(word);
  if (form.empty()) return std::nullopt;
  const auto forms = spellings(form);
  for (const auto& candidate : forms) {
    if (auto entry = entry_for(part, candidate)) return entry;
  }
  // WordNet's morphy: the exception list, then the part's suffix rules, on the last word.
  static constexpr std::pair<std::string_view, std::string_view> kNounSuffixes[] = {
      {"s", ""},      {"ses", "s"},   {"xes", "x"},   {"zes", "z"},
      {"ches", "ch"}, {"shes", "sh"}, {"men", "man"}, {"ies", "y"},
  };
  static constexpr std::pair<std::string_view, std::string_view> kVerbSuffixes[] = {
      {"s", ""},   {"ies", "y"}, {"es", "e"},  {"es", ""},
      {"ed", "e"}, {"ed", ""},   {"ing", "e"}, {"ing", ""},
  };
  const bool nouns = part.pos == 'n';
  for (const auto& candidate : forms) {
    if (auto it = part.exceptions.find(candidate); it != part.exceptions.end()) {
      for (const auto& base : it->second) {
        if (auto entry = entry_for(part, base)) return entry;
      }
    }
    if (nouns && ends_with(candidate, "ss")) continue;  // "glass" is not a plural
    const auto* first = nouns ? std::begin(kNounSuffixes) : std::begin(kVerbSuffixes);
    const auto* last = nouns ? std::end(kNounSuffixes) : std::end(kVerbSuffixes);
    for (const auto* rule = first; rule != last; ++rule) {
      const auto& [suffix, ending] = *rule;
      if (!ends_with(candidate, suffix)) continue;
      std::string base = candidate.substr(0, candidate.size() - suffix.size());
      base += ending;
      if (auto entry = entry_for(part, base)) return entry;
    }
  }
  return std::nullopt;
}

std::optional<LexicalSense> WordNetLexicon::sense(std::string_view id) const {
  if (unavailable_) return std::nullopt;
  return sense_in(nouns_, id);
}

std::optional<LexicalSense> WordNetLexicon::verb_sense(std::string_view id) const {
  if (verbs_unavailable_) return std::nullopt;
  return sense_in(verbs_, id);
}

std::optional<LexicalSense> WordNetLexicon::sense_in(const Part& part, std::string_view id) const {
  if (id.size() != 8) return std::nullopt;
  for (char c : id) {
    if (c < '0' || c > '9') return std::nullopt;
  }
  const std::string key(id);
  const std::string cache_key = part.pos + key;
  {
    std::lock_guard<std::mutex> lock(cache_mutex_);
    if (auto it = cache_.find(cache_key); it != cache_.end()) {
      cache_order_.splice(cache_order_.begin(), cache_order_, it->second);
      return it->second->second;
    }
  }
  const long long offset = std::stoll(key);
  if (offset >= part.data.size) return std::nullopt;
  const std::string file = "data." + part.name;
  const std::string line = line_at(part.data.fd, offset, part.data.size);
  // synset_offset lex_filenum ss_type w_cnt word lex_id [word lex_id...] p_cnt [ptr...] | gloss
  const auto bar = line.find(" | ");
  const auto tokens = split(std::string_view(line).substr(0, bar));
  if (tokens.empty() || tokens[0] != key) return std::nullopt;  // not the start of a synset
  if (tokens.size() < 4) malformed(file, line);
  LexicalSense sense;
  sense.id = key;
  const std::size_t words = to_count(tokens[3], 16, file, line);
  std::size_t at = 4;
  if (tokens.size() < at + 2 * words + 1) malformed(file, line);
  for (std::size_t w = 0; w < words; ++w, at += 2) sense.lemmas.push_back(spaced(tokens[at]));
  const std::size_t pointers = to_count(tokens[at++], 10, file, line);
  if (tokens.size() < at + 4 * pointers) malformed(file, line);
  for (std::size_t p = 0; p < pointers; ++p, at += 4) {
    const std::string& symbol = tokens[at];
    if ((symbol == "@" || symbol == "@i") && tokens[at + 2] == std::string(1, part.pos)) {
      sense.hypernyms.push_back(tokens[at + 1]);
    }
  }
  if (bar != std::string::npos) {
    sense.gloss = line.substr(bar + 3);
    while (!sense.gloss.empty() && sense.gloss.back() == ' ') sense.gloss.pop_back();
  }

  std::lock_guard<std::mutex> lock(cache_mutex_);
  if (cache_capacity_ > 0 && cache_.count(cache_key) == 0) {
    cache_order_.emplace_front(cache_key, sense);
    cache_[cache_key] = cache_order_.begin();
    if (cache_.size() > cache_capacity_) {
      cache_.erase(cache_order_.back().first);
      cache_order_.pop_back();
    }
  }
  return sense;
}

}  // namespace grasp
