#pragma once

#include <cstddef>
#include <optional>
#include <string>
#include <string_view>
#include <vector>

namespace grasp {

// Folds a name for forgiving comparison of object names, aliases and grasp-type names. The UTF-8
// is decoded and letters are case-folded (lowercase of uppercase: "Über" == "über", "ΟΔΟΣ" ==
// "οδος"); Unicode punctuation, spaces, control and format characters are dropped
// ("Prismatic_2-finger" -> "prismatic2finger", "«coffee mug»" -> "coffeemug"). Letters, digits,
// marks and other symbols are kept: "über" != "ber", "🍎apple" != "apple", "C++" != "C". Bytes
// that are not UTF-8 are kept as they are, never dropped. A non-ASCII letter never folds onto an
// ASCII one (the Kelvin sign stays itself, not 'k'), so these keys tell names apart at least as
// finely as the ASCII-only keys stored before them. Case folding needs glibc's C.UTF-8 locale
// (Debian's libc-bin ships it); without it a name with a non-ASCII character is an internal error.
std::string name_key(std::string_view name);

// The longest name the server takes, in bytes of UTF-8: object names and aliases, and the object,
// subject and source of a recognition or an annotation. Far above WordNet's longest lemma (about
// 70), and it bounds what one request costs in lookups and in the echo of the name in its answer.
constexpr std::size_t kMaxNameBytes = 100;

// The one of `names` nearest to `query` by edit distance over their name_key()s, for a "did you
// mean": within a quarter of the query's length (at least 1, at most 3), and only when no other
// name is as near; nullopt otherwise.
std::optional<std::string> nearest_name(std::string_view query,
                                        const std::vector<std::string>& names);

// invalid_input naming `field` and the limit ("object is longer than 100 bytes (101)") when `text`
// is longer than kMaxNameBytes, naming the byte when it is not UTF-8, and when it holds an ASCII
// control character (a tab included; callers trim a name's surrounding spaces and tabs first).
void check_name(std::string_view text, std::string_view field);

// check_name's checks of its characters alone, at any length: UTF-8, no control character (a
// tab, line feed or carriage return allowed where `line_breaks`), no bidirectional control.
void check_characters(std::string_view text, std::string_view field, bool line_breaks);

// Whether `text` begins with a combining mark (U+0301), a variation selector (U+FE0F) or a
// skin-tone modifier (U+1F3FB), leading characters name_key drops aside: shown
// after a quote, a comma or another name it joins that character, and a name of only such marks
// shows as nothing at all.
bool begins_with_combining_mark(std::string_view text);

}  // namespace grasp
