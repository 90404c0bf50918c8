// The connection layer's pure parts: a request head's parsing and framing rules, the chunked
// body decoder, the multipart check, and route matching without std::regex.
#include <gtest/gtest.h>

#include <cstdint>
#include <stdexcept>
#include <string>
#include <utility>
#include <variant>
#include <vector>

#include "chunked_body.h"
#include "error.h"
#include "expect_error.h"
#include "http_server.h"
#include "http_util.h"
#include "multipart_check.h"
#include "request_head.h"

namespace grasp::api {
namespace {

std::variant<RequestHead, Refusal> parse(const std::string& head) {
  return parse_request_head(head, HeadLimits{});
}

RequestHead accepted(const std::string& head) {
  auto parsed = parse(head);
  if (auto* refusal = std::get_if<Refusal>(&parsed)) {
    ADD_FAILURE() << "refused " << refusal->status << ": " << refusal->message;
    return {};
  }
  return std::get<RequestHead>(parsed);
}

// The refusal's status; 0 when the head was accepted.
int refused(const std::string& head) {
  auto parsed = parse(head);
  auto* refusal = std::get_if<Refusal>(&parsed);
  return refusal ? refusal->status : 0;
}

const std::string kHost = "Host: x\r\n";

TEST(RequestHeadTest, ReadsTheRequestLineHeadersAndFraming) {
  const RequestHead head = accepted("PUT /v1/objects/mug?x=1 HTTP/1.1\r\n" + kHost +
                                    "Content-Length: 12\r\nX-Thing:  spaced value \t\r\n\r\n");
  EXPECT_EQ(head.method, "PUT");
  EXPECT_EQ(head.target, "/v1/objects/mug?x=1");
  EXPECT_EQ(head.path, "/v1/objects/mug");
  EXPECT_EQ(head.framing, BodyFraming::kLength);
  EXPECT_EQ(head.content_length, 12u);
  EXPECT_EQ(head.header("x-thing"), "spaced value");
  EXPECT_TRUE(head.keep_alive);
  EXPECT_FALSE(head.header("Missing"));

  const RequestHead chunked =
      accepted("POST / HTTP/1.1\r\n" + kHost + "Transfer-Encoding: Chunked\r\n\r\n");
  EXPECT_EQ(chunked.framing, BodyFraming::kChunked);
  EXPECT_EQ(accepted("GET / HTTP/1.1\r\n" + kHost + "\r\n").framing, BodyFraming::kNone);
  // Identical lengths, repeated or listed, are one length (RFC 9110 section 8.6).
  EXPECT_EQ(
      accepted("POST / HTTP/1.1\r\n" + kHost + "Content-Length: 5\r\nContent-Length: 5, 5\r\n\r\n")
          .content_length,
      5u);
}

TEST(RequestHeadTest, KeepAliveFollowsTheVersionAndConnection) {
  EXPECT_FALSE(accepted("GET / HTTP/1.1\r\n" + kHost + "Connection: close\r\n\r\n").keep_alive);
  EXPECT_FALSE(accepted("GET / HTTP/1.0\r\n\r\n").keep_alive);
  EXPECT_TRUE(accepted("GET / HTTP/1.0\r\nConnection: Keep-Alive\r\n\r\n").keep_alive);
  EXPECT_TRUE(
      accepted("GET / HTTP/1.1\r\n" + kHost + "Connection: keep-alive, TE\r\n\r\n").keep_alive);
}

TEST(RequestHeadTest, AmbiguousFramingIsRefused) {
  const std::string post = "POST / HTTP/1.1\r\n" + kHost;
  for (const char* headers :
       {"Content-Length: 5\r\nContent-Length: 6\r\n", "Content-Length: 5, 6\r\n",
        "Content-Length: -1\r\n", "Content-Length: 12abc\r\n", "Content-Length: \r\n",
        "Content-Length: 18446744073709551616\r\n", "Content-Length: +5\r\n",
        "Transfer-Encoding: gzip, chunked\r\n", "Transfer-Encoding: chunked, chunked\r\n",
        "Transfer-Encoding: identity\r\n", "Transfer-Encoding: chunked\r\nContent-Length: 3\r\n",
        "Transfer-Encoding: chunked\r\nTransfer-Encoding: gzip\r\n"}) {
    SCOPED_TRACE(headers);
    EXPECT_EQ(refused(post + headers + "\r\n"), 400);
  }
  EXPECT_EQ(refused("POST / HTTP/1.0\r\nTransfer-Encoding: chunked\r\n\r\n"), 400);
  // 1*DIGIT: leading zeros are a length like any other, however many.
  EXPECT_EQ(accepted(post + "Content-Length: 00000000000000000002\r\n\r\n").content_length, 2u);
  EXPECT_EQ(accepted(post + "Content-Length: 000\r\n\r\n").content_length, 0u);
  EXPECT_EQ(refused(post + "Content-Length: 0018446744073709551616\r\n\r\n"), 400);
}

// A field of one value sent twice: the server would read the first, a proxy perhaps the last.
TEST(RequestHeadTest, AFieldOfOneValueSentTwiceIsRefused) {
  const std::string post = "POST / HTTP/1.1\r\n" + kHost;
  for (const char* name : {"Authorization", "Content-Type"}) {
    SCOPED_TRACE(name);
    const std::string twice = std::string(name) + ": a\r\n" + name + ": b\r\n";
    auto parsed = parse(post + twice + "Content-Length: 0\r\n\r\n");
    const auto* refusal = std::get_if<Refusal>(&parsed);
    ASSERT_NE(refusal, nullptr);
    EXPECT_EQ(refusal->status, 400);
    EXPECT_EQ(refusal->message, std::string("the request has more than one ") + name + " header");
  }
  // In another case it is the same field.
  EXPECT_EQ(refused(post + "Authorization: Bearer A\r\nauthorization: Bearer B\r\n\r\n"), 400);
  EXPECT_EQ(
      accepted(post + "Authorization: Bearer A\r\nAccept: a\r\nAccept: b\r\n\r\n").content_length,
      0u);
}

TEST(RequestHeadTest, MalformedHeadsAreRefused) {
  for (const std::string& head : {
           std::string("GET /\r\n\r\n"),                            // no version
           std::string("GET  / HTTP/1.1\r\n" + kHost + "\r\n"),     // two spaces
           std::string("GET / HTTP/1.1 \r\n" + kHost + "\r\n"),     // trailing space
           std::string("GET / HTTP/1.1\n" + kHost + "\r\n"),        // bare LF
           std::string("GET / HTTP/1.1\r\nHost: x\rY: z\r\n\r\n"),  // bare CR
           std::string("GET / HTTP/1.1\r\n" + kHost + " folded\r\n\r\n"),
           std::string("GET / HTTP/1.1\r\n" + kHost + "Name : value\r\n\r\n"),
           std::string("GET / HTTP/1.1\r\n" + kHost + "No colon\r\n\r\n"),
           std::string("GET / HTTP/1.1\r\n" + kHost + "X: a\x01z\r\n\r\n"),
           std::string("GET / HTTP/1.1\r\n\r\n"),                       // no Host
           std::string("GET / HTTP/1.1\r\n" + kHost + kHost + "\r\n"),  // two Hosts
           std::string("G(T / HTTP/1.1\r\n" + kHost + "\r\n"),          // not a token
           std::string("GET relative HTTP/1.1\r\n" + kHost + "\r\n"),   // not a path
           std::string("GET /a\x7f HTTP/1.1\r\n" + kHost + "\r\n"),     // control character
           std::string("GET / FTP/1.1\r\n" + kHost + "\r\n"),
       }) {
    SCOPED_TRACE(head);
    EXPECT_EQ(refused(head), 400);
  }
  EXPECT_EQ(refused("GET / HTTP/2.0\r\n" + kHost + "\r\n"), 505);
  EXPECT_EQ(refused("POST / HTTP/1.1\r\n" + kHost + "Expect: something\r\n\r\n"), 417);
  EXPECT_EQ(refused("POST / HTTP/1.1\r\n" + kHost + "Content-Encoding: gzip\r\n\r\n"), 415);
}

// An empty If-Match would reach the handlers as no If-Match (their library drops a header
// without a value): a write meant to be conditional would be made unconditionally.
TEST(RequestHeadTest, AnEmptyIfMatchIsRefused) {
  for (const char* line : {"If-Match:\r\n", "If-Match:  \r\n", "If-Match: ,\r\n"}) {
    SCOPED_TRACE(line);
    const auto parsed = parse("PUT /v1/objects/mug HTTP/1.1\r\n" + kHost + line + "\r\n");
    const auto* refusal = std::get_if<Refusal>(&parsed);
    ASSERT_NE(refusal, nullptr);
    EXPECT_EQ(refusal->status, 400);
    EXPECT_NE(refusal->message.find("If-Match is empty"), std::string::npos);
  }
  EXPECT_EQ(refused("PUT /v1/objects/mug HTTP/1.1\r\n" + kHost + "If-Match: \"r1\"\r\n\r\n"), 0);
}

TEST(RequestHeadTest, LimitsGive414And431) {
  EXPECT_EQ(refused("GET /" + std::string(9000, 'a') + " HTTP/1.1\r\n" + kHost + "\r\n"), 414);
  std::string many = "GET / HTTP/1.1\r\n" + kHost;
  for (int i = 0; i < 100; ++i) many += "X-" + std::to_string(i) + ": v\r\n";
  EXPECT_EQ(refused(many + "\r\n"), 431);
  EXPECT_EQ(refused("GET / HTTP/1.1\r\n" + kHost + "X: " + std::string(40000, 'v') + "\r\n\r\n"),
            431);
  // One line past what the handlers' library reads, inside the head's limit.
  EXPECT_EQ(refused("GET / HTTP/1.1\r\n" + kHost + "Range: " + std::string(8200, '0') + "\r\n\r\n"),
            431);
  const std::string longest = "X: " + std::string(8190 - 3, 'v');
  EXPECT_TRUE(std::holds_alternative<RequestHead>(
      parse_request_head("GET / HTTP/1.1\r\n" + kHost + longest + "\r\n\r\n", HeadLimits{})));
  EXPECT_EQ(refused("GET / HTTP/1.1\r\n" + kHost + longest + "v\r\n\r\n"), 431);
}

TEST(RequestHeadTest, AnAbsoluteTargetIsReducedToItsPath) {
  EXPECT_EQ(
      accepted("GET http://example.org:8080/v1/objects?x=1 HTTP/1.1\r\n" + kHost + "\r\n").target,
      "/v1/objects?x=1");
  EXPECT_EQ(accepted("GET http://example.org HTTP/1.1\r\n" + kHost + "\r\n").target, "/");
  // The fragment ends the authority: this is "/", not /v1/objects.
  EXPECT_EQ(accepted("GET http://example.org#/v1/objects HTTP/1.1\r\n" + kHost + "\r\n").target,
            "/");
}

// A '?' inside the query goes on as %3F (the library refuses a second '?'); a fragment goes.
TEST(RequestHeadTest, AQuestionMarkInTheQueryIsEncodedAndAFragmentDropped) {
  const RequestHead head = accepted("GET /v1/objects?a?b=c?d HTTP/1.1\r\n" + kHost + "\r\n");
  EXPECT_EQ(head.target, "/v1/objects?a%3Fb=c%3Fd");
  EXPECT_EQ(head.path, "/v1/objects");
  const RequestHead fragment = accepted("GET /v1/objects?x=1#top?y HTTP/1.1\r\n" + kHost + "\r\n");
  EXPECT_EQ(fragment.target, "/v1/objects?x=1");
  EXPECT_EQ(accepted("GET /index.html#x HTTP/1.1\r\n" + kHost + "\r\n").path, "/index.html");
  // In the path as in the query, only %XX decodes: a '%' that begins none is a '%'.
  const RequestHead percent =
      accepted("GET /v1/objects/m%u0075g%41%4 HTTP/1.1\r\n" + kHost + "\r\n");
  EXPECT_EQ(percent.path, "/v1/objects/m%25u0075g%41%254");
  EXPECT_EQ(accepted("GET /a%zz?b=%u HTTP/1.1\r\n" + kHost + "\r\n").target, "/a%25zz?b=%u");
}

// The query as written: '&' splits pairs, the first '=' splits a pair, only %XX and '+' decode.
TEST(QueryPairsTest, ReadsThePairsAsWritten) {
  httplib::Request request;
  request.target = "/v1/annotations?object=a=b&&subject=x%2Cy&subject=x%2Cy&source=%u0041+%zz%4&";
  const auto pairs = query_pairs(request);
  const std::vector<std::pair<std::string, std::string>> expected = {
      {"object", "a=b"}, {"subject", "x,y"}, {"subject", "x,y"}, {"source", "%u0041 %zz%4"}};
  EXPECT_EQ(pairs, expected);
  EXPECT_EQ(query_values(request, "subject"), (std::vector<std::string>{"x,y", "x,y"}));
  EXPECT_EQ(query_param(request, "object"), "a=b");
  EXPECT_FALSE(query_param(request, "purpose"));
  EXPECT_THROW(query_param(request, "subject"), Error);  // twice, though the same
  request.target = "/health?%00=%ff&flag";
  EXPECT_EQ(query_pairs(request), (std::vector<std::pair<std::string, std::string>>{
                                      {std::string(1, '\0'), "\xff"}, {"flag", ""}}));
  request.target = "/health?=x";
  EXPECT_THROW(query_pairs(request), Error);
  request.target = "/health";
  EXPECT_TRUE(query_pairs(request).empty());
}

// A handler may read only what its route declares; the guard ends with its scope.
TEST(QueryPairsTest, AParameterTheRouteDoesNotDeclareIsAnInternalError) {
  httplib::Request request;
  request.target = "/v1/annotations?object=mug";
  {
    const DeclaredQuery declared("limit,object");
    EXPECT_EQ(query_param(request, "object"), "mug");
    EXPECT_FALSE(query_param(request, "limit"));
    try {
      query_param(request, "subject");
      ADD_FAILURE() << "read";
    } catch (const Error& e) {
      EXPECT_EQ(e.code(), ErrorCode::kInternal);
      EXPECT_NE(std::string(e.what()).find("\"subject\""), std::string::npos);
    }
  }
  EXPECT_FALSE(query_param(request, "subject"));
  // A list is declared "name[]", and read only as a list; one value only as one.
  {
    const DeclaredQuery declared("object,subject[]");
    EXPECT_TRUE(query_values(request, "subject").empty());
    EXPECT_GRASP_ERROR(query_values(request, "object"), ErrorCode::kInternal, "as a list");
    EXPECT_GRASP_ERROR(query_param(request, "subject"), ErrorCode::kInternal, "as one value");
  }
  const auto parameters = declared_parameters("object,subject[],,limit");
  ASSERT_EQ(parameters.size(), 3u);
  EXPECT_EQ(parameters[1].name, "subject");
  EXPECT_TRUE(parameters[1].list);
  EXPECT_FALSE(parameters[2].list);
}

// "limit=1..10000" declares a whole number in those bounds: query_count reads it, refusing what
// is not digits or outside them, and a number read where none is declared is an internal error.
TEST(QueryPairsTest, AWholeNumberIsReadWithinItsDeclaredBounds) {
  const auto parameters = declared_parameters("limit=1..10000,object,offset=0..0");
  ASSERT_EQ(parameters.size(), 3u);
  EXPECT_EQ(parameters[0].name, "limit");
  EXPECT_TRUE(parameters[0].whole_number);
  EXPECT_FALSE(parameters[0].list);
  EXPECT_EQ(parameters[0].least, 1u);
  EXPECT_EQ(parameters[0].most, 10000u);
  EXPECT_FALSE(parameters[1].whole_number);
  EXPECT_EQ(parameters[2].most, 0u);
  for (const char* wrong : {"limit=", "limit=1..", "limit=..9", "limit=9..1", "limit=-1..5",
                            "limit=1..99999999999999999999", "layout=a||b", "layout=a|"}) {
    EXPECT_THROW(declared_parameters(wrong), std::logic_error) << wrong;
  }

  httplib::Request request;
  const DeclaredQuery declared("limit=1..10000,object");
  for (const auto& [query, expected] : std::vector<std::pair<std::string, std::uint64_t>>{
           {"limit=1", 1}, {"limit=10000", 10000}, {"limit=0042", 42}}) {
    request.target = "/v1/annotations?" + query;
    EXPECT_EQ(query_count(request, "limit"), expected) << query;
  }
  request.target = "/v1/annotations";
  EXPECT_FALSE(query_count(request, "limit"));
  for (const char* query : {"limit=0", "limit=10001", "limit=%2B5", "limit=%205",
                            "limit=", "limit=1e3", "limit=99999999999999999999"}) {
    request.target = std::string("/v1/annotations?") + query;
    EXPECT_GRASP_ERROR(query_count(request, "limit"), ErrorCode::kInvalidInput,
                       "limit must be a whole number from 1 to 10000");
  }
  request.target = "/v1/annotations?object=3";
  EXPECT_GRASP_ERROR(query_count(request, "object"), ErrorCode::kInternal, "with bounds");
}

// "layout=reference|tasks" declares words: query_choice answers the one given, the first when
// absent, and refuses any other naming them all.
TEST(QueryPairsTest, AChoiceIsOneOfItsDeclaredWords) {
  const auto parameters = declared_parameters("layout=reference|tasks,format=json|text|csv,x=one");
  ASSERT_EQ(parameters.size(), 3u);
  EXPECT_EQ(parameters[0].choices, (std::vector<std::string_view>{"reference", "tasks"}));
  EXPECT_FALSE(parameters[0].whole_number);
  EXPECT_EQ(parameters[2].choices, (std::vector<std::string_view>{"one"}));

  httplib::Request request;
  const DeclaredQuery declared("layout=reference|tasks,format=json|text|csv,object");
  request.target = "/v1/affordances.csv";
  EXPECT_EQ(query_choice(request, "layout"), "reference");
  request.target = "/v1/affordances.csv?layout=tasks&format=csv";
  EXPECT_EQ(query_choice(request, "layout"), "tasks");
  EXPECT_EQ(query_choice(request, "format"), "csv");
  request.target = "/v1/affordances.csv?layout=Tasks&format=xml";
  EXPECT_GRASP_ERROR(query_choice(request, "layout"), ErrorCode::kInvalidInput,
                     "layout must be \"reference\" or \"tasks\", not 'Tasks'");
  EXPECT_GRASP_ERROR(query_choice(request, "format"), ErrorCode::kInvalidInput,
                     "format must be \"json\", \"text\" or \"csv\", not 'xml'");
  EXPECT_GRASP_ERROR(query_choice(request, "object"), ErrorCode::kInternal, "some words");
}

TEST(RequestHeadTest, ExpectContinueIsNoted) {
  EXPECT_TRUE(
      accepted("PUT / HTTP/1.1\r\n" + kHost + "Expect: 100-Continue\r\nContent-Length: 3\r\n\r\n")
          .expect_continue);
}

TEST(RequestHeadTest, FindHeadEndFindsTheBlankLine) {
  EXPECT_FALSE(find_head_end("GET / HTTP/1.1\r\nHost: x\r\n"));
  EXPECT_EQ(find_head_end("GET / HTTP/1.1\r\n\r\nBODY"), 18u);
  // Bare LF heads are found, so that they are refused instead of waited for.
  EXPECT_EQ(find_head_end("GET / HTTP/1.1\n\nBODY"), 16u);
}

TEST(RequestHeadTest, TheNormalizedHeadCarriesOneLengthAndNoCoding) {
  const RequestHead head =
      accepted("POST /x HTTP/1.1\r\n" + kHost +
               "Transfer-Encoding: chunked\r\nExpect: 100-continue\r\nA: b\r\n\r\n");
  EXPECT_EQ(normalized_head(head, 7),
            "POST /x HTTP/1.1\r\nHost: x\r\nA: b\r\nContent-Length: 7\r\n\r\n");
  // A POST without a body has an empty one (RFC 9112 section 6.3), said explicitly.
  EXPECT_EQ(normalized_head(accepted("DELETE /x HTTP/1.1\r\n" + kHost + "\r\n"), 0),
            "DELETE /x HTTP/1.1\r\nHost: x\r\nContent-Length: 0\r\n\r\n");
  EXPECT_EQ(normalized_head(accepted("GET /x HTTP/1.1\r\n" + kHost + "\r\n"), 0),
            "GET /x HTTP/1.1\r\nHost: x\r\n\r\n");
  // Connection as read, whatever its spelling (the library compares it byte for byte).
  EXPECT_EQ(normalized_head(accepted("GET /x HTTP/1.0\r\nConnection: keep-alive\r\n\r\n"), 0),
            "GET /x HTTP/1.0\r\nConnection: Keep-Alive\r\n\r\n");
  EXPECT_EQ(
      normalized_head(accepted("GET /x HTTP/1.1\r\n" + kHost + "Connection: Close, TE\r\n\r\n"), 0),
      "GET /x HTTP/1.1\r\nHost: x\r\nConnection: close\r\n\r\n");
  // Ranges are not served: every answer is whole.
  EXPECT_EQ(normalized_head(accepted("GET /x HTTP/1.1\r\n" + kHost +
                                     "Range: bytes=0-0,0-\r\nIf-Range: \"r1\"\r\n\r\n"),
                            0),
            "GET /x HTTP/1.1\r\nHost: x\r\n\r\n");
}

TEST(RequestHeadTest, AMultipartContentTypeKeepsOnlyItsBoundary) {
  EXPECT_EQ(normalized_content_type("multipart/form-data; boundary=XyZ; charset=utf-8"),
            "multipart/form-data; boundary=XyZ");
  EXPECT_EQ(normalized_content_type("Multipart/Form-Data;charset=utf-8; BOUNDARY=\"a b\""),
            "multipart/form-data; boundary=\"a b\"");
  EXPECT_EQ(normalized_content_type("multipart/form-data; boundary=XyZ"),
            "multipart/form-data; boundary=XyZ");
  EXPECT_EQ(normalized_content_type("multipart/form-data"), "multipart/form-data");
  EXPECT_EQ(normalized_content_type("application/json; charset=utf-8"),
            "application/json; charset=utf-8");
  EXPECT_EQ(normalized_content_type("Image/JPEG"), "image/jpeg");
  EXPECT_EQ(normalized_content_type("Application/JSON; Charset=UTF-8"),
            "application/json; Charset=UTF-8");
  // Not parsed as a form by the library (which would refuse one over 8 KiB): no route reads one.
  EXPECT_EQ(normalized_content_type("application/x-www-form-urlencoded"),
            "Application/x-www-form-urlencoded");
  EXPECT_EQ(normalized_content_type("APPLICATION/X-WWW-FORM-URLENCODED; charset=utf-8"),
            "Application/x-www-form-urlencoded; charset=utf-8");
  const RequestHead head =
      accepted("POST /x HTTP/1.1\r\n" + kHost +
               "Content-Type: multipart/form-data; boundary=B; charset=utf-8\r\n"
               "Content-Length: 3\r\n\r\n");
  EXPECT_EQ(normalized_head(head, 3),
            "POST /x HTTP/1.1\r\nHost: x\r\nContent-Type: multipart/form-data; boundary=B\r\n"
            "Content-Length: 3\r\n\r\n");
}

// Feeds `input` to a decoder in pieces of `step` bytes.
struct Decoded {
  ChunkedBody::State state;
  std::string body;
  std::size_t consumed = 0;
};

Decoded decode(const std::string& input, std::size_t step, std::size_t max_body = 1000) {
  ChunkedBody decoder(max_body);
  Decoded out{ChunkedBody::State::kMore, {}, 0};
  while (out.consumed < input.size() && decoder.state() == ChunkedBody::State::kMore) {
    const std::size_t n = std::min(step, input.size() - out.consumed);
    const std::size_t used =
        decoder.feed(std::string_view(input).substr(out.consumed, n), out.body);
    out.consumed += used;
    if (used < n) break;
  }
  out.state = decoder.state();
  return out;
}

TEST(ChunkedBodyTest, DecodesInAnyPiecesAndStopsAtTheEnd) {
  const std::string body = "5\r\nhello\r\n6;ext=1\r\n world\r\n0\r\nTrailer: t\r\n\r\n";
  for (std::size_t step : {1u, 2u, 7u, 1000u}) {
    SCOPED_TRACE(step);
    const Decoded d = decode(body + "GET / HTTP/1.1", step);
    EXPECT_EQ(d.state, ChunkedBody::State::kDone);
    EXPECT_EQ(d.body, "hello world");
    EXPECT_EQ(d.consumed, body.size());  // the pipelined request after it stays unread
  }
  EXPECT_EQ(decode("A\r\n0123456789\r\n0\r\n\r\n", 3).body, "0123456789");
  // Extensions as RFC 9112 7.1.1 writes them, blanks around ';' and '=', quoted values.
  EXPECT_EQ(decode("2 ; a = \"q\\\"x;y\" ;b\r\nab\r\n0;z=1\r\nX-Sum:\t1\r\n\r\n", 4).state,
            ChunkedBody::State::kDone);
  // Blanks at the end of the line, after a name, a value or the size alone, are taken alike.
  for (const char* line : {"2 ", "2;a ", "2;a=b ", "2;a=\"b\" \t"}) {
    SCOPED_TRACE(line);
    EXPECT_EQ(decode(std::string(line) + "\r\nab\r\n0\r\n\r\n", 3).state,
              ChunkedBody::State::kDone);
  }
}

TEST(ChunkedBodyTest, RefusesMalformedChunksAndTooMuch) {
  for (const char* bad :
       {"x\r\n", "\r\n", "5\nhello\r\n0\r\n\r\n", "5\r\nhelloX\r\n", "5\r\nhello\n0\r\n\r\n",
        "5;\n", "1234567890abcdef0\r\n", "0\r\nTrailer\n\r\n", "-1\r\n",
        // Not extensions: junk after the size, no name, a control character, an open quote.
        "2 zz\r\n{}\r\n0\r\n\r\n", "2;\r\n{}\r\n0\r\n\r\n", "2;a=\x01\r\n{}\r\n0\r\n\r\n",
        "2;a=\"b\r\n{}\r\n0\r\n\r\n", "2 x\r\n{}\r\n0\r\n\r\n", "2;a b\r\n{}\r\n0\r\n\r\n",
        // Not a field: no colon, a folded line, a name with a space.
        "0\r\ngarbage\r\n\r\n", "0\r\nX: a\r\n folded\r\n\r\n", "0\r\nX Y: a\r\n\r\n"}) {
    SCOPED_TRACE(bad);
    EXPECT_EQ(decode(bad, 1).state, ChunkedBody::State::kMalformed);
  }
  EXPECT_EQ(decode("3e8\r\n", 1, 999).state, ChunkedBody::State::kTooLarge);
  EXPECT_EQ(decode("1f4\r\n" + std::string(500, 'a') + "\r\n1f5\r\n", 64, 999).state,
            ChunkedBody::State::kTooLarge);
  EXPECT_EQ(decode("3e8\r\n" + std::string(1000, 'a') + "\r\n0\r\n\r\n", 64, 1000).state,
            ChunkedBody::State::kDone);
  EXPECT_EQ(decode("1\r\na\r\n0\r\n" + std::string(9000, 'T') + "\r\n\r\n", 100).state,
            ChunkedBody::State::kMalformed);
}

std::string form(const std::string& parts) { return parts + "--b--\r\n"; }
std::string part(const std::string& name, const std::string& data) {
  return "--b\r\nContent-Disposition: form-data; name=\"" + name + "\"\r\n\r\n" + data + "\r\n";
}

TEST(MultipartCheckTest, AcceptsWellFormedFormsAndSaysWhatIsWrong) {
  const std::string type = "multipart/form-data; boundary=b";
  EXPECT_FALSE(check_multipart(type, form(part("image", "bytes") + part("object", "mug"))));
  EXPECT_FALSE(check_multipart("multipart/form-data; boundary=\"b\"", form(part("a", ""))));
  const auto message = [&](const std::string& content_type, const std::string& body) {
    const auto refusal = check_multipart(content_type, body);
    return refusal ? refusal->message : std::string("accepted");
  };
  EXPECT_NE(message("multipart/form-data", form(part("a", "x"))).find("no boundary"),
            std::string::npos);
  EXPECT_NE(message(type, "nothing").find("opens the first part"), std::string::npos);
  EXPECT_NE(message(type, part("a", "x")).find("is not followed"), std::string::npos);
  EXPECT_NE(message(type, part("a", "x") + "--b--").find("does not end"), std::string::npos);
  EXPECT_NE(message(type, form("--b\r\nContent-Type: text/plain\r\n\r\nx\r\n")).find("name="),
            std::string::npos);
  const std::string long_name(kMaxPartHeaderLine, 'n');
  EXPECT_NE(message(type, form(part(long_name, "x"))).find("header line over"), std::string::npos);
}

TEST(MultipartCheckTest, MoreThanTheLimitOfPartsIs413) {
  std::string parts;
  for (std::size_t i = 0; i < kMaxMultipartParts; ++i) parts += part("f", "x");
  EXPECT_FALSE(check_multipart("multipart/form-data; boundary=b", form(parts)));
  const auto refusal =
      check_multipart("multipart/form-data; boundary=b", form(parts + part("f", "x")));
  ASSERT_TRUE(refusal);
  EXPECT_EQ(refusal->status, 413);
}

TEST(RoutePatternTest, MatchesSegmentsWithoutRegex) {
  EXPECT_TRUE(matches_route_pattern("/v1/objects", "/v1/objects"));
  EXPECT_FALSE(matches_route_pattern("/v1/objects", "/v1/objects/"));
  EXPECT_TRUE(matches_route_pattern("/v1/objects/([^/]+)", "/v1/objects/a b"));
  EXPECT_FALSE(matches_route_pattern("/v1/objects/([^/]+)", "/v1/objects/"));
  EXPECT_FALSE(matches_route_pattern("/v1/objects/([^/]+)", "/v1/objects/a/b"));
  EXPECT_TRUE(
      matches_route_pattern("/v1/objects/([^/]+)/observations", "/v1/objects/x/observations"));
  EXPECT_TRUE(matches_route_pattern("/v1/annotations/(\\d+)", "/v1/annotations/42"));
  EXPECT_FALSE(matches_route_pattern("/v1/annotations/(\\d+)", "/v1/annotations/4x"));
  EXPECT_FALSE(matches_route_pattern("/health", "/healthz"));
  // Any length, no recursion.
  EXPECT_TRUE(
      matches_route_pattern("/v1/objects/([^/]+)", "/v1/objects/" + std::string(1 << 20, 'a')));
}

}  // namespace
}  // namespace grasp::api
