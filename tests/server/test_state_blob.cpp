// Base64 and the state blob of the stateless API: round trips keep every bit, and a damaged,
// forged, truncated or foreign blob is refused with the right kind of error.
#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include "io/base64.h"
#include "server/state_blob.h"

namespace slv::server {
namespace {

using testing::HasSubstr;

std::vector<uint8_t> bytes(const std::string& s) {
  return {s.begin(), s.end()};
}

TEST(Base64, Rfc4648VectorsBothWays) {
  const std::pair<const char*, const char*> vectors[] = {{"", ""},
                                                         {"f", "Zg=="},
                                                         {"fo", "Zm8="},
                                                         {"foo", "Zm9v"},
                                                         {"foob", "Zm9vYg=="},
                                                         {"fooba", "Zm9vYmE="},
                                                         {"foobar", "Zm9vYmFy"}};
  for (const auto& [plain, coded] : vectors) {
    const std::string p = plain;
    EXPECT_EQ(base64_encode(reinterpret_cast<const uint8_t*>(p.data()), p.size()), coded);
    EXPECT_EQ(base64_decode(coded), bytes(p)) << coded;
  }
}

TEST(Base64, AcceptsLineBreaksMissingPaddingAndDataUrls) {
  EXPECT_EQ(base64_decode("Zm9v\r\nYmFy"), bytes("foobar"));
  EXPECT_EQ(base64_decode("Zm9vYg"), bytes("foob"));
  EXPECT_EQ(base64_decode("data:image/png;base64,Zm9v"), bytes("foo"));
}

TEST(Base64, RefusesEverythingElse) {
  const auto error = [](const std::string& text, size_t max = SIZE_MAX) -> std::string {
    try {
      base64_decode(text, max);
    } catch (const Base64Error& e) {
      return e.what();
    }
    return "(decoded)";
  };
  EXPECT_EQ(error("Zm9v YmFy"), "base64: invalid character at position 4");
  EXPECT_EQ(error("Zm9v-_"), "base64: invalid character at position 4");
  EXPECT_EQ(error("Zg==Zg=="), "base64: data after '=' at position 4");
  EXPECT_EQ(error("Zm9vY"), "base64: the data ends in the middle of a byte");
  EXPECT_EQ(error("Zg==="), "base64: too much '=' padding");
  EXPECT_EQ(error("data:image/png,Zm9v"), "a data URL must be \"data:<type>;base64,<data>\"");
  EXPECT_EQ(error("Zm9vYmFy", 5), "base64: more than 5 bytes");
}

const std::string kModel(64, 'a'), kOtherModel(64, 'b');

EpisodeState sample_state() {
  EpisodeState s;
  s.instruction = "Stack the crimson cube on the navy one";
  s.slv = {0.5f, -1.25f, 3e-8f, 0.0f, -0.0f};
  s.lstm_h = {{1, 2, 3}, {4, 5, 6}};
  s.lstm_c = {{-1, -2, -3}, {0.1f, 0.2f, 0.3f}};
  s.steps = 17;
  return s;
}

TEST(StateBlob, RoundTripKeepsEveryBit) {
  const StateCodec codec(kModel, "secret");
  const EpisodeState back = codec.decode(codec.encode(sample_state()));
  const EpisodeState s = sample_state();
  EXPECT_EQ(back.steps, 17);
  EXPECT_EQ(back.instruction, s.instruction);
  ASSERT_EQ(back.slv.size(), 5u);
  for (size_t i = 0; i < 5; ++i) EXPECT_EQ(std::memcmp(&back.slv[i], &s.slv[i], 4), 0) << i;
  EXPECT_EQ(back.lstm_h, s.lstm_h);
  EXPECT_EQ(back.lstm_c, s.lstm_c);
}

TEST(StateBlob, AnotherModelVersionIsToldApartFromDamage) {
  const std::string blob = StateCodec(kOtherModel, "secret").encode(sample_state());
  try {
    StateCodec(kModel, "secret").decode(blob);
    FAIL() << "decoded";
  } catch (const StateError& e) {
    EXPECT_TRUE(e.other_model);
    EXPECT_THAT(e.what(), HasSubstr("another model version"));
  }
}

TEST(StateBlob, DamagedForgedOrTruncatedBlobsAreRefused) {
  const StateCodec codec(kModel, "secret");
  const std::string blob = codec.encode(sample_state());
  const auto refused = [&](const std::string& text, const char* why) {
    try {
      codec.decode(text);
      ADD_FAILURE() << "decoded: " << why;
    } catch (const StateError& e) {
      EXPECT_FALSE(e.other_model) << why;
    }
  };
  std::vector<uint8_t> raw = base64_decode(blob);
  for (size_t at : {size_t(0), size_t(10), size_t(40), raw.size() / 2, raw.size() - 1}) {
    std::vector<uint8_t> flipped = raw;
    flipped[at] ^= 0x10;
    refused(base64_encode(flipped.data(), flipped.size()), "one bit flipped");
  }
  refused(StateCodec(kModel, "other key").encode(sample_state()), "another key");
  refused(base64_encode(raw.data(), raw.size() - 5), "truncated");
  refused("", "empty");
  refused("not base64 at all!", "garbage");
  EpisodeState nan = sample_state();
  nan.slv[0] = std::nanf("");
  refused(codec.encode(nan), "a NaN inside");
}

}  // namespace
}  // namespace slv::server
