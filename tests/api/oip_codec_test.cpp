// The Open Inference Protocol codec on its own: BYTES elements in the binary form, the split of
// a body at Inference-Header-Content-Length, and the errors for malformed tensors.
#include "oip_codec.h"

#include <gtest/gtest.h>

#include <string>

#include "error.h"
#include "expect_error.h"

namespace grasp {
namespace {

using namespace std::string_literals;

ErrorCode code_of(const std::function<void()>& call) {
  try {
    call();
  } catch (const Error& e) {
    return e.code();
  }
  ADD_FAILURE() << "no error";
  return ErrorCode::kInternal;
}

TEST(OipCodecTest, BytesElementsAreALittleEndianLengthThenTheBytes) {
  EXPECT_EQ(api::encode_oip_bytes({"ab", ""}),
            "\x02\x00\x00\x00"
            "ab"
            "\x00\x00\x00\x00"s);
  const std::string long_element(300, 'x');
  EXPECT_EQ(api::encode_oip_bytes({long_element}).substr(0, 4), "\x2c\x01\x00\x00"s);
  EXPECT_EQ(api::decode_oip_bytes("\x03\x00\x00\x00"
                                  "mug"
                                  "\x01\x00\x00\x00"
                                  "\xff"s),
            (std::vector<std::string>{"mug", "\xff"}));
}

// Past the shape's count, reading on only costs memory: 32 MiB of empty elements are 8 million
// strings.
TEST(OipCodecTest, BytesAreReadNoFurtherThanOnePastTheShape) {
  const std::string empties(4 * 1000, '\0');
  EXPECT_EQ(api::decode_oip_bytes(empties).size(), 1000u);
  EXPECT_EQ(api::decode_oip_bytes(empties, 2).size(), 3u);
  const std::string header =
      R"({"inputs":[{"name":"IMAGE","shape":[1],"datatype":"BYTES","parameters":{"binary_data_size":4000}}]})";
  try {
    api::decode_oip_infer(header + empties, header.size(), 16);
    ADD_FAILURE() << "took 1000 elements for a shape of 1";
  } catch (const Error& e) {
    EXPECT_EQ(e.code(), ErrorCode::kInvalidInput);
    EXPECT_STREQ(e.what(), "input IMAGE has more elements than its shape's 1");
  }
  // Nor may the shape itself ask for more than a request takes, before anything is read.
  for (const char* input : {"IMAGE", "OBJECT"}) {
    const std::string big = std::string(R"({"inputs":[{"name":")") + input +
                            R"(","shape":[1048576],"datatype":"BYTES","parameters":)" +
                            R"({"binary_data_size":4000}}]})";
    try {
      api::decode_oip_infer(big + empties, big.size(), 16);
      ADD_FAILURE() << input;
    } catch (const Error& e) {
      EXPECT_EQ(e.code(), ErrorCode::kInvalidInput);
      EXPECT_NE(std::string(e.what()).find("its shape asks for 1048576 elements; at most 16"),
                std::string::npos)
          << e.what();
    }
  }
}

TEST(OipCodecTest, TruncatedBytesAreInvalidInput) {
  EXPECT_EQ(code_of([] { api::decode_oip_bytes("\x03\x00"s); }), ErrorCode::kInvalidInput);
  EXPECT_EQ(code_of([] {
              api::decode_oip_bytes(
                  "\x09\x00\x00\x00"
                  "mug"s);
            }),
            ErrorCode::kInvalidInput);
}

TEST(OipCodecTest, BinaryTensorsFollowTheJsonHeaderInInputOrder) {
  const std::string header =
      R"({"inputs":[{"name":"OBJECT","shape":[1],"datatype":"BYTES","parameters":{"binary_data_size":7}},)"
      R"({"name":"IMAGE","shape":[2],"datatype":"BYTES","parameters":{"binary_data_size":10}}]})";
  const std::string body =
      header + api::encode_oip_bytes({"mug"}) + api::encode_oip_bytes({"a", "b"});
  const auto request = api::decode_oip_infer(body, header.size(), 16);
  EXPECT_EQ(request.objects, std::vector<std::string>{"mug"});
  EXPECT_EQ(request.images, (std::vector<std::string>{"a", "b"}));
  ASSERT_EQ(request.outputs.size(), 3u);
  EXPECT_EQ(request.outputs[0].name, "FUSED");
  EXPECT_FALSE(request.outputs[0].binary);
}

TEST(OipCodecTest, MalformedRequestsAreInvalidInput) {
  const auto decode = [](const std::string& body, std::optional<std::size_t> length = {}) {
    return [body, length] { api::decode_oip_infer(body, length, 16); };
  };
  const std::string image = R"({"name":"IMAGE","shape":[1],"datatype":"BYTES","data":["AAAA"]})";
  EXPECT_EQ(code_of(decode("{")), ErrorCode::kInvalidInput);
  EXPECT_EQ(code_of(decode(R"({"inputs":[]})")), ErrorCode::kInvalidInput);
  EXPECT_EQ(
      code_of(decode(R"({"inputs":[{"name":"IMAGE","shape":[1],"datatype":"FP32","data":[1]}]})")),
      ErrorCode::kInvalidInput);
  EXPECT_EQ(code_of(decode(
                R"({"inputs":[{"name":"IMAGE","shape":[2],"datatype":"BYTES","data":["AAAA"]}]})")),
            ErrorCode::kInvalidInput);
  EXPECT_EQ(code_of(decode(
                R"({"inputs":[{"name":"PIXELS","shape":[1],"datatype":"BYTES","data":["x"]}]})")),
            ErrorCode::kInvalidInput);
  EXPECT_EQ(code_of(decode(R"({"inputs":[)" + image + R"(],"outputs":[{"name":"LOGITS"}]})")),
            ErrorCode::kInvalidInput);
  EXPECT_EQ(code_of(decode(R"({"inputs":[)" + image +
                           R"(],"outputs":[{"name":"FUSED","parameters":{"classification":0}}]})")),
            ErrorCode::kInvalidInput);
  // A shape whose product would wrap around to the zero elements sent.
  EXPECT_GRASP_ERROR(
      api::decode_oip_infer(
          R"({"inputs":[{"name":"IMAGE","shape":[4294967296,4294967296],"datatype":"BYTES","data":[]}]})",
          std::nullopt, 16),
      ErrorCode::kInvalidInput, "its shape asks for more than 1048576 elements");
  // Bytes after the header that no input claims, and a header length past the body.
  const std::string header = R"({"inputs":[)" + image + "]}";
  EXPECT_EQ(code_of(decode(header + "xx", header.size())), ErrorCode::kInvalidInput);
  EXPECT_EQ(code_of(decode(header, header.size() + 1)), ErrorCode::kInvalidInput);
  // Three objects for one image.
  EXPECT_EQ(code_of(decode(
                R"({"inputs":[)" + image +
                R"(,{"name":"OBJECT","shape":[3],"datatype":"BYTES","data":["a","b","c"]}]})")),
            ErrorCode::kInvalidInput);
}

}  // namespace
}  // namespace grasp
