#pragma once

#include <string>
#include <string_view>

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

}  // namespace grasp
