#include "name_key.h"

#include <locale.h>
#include <wctype.h>

#include <algorithm>
#include <iterator>

#include "error.h"

namespace grasp {
namespace {

struct Range {
  char32_t first;
  char32_t last;
};

// The code points name_key drops: Unicode's P*, Z*, Cc and Cf, sorted.
constexpr Range kDropped[] = {
    // Unicode 14.0.0: 202 ranges, from tools/unicode_name_separators.py.
    {0x0, 0x23},        {0x25, 0x2A},       {0x2C, 0x2F},       {0x3A, 0x3B},
    {0x3F, 0x40},       {0x5B, 0x5D},       {0x5F, 0x5F},       {0x7B, 0x7B},
    {0x7D, 0x7D},       {0x7F, 0xA1},       {0xA7, 0xA7},       {0xAB, 0xAB},
    {0xAD, 0xAD},       {0xB6, 0xB7},       {0xBB, 0xBB},       {0xBF, 0xBF},
    {0x37E, 0x37E},     {0x387, 0x387},     {0x55A, 0x55F},     {0x589, 0x58A},
    {0x5BE, 0x5BE},     {0x5C0, 0x5C0},     {0x5C3, 0x5C3},     {0x5C6, 0x5C6},
    {0x5F3, 0x5F4},     {0x600, 0x605},     {0x609, 0x60A},     {0x60C, 0x60D},
    {0x61B, 0x61F},     {0x66A, 0x66D},     {0x6D4, 0x6D4},     {0x6DD, 0x6DD},
    {0x700, 0x70D},     {0x70F, 0x70F},     {0x7F7, 0x7F9},     {0x830, 0x83E},
    {0x85E, 0x85E},     {0x890, 0x891},     {0x8E2, 0x8E2},     {0x964, 0x965},
    {0x970, 0x970},     {0x9FD, 0x9FD},     {0xA76, 0xA76},     {0xAF0, 0xAF0},
    {0xC77, 0xC77},     {0xC84, 0xC84},     {0xDF4, 0xDF4},     {0xE4F, 0xE4F},
    {0xE5A, 0xE5B},     {0xF04, 0xF12},     {0xF14, 0xF14},     {0xF3A, 0xF3D},
    {0xF85, 0xF85},     {0xFD0, 0xFD4},     {0xFD9, 0xFDA},     {0x104A, 0x104F},
    {0x10FB, 0x10FB},   {0x1360, 0x1368},   {0x1400, 0x1400},   {0x166E, 0x166E},
    {0x1680, 0x1680},   {0x169B, 0x169C},   {0x16EB, 0x16ED},   {0x1735, 0x1736},
    {0x17D4, 0x17D6},   {0x17D8, 0x17DA},   {0x1800, 0x180A},   {0x180E, 0x180E},
    {0x1944, 0x1945},   {0x1A1E, 0x1A1F},   {0x1AA0, 0x1AA6},   {0x1AA8, 0x1AAD},
    {0x1B5A, 0x1B60},   {0x1B7D, 0x1B7E},   {0x1BFC, 0x1BFF},   {0x1C3B, 0x1C3F},
    {0x1C7E, 0x1C7F},   {0x1CC0, 0x1CC7},   {0x1CD3, 0x1CD3},   {0x2000, 0x2043},
    {0x2045, 0x2051},   {0x2053, 0x2064},   {0x2066, 0x206F},   {0x207D, 0x207E},
    {0x208D, 0x208E},   {0x2308, 0x230B},   {0x2329, 0x232A},   {0x2768, 0x2775},
    {0x27C5, 0x27C6},   {0x27E6, 0x27EF},   {0x2983, 0x2998},   {0x29D8, 0x29DB},
    {0x29FC, 0x29FD},   {0x2CF9, 0x2CFC},   {0x2CFE, 0x2CFF},   {0x2D70, 0x2D70},
    {0x2E00, 0x2E2E},   {0x2E30, 0x2E4F},   {0x2E52, 0x2E5D},   {0x3000, 0x3003},
    {0x3008, 0x3011},   {0x3014, 0x301F},   {0x3030, 0x3030},   {0x303D, 0x303D},
    {0x30A0, 0x30A0},   {0x30FB, 0x30FB},   {0xA4FE, 0xA4FF},   {0xA60D, 0xA60F},
    {0xA673, 0xA673},   {0xA67E, 0xA67E},   {0xA6F2, 0xA6F7},   {0xA874, 0xA877},
    {0xA8CE, 0xA8CF},   {0xA8F8, 0xA8FA},   {0xA8FC, 0xA8FC},   {0xA92E, 0xA92F},
    {0xA95F, 0xA95F},   {0xA9C1, 0xA9CD},   {0xA9DE, 0xA9DF},   {0xAA5C, 0xAA5F},
    {0xAADE, 0xAADF},   {0xAAF0, 0xAAF1},   {0xABEB, 0xABEB},   {0xFD3E, 0xFD3F},
    {0xFE10, 0xFE19},   {0xFE30, 0xFE52},   {0xFE54, 0xFE61},   {0xFE63, 0xFE63},
    {0xFE68, 0xFE68},   {0xFE6A, 0xFE6B},   {0xFEFF, 0xFEFF},   {0xFF01, 0xFF03},
    {0xFF05, 0xFF0A},   {0xFF0C, 0xFF0F},   {0xFF1A, 0xFF1B},   {0xFF1F, 0xFF20},
    {0xFF3B, 0xFF3D},   {0xFF3F, 0xFF3F},   {0xFF5B, 0xFF5B},   {0xFF5D, 0xFF5D},
    {0xFF5F, 0xFF65},   {0xFFF9, 0xFFFB},   {0x10100, 0x10102}, {0x1039F, 0x1039F},
    {0x103D0, 0x103D0}, {0x1056F, 0x1056F}, {0x10857, 0x10857}, {0x1091F, 0x1091F},
    {0x1093F, 0x1093F}, {0x10A50, 0x10A58}, {0x10A7F, 0x10A7F}, {0x10AF0, 0x10AF6},
    {0x10B39, 0x10B3F}, {0x10B99, 0x10B9C}, {0x10EAD, 0x10EAD}, {0x10F55, 0x10F59},
    {0x10F86, 0x10F89}, {0x11047, 0x1104D}, {0x110BB, 0x110C1}, {0x110CD, 0x110CD},
    {0x11140, 0x11143}, {0x11174, 0x11175}, {0x111C5, 0x111C8}, {0x111CD, 0x111CD},
    {0x111DB, 0x111DB}, {0x111DD, 0x111DF}, {0x11238, 0x1123D}, {0x112A9, 0x112A9},
    {0x1144B, 0x1144F}, {0x1145A, 0x1145B}, {0x1145D, 0x1145D}, {0x114C6, 0x114C6},
    {0x115C1, 0x115D7}, {0x11641, 0x11643}, {0x11660, 0x1166C}, {0x116B9, 0x116B9},
    {0x1173C, 0x1173E}, {0x1183B, 0x1183B}, {0x11944, 0x11946}, {0x119E2, 0x119E2},
    {0x11A3F, 0x11A46}, {0x11A9A, 0x11A9C}, {0x11A9E, 0x11AA2}, {0x11C41, 0x11C45},
    {0x11C70, 0x11C71}, {0x11EF7, 0x11EF8}, {0x11FFF, 0x11FFF}, {0x12470, 0x12474},
    {0x12FF1, 0x12FF2}, {0x13430, 0x13438}, {0x16A6E, 0x16A6F}, {0x16AF5, 0x16AF5},
    {0x16B37, 0x16B3B}, {0x16B44, 0x16B44}, {0x16E97, 0x16E9A}, {0x16FE2, 0x16FE2},
    {0x1BC9F, 0x1BCA3}, {0x1D173, 0x1D17A}, {0x1DA87, 0x1DA8B}, {0x1E95E, 0x1E95F},
    {0xE0001, 0xE0001}, {0xE0020, 0xE007F},
};

bool dropped(char32_t c) {
  const auto after =
      std::upper_bound(std::begin(kDropped), std::end(kDropped), c,
                       [](char32_t value, const Range& r) { return value < r.first; });
  return after != std::begin(kDropped) && c <= std::prev(after)->last;
}

// glibc's C.UTF-8, whose character classes cover Unicode (its "combining" class is the marks,
// Mn, Mc and Me, and the variation selectors).
locale_t utf8_locale() {
  static const locale_t utf8 = newlocale(LC_CTYPE_MASK, "C.UTF-8", static_cast<locale_t>(0));
  if (utf8 == static_cast<locale_t>(0)) {
    throw Error(ErrorCode::kInternal,
                "the C.UTF-8 locale is missing (libc-bin's /usr/lib/locale/C.utf8): names with "
                "non-ASCII letters cannot be compared");
  }
  return utf8;
}

char32_t fold(char32_t c) {
  if (c < 0x80) return c >= 'A' && c <= 'Z' ? c - 'A' + 'a' : c;
  const locale_t utf8 = utf8_locale();
  // Lowercase of uppercase is Unicode's simple case folding for all but a few letters ("ς" and
  // "σ" both fold to "σ"); a fold onto ASCII ("K" Kelvin to "k", "ı" to "i") is not taken.
  const auto folded =
      static_cast<char32_t>(towlower_l(towupper_l(static_cast<wint_t>(c), utf8), utf8));
  return folded < 0x80 ? c : folded;
}

bool continuation(unsigned char byte) { return (byte & 0xC0) == 0x80; }

// The code point of the UTF-8 sequence at text[i] and its length; length 0 when the bytes there
// are not one (a stray or missing continuation byte, an overlong form, a surrogate, past U+10FFFF).
std::size_t decode(std::string_view text, std::size_t i, char32_t& out) {
  const auto byte = [&](std::size_t k) { return static_cast<unsigned char>(text[i + k]); };
  const unsigned char lead = byte(0);
  std::size_t length = 0;
  char32_t c = 0;
  char32_t min = 0;
  if (lead >= 0xC2 && lead <= 0xDF) {
    length = 2, c = lead & 0x1F, min = 0x80;
  } else if (lead >= 0xE0 && lead <= 0xEF) {
    length = 3, c = lead & 0x0F, min = 0x800;
  } else if (lead >= 0xF0 && lead <= 0xF4) {
    length = 4, c = lead & 0x07, min = 0x10000;
  } else {
    return 0;
  }
  if (i + length > text.size()) return 0;
  for (std::size_t k = 1; k < length; ++k) {
    if (!continuation(byte(k))) return 0;
    c = (c << 6) | (byte(k) & 0x3F);
  }
  if (c < min || c > 0x10FFFF || (c >= 0xD800 && c <= 0xDFFF)) return 0;
  out = c;
  return length;
}

void append_utf8(std::string& out, char32_t c) {
  if (c < 0x80) {
    out.push_back(static_cast<char>(c));
  } else if (c < 0x800) {
    out.push_back(static_cast<char>(0xC0 | (c >> 6)));
    out.push_back(static_cast<char>(0x80 | (c & 0x3F)));
  } else if (c < 0x10000) {
    out.push_back(static_cast<char>(0xE0 | (c >> 12)));
    out.push_back(static_cast<char>(0x80 | ((c >> 6) & 0x3F)));
    out.push_back(static_cast<char>(0x80 | (c & 0x3F)));
  } else {
    out.push_back(static_cast<char>(0xF0 | (c >> 18)));
    out.push_back(static_cast<char>(0x80 | ((c >> 12) & 0x3F)));
    out.push_back(static_cast<char>(0x80 | ((c >> 6) & 0x3F)));
    out.push_back(static_cast<char>(0x80 | (c & 0x3F)));
  }
}

}  // namespace

std::string name_key(std::string_view name) {
  std::string key;
  key.reserve(name.size());
  for (std::size_t i = 0; i < name.size();) {
    char32_t c = static_cast<unsigned char>(name[i]);
    std::size_t length = 1;
    if (c >= 0x80) {
      length = decode(name, i, c);
      if (length == 0) {
        key.push_back(name[i++]);  // not UTF-8: kept as it is
        continue;
      }
    }
    i += length;
    if (!dropped(c)) append_utf8(key, fold(c));
  }
  return key;
}

void check_name(std::string_view text, std::string_view field) {
  if (text.size() > kMaxNameBytes) {
    throw Error(ErrorCode::kInvalidInput, std::string(field) + " is longer than " +
                                              std::to_string(kMaxNameBytes) + " bytes (" +
                                              std::to_string(text.size()) + ")");
  }
  check_characters(text, field, false);
}

void check_characters(std::string_view text, std::string_view field, bool line_breaks) {
  // Names that are not UTF-8 would all print as U+FFFD in JSON, one indistinguishable from
  // another, and none could be named back from what was printed.
  for (std::size_t i = 0; i < text.size();) {
    char32_t c = static_cast<unsigned char>(text[i]);
    const std::size_t length = c < 0x80 ? 1 : decode(text, i, c);
    if (length == 0) {
      throw Error(ErrorCode::kInvalidInput, std::string(field) + " is not UTF-8 (byte " +
                                                std::to_string(i + 1) + " of " +
                                                std::to_string(text.size()) + ")");
    }
    const bool line_break = c == '\t' || c == '\n' || c == '\r';
    if ((c < 0x20 && !(line_breaks && line_break)) || c == 0x7f || (c >= 0x80 && c <= 0x9f) ||
        c == 0x2028 || c == 0x2029) {
      // name_key drops them, so "mu\0g" would name the mug: refused on reads as on writes. The
      // C1 controls and the line separators break lines or drive terminals as the C0 ones do.
      throw Error(ErrorCode::kInvalidInput, std::string(field) + " has a control character");
    }
    if ((c >= 0x202a && c <= 0x202e) || (c >= 0x2066 && c <= 0x2069)) {
      // A bidirectional override or isolate shows a name other than it is ("\u202egnp.exe"
      // reads as "exe.png"), in the page, a list or a log.
      throw Error(ErrorCode::kInvalidInput,
                  std::string(field) +
                      " has a bidirectional control character, which would show "
                      "the name other than it is");
    }
    i += length;
  }
}

bool begins_with_combining_mark(std::string_view text) {
  static const wctype_t combining = wctype_l("combining", utf8_locale());
  if (combining == 0) {
    throw Error(ErrorCode::kInternal,
                "the C.UTF-8 locale has no \"combining\" class: names cannot be checked");
  }
  // The first character name_key keeps: an invisible one before the mark (U+200B, U+FEFF)
  // would hide it from the check, not from the eye.
  for (std::size_t i = 0; i < text.size();) {
    char32_t c = static_cast<unsigned char>(text[i]);
    const std::size_t length = c < 0x80 ? 1 : decode(text, i, c);
    if (length == 0) return false;
    if (!dropped(c)) {
      // A skin-tone modifier (U+1F3FB-U+1F3FF) is no mark, but it too joins the emoji before it.
      const bool skin_tone = c >= 0x1F3FB && c <= 0x1F3FF;
      return skin_tone || iswctype_l(static_cast<wint_t>(c), combining, utf8_locale()) != 0;
    }
    i += length;
  }
  return false;
}

namespace {

// Edit distance over bytes, a swap of two neighbours counting as one edit ("tripdo" is one from
// "tripod"), stopping at `limit` + 1.
std::size_t edit_distance(const std::string& a, const std::string& b, std::size_t limit) {
  const std::size_t gap = a.size() > b.size() ? a.size() - b.size() : b.size() - a.size();
  if (gap > limit) return limit + 1;
  std::vector<std::size_t> before(b.size() + 1), row(b.size() + 1), next(b.size() + 1);
  for (std::size_t j = 0; j <= b.size(); ++j) row[j] = j;
  for (std::size_t i = 1; i <= a.size(); ++i) {
    next[0] = i;
    std::size_t best = next[0];
    for (std::size_t j = 1; j <= b.size(); ++j) {
      next[j] =
          std::min({row[j] + 1, next[j - 1] + 1, row[j - 1] + (a[i - 1] == b[j - 1] ? 0 : 1)});
      if (i > 1 && j > 1 && a[i - 1] == b[j - 2] && a[i - 2] == b[j - 1]) {
        next[j] = std::min(next[j], before[j - 2] + 1);
      }
      best = std::min(best, next[j]);
    }
    if (best > limit) return limit + 1;
    before.swap(row);
    row.swap(next);
  }
  return row[b.size()];
}

}  // namespace

std::optional<std::string> nearest_name(std::string_view query,
                                        const std::vector<std::string>& names) {
  const std::string key = name_key(query);
  if (key.empty()) return std::nullopt;
  const std::size_t limit = std::min<std::size_t>(3, std::max<std::size_t>(1, key.size() / 4));
  std::optional<std::string> best;
  std::size_t best_distance = limit + 1;
  bool tied = false;
  for (const auto& name : names) {
    const std::string other = name_key(name);
    if (other == key) return std::nullopt;  // known: nothing to suggest
    const std::size_t d = edit_distance(key, other, limit);
    if (d < best_distance) {
      best_distance = d;
      best = name;
      tied = false;
    } else if (d == best_distance && best && name_key(*best) != other) {
      tied = true;
    }
  }
  if (!best || best_distance > limit || tied) return std::nullopt;
  return best;
}

}  // namespace grasp
