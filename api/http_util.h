#pragma once

#include <httplib.h>

#include <cstdint>
#include <optional>
#include <string>
#include <string_view>
#include <utility>
#include <vector>

#include "affordance_repository.h"
#include "json_codec.h"

namespace grasp::api {

void send_json(httplib::Response& response, int status, const Json& body);

// A strong ETag for a revision: "r12" in quotes.
std::string etag(std::int64_t revision);

// If-Match / If-None-Match as a storage precondition. invalid_input for an ETag we never issued;
// precondition_failed for a weak one in If-Match, which compares strongly (RFC 9110 13.1.1).
Precondition precondition_of(const httplib::Request& request);

// Refuses `key` (invalid_input, "unknown field", naming the known ones) unless it is one of
// `known`.
void refuse_unknown_field(const std::string& key, const std::vector<std::string_view>& known);

// Refuses (invalid_input, naming the known ones) a query parameter, a form part, or a key of
// `body` when one is given, that is none of `known`: a misspelt field ("purpse") must not be
// taken for an absent one and the request done without it.
void refuse_unknown_fields(const httplib::Request& request,
                           const std::vector<std::string_view>& known,
                           const nlohmann::json* body = nullptr);

// Whether a read's If-None-Match matches `revision`, so that 304 answers it: "*", or a list of
// ETags of which one is the revision's, compared weakly as RFC 9110 13.1.2 asks (W/"r7" matches).
bool none_match(const httplib::Request& request, std::int64_t revision);

// Percent-encodes everything but unreserved characters, for a path segment.
std::string encode_path_segment(const std::string& text);

// The query's pairs as the client wrote them, in order: `request.target` after '?', split at
// '&', each pair at its first '=', then percent-decoded ('+' is a space). Not httplib's
// `params`, which keeps one of two identical pairs (so "?object=a&object=a" cannot be refused),
// reads "a=b=c" as a=c, and holds a form-encoded body's fields too (a CSV sent by curl -d).
// A pair without a name ("?=x") is refused (invalid_input).
std::vector<std::pair<std::string, std::string>> query_pairs(const httplib::Request& request);

// The items of a comma-separated list of names, empty ones skipped ("a,b" -> {"a", "b"}).
std::vector<std::string_view> split_names(std::string_view list);

// One parameter of a route's declared query (the route table's comma list): "object", "subject[]"
// for one that takes a list (the parameter repeated, or items joined by commas),
// "limit=1..10000" for a whole number in those bounds (query_count reads it), or
// "layout=reference|tasks" for one of those words, the first when absent (query_choice reads
// it). The OpenAPI document types each so.
struct DeclaredParameter {
  std::string_view name;
  bool list = false;
  bool whole_number = false;
  std::uint64_t least = 0;
  std::uint64_t most = 0;
  std::vector<std::string_view> choices;  // the first is the default
};
// A malformed entry (a range that is not "digits..digits", least > most, an empty choice) is a
// logic_error: the table is the program's own.
std::vector<DeclaredParameter> declared_parameters(std::string_view declared);

// While alive, the query parameters the route being answered on this thread declares in the
// route table (declared_parameters' form): reading any other, or a list's as one value or one
// value's as a list, is an internal error (500), since the table would refuse every request that
// sends it or document it wrongly. Without one (a route that checks its own fields), any may be
// read.
class DeclaredQuery {
 public:
  explicit DeclaredQuery(const char* names);
  ~DeclaredQuery();
  DeclaredQuery(const DeclaredQuery&) = delete;
  DeclaredQuery& operator=(const DeclaredQuery&) = delete;

 private:
  const char* previous_;
};

// Every value the query gives the list parameter `key`, in order (each may hold commas).
std::vector<std::string> query_values(const httplib::Request& request, std::string_view key);

// The query parameter, or `fallback` when absent.
std::string query_or(const httplib::Request& request, const char* key, const std::string& fallback);

// A field that takes one value: the query parameter `key`, nullopt when absent. Given twice it is
// refused (invalid_input), since which of the two was meant cannot be told.
std::optional<std::string> query_param(const httplib::Request& request, const char* key);

// "12" as a number: digits only (no sign or space, which strtoull would take), at most 19 of
// them, so that it fits; nullopt otherwise.
std::optional<std::uint64_t> digits_value(std::string_view text);

// A whole-number parameter ("limit=1..10000" in the table): its value, nullopt when absent. Not
// digits (a sign, a space), or outside its bounds, is refused (invalid_input) naming them.
std::optional<std::uint64_t> query_count(const httplib::Request& request, const char* key);

// A parameter of declared words ("layout=reference|tasks"): its value, the first word when
// absent; any other value is refused (invalid_input) naming the words.
std::string query_choice(const httplib::Request& request, const char* key);

// "Content-Type 'T'" for a refusal's message, T as the client wrote it but its media type in
// lower case (the connection layer respells curl -d's form type so that the HTTP library leaves
// it unparsed), and for that form type "(curl -d's default)".
std::string content_type_phrase(const httplib::Request& request);

// A field of a form that takes one value: its multipart part `key` (a multipart body), else the
// query parameter; nullopt when neither. Two parts, or two parameters, of that name are refused.
std::optional<std::string> form_field(const httplib::Request& request, const char* key);

}  // namespace grasp::api
