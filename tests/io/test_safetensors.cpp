#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include <cmath>
#include <cstdio>
#include <cstring>
#include <limits>
#include <nlohmann/json.hpp>

#include "io/safetensors.h"

namespace slv {
namespace {

using ::testing::HasSubstr;
using Bytes = std::vector<uint8_t>;

constexpr float kInf = std::numeric_limits<float>::infinity();

// A file from a header string and a data buffer, with the header length prefix filled in.
Bytes make_file(const std::string& header, const Bytes& buffer = {}, uint64_t length = UINT64_MAX) {
  if (length == UINT64_MAX) length = header.size();
  Bytes out(8 + header.size() + buffer.size());
  for (int i = 0; i < 8; ++i) out[i] = uint8_t(length >> (8 * i));
  std::copy(buffer.begin(), buffer.end(), std::copy(header.begin(), header.end(), out.begin() + 8));
  return out;
}

// One tensor entry for a hand-written header.
std::string entry(const std::string& name, const std::string& dtype, const std::string& shape,
                  int begin, int end) {
  return "\"" + name + "\":{\"dtype\":\"" + dtype + "\",\"shape\":" + shape +
         ",\"data_offsets\":[" + std::to_string(begin) + "," + std::to_string(end) + "]}";
}

// Little-endian bytes of 16-bit patterns.
Bytes u16_bytes(std::initializer_list<uint16_t> values) {
  Bytes out;
  for (uint16_t v : values) out.insert(out.end(), {uint8_t(v), uint8_t(v >> 8)});
  return out;
}

SafetensorsFile parse(const Bytes& bytes) {
  return parse_safetensors(bytes.data(), bytes.size());
}

// The message of the SafetensorsError that parsing throws, so tests can check what it says.
std::string parse_error(const Bytes& bytes) {
  try {
    parse(bytes);
  } catch (const SafetensorsError& e) {
    return e.what();
  }
  return "(parsed without error)";
}

std::map<std::string, Tensor> sample_tensors() {
  return {{"blocks.0.att.key.weight", Tensor::of({2, 3}, {1, -2.5f, 0.5f, 65504, 0, -0.0f})},
          {"scalar", Tensor::of({}, {3.25f})},
          {"empty", Tensor::zeros({0, 4})},
          {"vector", Tensor::of({4}, {0.125f, -1, 2, 1024})}};
}

void expect_same(const std::map<std::string, Tensor>& expected,
                 const std::map<std::string, Tensor>& actual) {
  ASSERT_EQ(expected.size(), actual.size());
  for (const auto& [name, t] : expected) {
    ASSERT_TRUE(actual.count(name)) << name;
    const Tensor& a = actual.at(name);
    EXPECT_EQ(a.shape, t.shape) << name;
    ASSERT_EQ(a.numel(), t.numel()) << name;
    for (Index i = 0; i < t.numel(); ++i) {
      EXPECT_EQ(a.data[i], t.data[i]) << name << "[" << i << "]";
      EXPECT_EQ(std::signbit(a.data[i]), std::signbit(t.data[i])) << name << "[" << i << "]";
    }
  }
}

TEST(Safetensors, RoundTripF32) {
  const auto tensors = sample_tensors();
  const std::map<std::string, std::string> metadata{{"format", "pt"}, {"note", "ünïcode"}};
  const SafetensorsFile file = parse(serialize_safetensors(tensors, metadata, DType::F32));
  expect_same(tensors, file.tensors);
  EXPECT_EQ(file.metadata, metadata);
  EXPECT_EQ(file.tensors.at("scalar").rank(), 0);
}

TEST(Safetensors, RoundTripF16KeepsRepresentableValues) {
  // Every sample value is exact in half precision.
  const auto tensors = sample_tensors();
  const SafetensorsFile file = parse(serialize_safetensors(tensors, {}, DType::F16));
  expect_same(tensors, file.tensors);
  EXPECT_TRUE(file.metadata.empty());
}

TEST(Safetensors, RoundTripF16RoundsOthers) {
  const std::map<std::string, Tensor> tensors{
      {"x", Tensor::of({5}, {0.1f, 1e6f, -kInf, std::nanf(""), 1e-9f})}};
  const Tensor x = parse(serialize_safetensors(tensors, {}, DType::F16)).tensors.at("x");
  EXPECT_NEAR(x.data[0], 0.1f, 1e-4f);
  EXPECT_EQ(x.data[1], kInf);
  EXPECT_EQ(x.data[2], -kInf);
  EXPECT_TRUE(std::isnan(x.data[3]));
  EXPECT_EQ(x.data[4], 0.0f);
}

TEST(Safetensors, SaveAndLoadFile) {
  const std::string path = ::testing::TempDir() + "slv_test_safetensors.safetensors";
  const auto tensors = sample_tensors();
  save_safetensors(path, tensors, {{"format", "pt"}}, DType::F32);
  const SafetensorsFile file = load_safetensors(path);
  std::remove(path.c_str());
  expect_same(tensors, file.tensors);
  EXPECT_EQ(file.metadata.at("format"), "pt");
}

TEST(Safetensors, LoadMissingFileNamesThePath) {
  try {
    load_safetensors("/nonexistent/model.safetensors");
    FAIL() << "no error";
  } catch (const SafetensorsError& e) {
    EXPECT_THAT(e.what(), HasSubstr("cannot open '/nonexistent/model.safetensors'"));
  }
}

TEST(Safetensors, WriterLayout) {
  const std::map<std::string, Tensor> tensors{{"b", Tensor::of({1}, {2})},
                                              {"a", Tensor::of({2}, {1, 3})}};
  const Bytes bytes = serialize_safetensors(tensors, {}, DType::F32);
  uint64_t n = 0;
  for (int i = 0; i < 8; ++i) n |= uint64_t(bytes[i]) << (8 * i);
  ASSERT_EQ(n % 8, 0u);
  ASSERT_EQ(bytes.size(), 8 + n + 12);
  const std::string text(bytes.begin() + 8, bytes.begin() + 8 + long(n));
  // Padding is spaces only, and no __metadata__ is written when there is none.
  EXPECT_EQ(text.find_last_not_of(' '), text.find_last_of('}'));
  const auto header = nlohmann::json::parse(text);
  EXPECT_FALSE(header.contains("__metadata__"));
  EXPECT_EQ(header["a"]["data_offsets"], nlohmann::json({0, 8}));
  EXPECT_EQ(header["b"]["data_offsets"], nlohmann::json({8, 12}));
  EXPECT_EQ(header["a"]["dtype"], "F32");
  float first;
  std::memcpy(&first, bytes.data() + 8 + n, 4);
  EXPECT_EQ(first, 1.0f);
}

TEST(Safetensors, RoundTripU8) {
  const std::map<std::string, Tensor> tensors{{"pixels", Tensor::of({2, 2}, {0, 1, 128, 255})}};
  const Bytes bytes = serialize_safetensors(tensors, {}, DType::U8);
  EXPECT_EQ(bytes.back(), 255);
  expect_same(tensors, parse(bytes).tensors);
}

TEST(Safetensors, MixedTypesLaidOutByElementSizeThenName) {
  const Tensor a = Tensor::of({2}, {1, 2}), b = Tensor::of({3}, {3, 4, 5}),
               c = Tensor::of({1}, {6});
  // One of each type, named against the size order, so the order shows which rule won.
  const Bytes bytes = serialize_safetensors(
      {{"a", {&a, DType::U8}}, {"b", {&b, DType::F16}}, {"c", {&c, DType::F32}}}, {});
  uint64_t n = 0;
  for (int i = 0; i < 8; ++i) n |= uint64_t(bytes[i]) << (8 * i);
  const auto header = nlohmann::json::parse(bytes.begin() + 8, bytes.begin() + 8 + long(n));
  EXPECT_EQ(header["c"]["data_offsets"], nlohmann::json({0, 4}));
  EXPECT_EQ(header["b"]["data_offsets"], nlohmann::json({4, 10}));
  EXPECT_EQ(header["a"]["data_offsets"], nlohmann::json({10, 12}));
  EXPECT_EQ(header["a"]["dtype"], "U8");
  EXPECT_EQ(bytes.size(), 8 + n + 12);
  expect_same({{"a", a}, {"b", b}, {"c", c}}, parse(bytes).tensors);
}

TEST(Safetensors, WriterRejectsBadInput) {
  const auto message = [](const std::map<std::string, Tensor>& t, DType dtype) -> std::string {
    try {
      serialize_safetensors(t, {}, dtype);
    } catch (const SafetensorsError& e) {
      return e.what();
    }
    return "(no error)";
  };
  const Tensor one = Tensor::of({1}, {1});
  EXPECT_THAT(message({{"x", one}}, DType::BF16), HasSubstr("BF16 can be read but not written"));
  for (float v : {-1.0f, 256.0f, 0.5f, std::nanf("")}) {
    EXPECT_THAT(message({{"x", Tensor::of({1}, {v})}}, DType::U8),
                HasSubstr("tensor 'x': U8 holds integers 0..255 only"))
        << v;
  }
  EXPECT_THAT(message({{"__metadata__", one}}, DType::F32), HasSubstr("reserved"));
  Tensor bad = one;
  bad.shape = {2};
  EXPECT_THAT(message({{"x", bad}}, DType::F32),
              HasSubstr("tensor 'x': holds 1 values, which does not fit shape [2]"));
  EXPECT_THAT(message({{"\xff", one}}, DType::F32), HasSubstr("cannot write header"));
}

TEST(Safetensors, HandBuiltFileAsInTheFormatDocs) {
  // The docs example with F32 in place of I32: N = 60, then a 2x2 tensor in 16 bytes.
  const std::string header = R"({"test":{"dtype":"F32","shape":[2,2],"data_offsets":[0,16]}})";
  ASSERT_EQ(header.size(), 60u);
  const Bytes buffer = {0, 0, 0x80, 0x3f, 0, 0, 0, 0x40, 0, 0, 0x20, 0xc0, 0, 0, 0x80, 0x7f};
  Bytes bytes = {'<', 0, 0, 0, 0, 0, 0, 0};
  bytes.insert(bytes.end(), header.begin(), header.end());
  bytes.insert(bytes.end(), buffer.begin(), buffer.end());
  const SafetensorsFile file = parse(bytes);
  ASSERT_EQ(file.tensors.size(), 1u);
  const Tensor& t = file.tensors.at("test");
  EXPECT_EQ(t.shape, Shape({2, 2}));
  EXPECT_EQ(t.data[0], 1.0f);
  EXPECT_EQ(t.data[1], 2.0f);
  EXPECT_EQ(t.data[2], -2.5f);
  EXPECT_EQ(t.data[3], kInf);
}

TEST(Safetensors, ReadsBF16Bits) {
  const Bytes file = make_file("{" + entry("x", "BF16", "[6]", 0, 12) + "}",
                               u16_bytes({0x3f80, 0xc020, 0x7f80, 0xff80, 0x0001, 0x7fc0}));
  const Tensor x = parse(file).tensors.at("x");
  EXPECT_EQ(x.data[0], 1.0f);
  EXPECT_EQ(x.data[1], -2.5f);
  EXPECT_EQ(x.data[2], kInf);
  EXPECT_EQ(x.data[3], -kInf);
  EXPECT_EQ(x.data[4], std::ldexp(1.0f, -133));  // smallest bf16 subnormal
  EXPECT_TRUE(std::isnan(x.data[5]));
}

TEST(Safetensors, ReadsF16Bits) {
  const Bytes file = make_file(
      "{" + entry("x", "F16", "[9]", 0, 18) + "}",
      u16_bytes({0x3c00, 0xc100, 0x7bff, 0x0001, 0x03ff, 0x7c00, 0xfc00, 0x7e00, 0x8000}));
  const Tensor x = parse(file).tensors.at("x");
  EXPECT_EQ(x.data[0], 1.0f);
  EXPECT_EQ(x.data[1], -2.5f);
  EXPECT_EQ(x.data[2], 65504.0f);
  EXPECT_EQ(x.data[3], std::ldexp(1.0f, -24));     // smallest subnormal
  EXPECT_EQ(x.data[4], std::ldexp(1023.0f, -24));  // largest subnormal
  EXPECT_EQ(x.data[5], kInf);
  EXPECT_EQ(x.data[6], -kInf);
  EXPECT_TRUE(std::isnan(x.data[7]));
  EXPECT_EQ(x.data[8], 0.0f);
  EXPECT_TRUE(std::signbit(x.data[8]));
}

TEST(Safetensors, FloatToHalfRoundsToNearestEven) {
  EXPECT_EQ(float_to_half(1.0f), 0x3c00);
  EXPECT_EQ(float_to_half(1.0f + std::ldexp(1.0f, -11)), 0x3c00);      // tie, down to even
  EXPECT_EQ(float_to_half(1.0f + 3 * std::ldexp(1.0f, -11)), 0x3c02);  // tie, up to even
  EXPECT_EQ(float_to_half(65519.0f), 0x7bff);
  EXPECT_EQ(float_to_half(65520.0f), 0x7c00);  // rounds past the largest half: inf
  EXPECT_EQ(float_to_half(-1e10f), 0xfc00);
  EXPECT_EQ(float_to_half(std::ldexp(1.0f, -25)), 0x0000);  // tie with zero, to even
  EXPECT_EQ(float_to_half(std::ldexp(1.5f, -25)), 0x0001);
  EXPECT_EQ(float_to_half(std::ldexp(1023.5f, -24)), 0x0400);  // subnormal carries into normal
  EXPECT_EQ(float_to_half(-0.0f), 0x8000);
  EXPECT_EQ(float_to_half(std::numeric_limits<float>::denorm_min()), 0x0000);
  EXPECT_EQ(float_to_half(std::nanf("")) & 0x7e00, 0x7e00);  // stays a quiet NaN
}

TEST(Safetensors, EveryHalfSurvivesARoundTripThroughFloat) {
  for (uint32_t h = 0; h <= 0xffff; ++h) {
    const float f = half_to_float(uint16_t(h));
    if (std::isnan(f)) {
      EXPECT_TRUE(std::isnan(half_to_float(float_to_half(f)))) << h;
    } else {
      EXPECT_EQ(float_to_half(f), h) << h;
    }
  }
}

TEST(Safetensors, AcceptsEmptyHeaderPaddingAndZeroSizedTensors) {
  EXPECT_TRUE(parse(make_file("{}")).tensors.empty());
  // Empty tensors may share an offset with their neighbours; padding may be any JSON whitespace.
  const SafetensorsFile file =
      parse(make_file("{" + entry("a", "F32", "[0]", 0, 0) + "," + entry("b", "F32", "[]", 0, 4) +
                          "," + entry("c", "F16", "[3,0]", 4, 4) + "}   \n\t ",
                      {0, 0, 0x80, 0x3f}));
  EXPECT_EQ(file.tensors.at("a").numel(), 0);
  EXPECT_EQ(file.tensors.at("b").data[0], 1.0f);
  EXPECT_EQ(file.tensors.at("c").shape, Shape({3, 0}));
}

// ---- Malformed input: one test per rule, each checking what the error says.

TEST(SafetensorsMalformed, TruncatedBelowEightBytes) {
  EXPECT_THAT(parse_error({1, 2, 3}), HasSubstr("file has 3 bytes, too short"));
}

TEST(SafetensorsMalformed, HeaderLengthPastEnd) {
  EXPECT_THAT(parse_error(make_file("{}", {}, 3)),
              HasSubstr("header length 3 runs past the end of the file (10 bytes)"));
}

TEST(SafetensorsMalformed, HeaderLengthOverLimit) {
  EXPECT_THAT(parse_error(make_file("{}", {}, 100'000'001)),
              HasSubstr("header length 100000001 exceeds the limit of 100000000 bytes"));
}

TEST(SafetensorsMalformed, BadJson) {
  EXPECT_THAT(parse_error(make_file("{\"a\":")), HasSubstr("header is not valid JSON"));
  EXPECT_THAT(parse_error(make_file("")), HasSubstr("header is not valid JSON"));
}

TEST(SafetensorsMalformed, InvalidUtf8) {
  EXPECT_THAT(parse_error(make_file("{\"\xc3\x28\":1}")), HasSubstr("header is not valid JSON"));
}

TEST(SafetensorsMalformed, JsonNotAnObject) {
  EXPECT_THAT(parse_error(make_file("[1, 2]  ")),
              HasSubstr("header must be a JSON object, got array"));
}

TEST(SafetensorsMalformed, EntryNotAnObject) {
  EXPECT_THAT(parse_error(make_file(R"({"w":5})")),
              HasSubstr("tensor 'w': entry must be an object, got number"));
}

TEST(SafetensorsMalformed, MissingField) {
  EXPECT_THAT(parse_error(make_file(R"({"w":{"dtype":"F32","shape":[1]}})", {0, 0, 0, 0})),
              HasSubstr("tensor 'w': missing field 'data_offsets'"));
}

TEST(SafetensorsMalformed, UnexpectedField) {
  EXPECT_THAT(
      parse_error(make_file(R"({"w":{"dtype":"F32","shape":[],"data_offsets":[0,4],"x":1}})")),
      HasSubstr("tensor 'w': unexpected field 'x'"));
}

TEST(SafetensorsMalformed, WrongFieldType) {
  EXPECT_THAT(parse_error(make_file(R"({"w":{"dtype":32,"shape":[],"data_offsets":[0,4]}})")),
              HasSubstr("tensor 'w': dtype must be a string, got 32"));
  EXPECT_THAT(parse_error(make_file("{" + entry("w", "F32", "\"2x2\"", 0, 16) + "}")),
              HasSubstr("tensor 'w': shape must be an array of non-negative integers"));
  EXPECT_THAT(parse_error(make_file("{" + entry("w", "F32", "[2.0]", 0, 8) + "}")),
              HasSubstr("tensor 'w': shape must be an array of non-negative integers, got [2.0]"));
  EXPECT_THAT(parse_error(make_file(R"({"w":{"dtype":"F32","shape":[1],"data_offsets":[0,4,8]}})")),
              HasSubstr("tensor 'w': data_offsets must be two non-negative integers, got [0,4,8]"));
}

TEST(SafetensorsMalformed, NegativeValues) {
  EXPECT_THAT(parse_error(make_file("{" + entry("w", "F32", "[1]", -4, 0) + "}")),
              HasSubstr("tensor 'w': data_offsets must be two non-negative integers, got [-4,0]"));
  EXPECT_THAT(parse_error(make_file("{" + entry("w", "F32", "[-1]", 0, 0) + "}")),
              HasSubstr("tensor 'w': shape must be an array of non-negative integers, got [-1]"));
}

TEST(SafetensorsMalformed, OffsetsEndBeforeBegin) {
  EXPECT_THAT(parse_error(make_file("{" + entry("w", "F32", "[1]", 4, 0) + "}")),
              HasSubstr("tensor 'w': data_offsets [4, 0] end before they begin"));
}

TEST(SafetensorsMalformed, OverlappingOffsets) {
  EXPECT_THAT(parse_error(make_file("{" + entry("a", "F32", "[2]", 0, 8) + "," +
                                        entry("b", "F32", "[2]", 4, 12) + "}",
                                    Bytes(12))),
              HasSubstr("tensor 'b': data_offsets [4, 12] overlap tensor 'a', which ends at 8"));
}

TEST(SafetensorsMalformed, GapBetweenOffsets) {
  EXPECT_THAT(parse_error(make_file("{" + entry("a", "F32", "[1]", 0, 4) + "," +
                                        entry("b", "F32", "[1]", 8, 12) + "}",
                                    Bytes(12))),
              HasSubstr("tensor 'b': data_offsets [8, 12] leave a gap after tensor 'a', which "
                        "ends at 4"));
}

TEST(SafetensorsMalformed, OffsetsNotStartingAtZero) {
  EXPECT_THAT(parse_error(make_file("{" + entry("a", "F32", "[1]", 4, 8) + "}", Bytes(8))),
              HasSubstr("tensor 'a': data_offsets [4, 8] must start at 0"));
}

TEST(SafetensorsMalformed, WrongByteSizeForShape) {
  EXPECT_THAT(parse_error(make_file(
                  "{" + entry("blocks.0.att.key.weight", "F32", "[2,2]", 0, 12) + "}", Bytes(12))),
              HasSubstr("tensor 'blocks.0.att.key.weight': data_offsets [0, 12] hold 12 bytes, "
                        "shape [2, 2] of F32 needs 16"));
}

TEST(SafetensorsMalformed, TrailingBytes) {
  EXPECT_THAT(parse_error(make_file("{" + entry("a", "F16", "[2]", 0, 4) + "}", Bytes(5))),
              HasSubstr("tensors cover 4 bytes but the data buffer holds 5 (trailing bytes)"));
}

TEST(SafetensorsMalformed, TruncatedBuffer) {
  EXPECT_THAT(parse_error(make_file("{" + entry("a", "F16", "[2]", 0, 4) + "}", Bytes(3))),
              HasSubstr("tensors cover 4 bytes but the data buffer holds 3 (truncated file)"));
}

TEST(SafetensorsMalformed, UnsupportedDtype) {
  // The format docs example verbatim: valid, but I32 is not convertible to float here.
  const std::string header = R"({"test":{"dtype":"I32","shape":[2,2],"data_offsets":[0,16]}})";
  EXPECT_THAT(parse_error(make_file(header, Bytes(16))),
              HasSubstr("tensor 'test': unsupported dtype 'I32'"));
}

TEST(SafetensorsMalformed, UnknownDtype) {
  EXPECT_THAT(parse_error(make_file("{" + entry("a", "F31", "[1]", 0, 4) + "}", Bytes(4))),
              HasSubstr("tensor 'a': unknown dtype 'F31'"));
}

TEST(SafetensorsMalformed, DuplicateKey) {
  const std::string a = entry("a", "F32", "[1]", 0, 4);
  EXPECT_THAT(parse_error(make_file("{" + a + "," + a + "}", Bytes(4))),
              HasSubstr("duplicate key 'a' in header"));
  EXPECT_THAT(
      parse_error(make_file(
          R"({"a":{"dtype":"F32","dtype":"F16","shape":[1],"data_offsets":[0,2]}})", Bytes(2))),
      HasSubstr("duplicate key 'dtype' in header"));
}

TEST(SafetensorsMalformed, BadMetadata) {
  EXPECT_THAT(parse_error(make_file(R"({"__metadata__":["pt"]})")),
              HasSubstr("__metadata__ must be an object of strings, got array"));
  EXPECT_THAT(parse_error(make_file(R"({"__metadata__":{"format":"pt","epoch":3}})")),
              HasSubstr("__metadata__ value for 'epoch' must be a string, got number"));
}

TEST(SafetensorsMalformed, ShapeProductOverflow) {
  EXPECT_THAT(
      parse_error(make_file("{" + entry("a", "F32", "[4294967296,4294967296]", 0, 0) + "}")),
      HasSubstr("tensor 'a': shape [4294967296,4294967296] overflows a 64-bit size"));
  // A single dimension past the signed range, and a count that overflows only as bytes.
  EXPECT_THAT(
      parse_error(make_file("{" + entry("a", "F32", "[9223372036854775808,0]", 0, 0) + "}")),
      HasSubstr("overflows a 64-bit size"));
  EXPECT_THAT(parse_error(make_file("{" + entry("a", "F32", "[4611686018427387904]", 0, 0) + "}")),
              HasSubstr("overflows a 64-bit size"));
}

}  // namespace
}  // namespace slv
