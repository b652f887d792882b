#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include <chrono>
#include <cstdio>
#include <fstream>
#include <functional>
#include <nlohmann/json.hpp>
#include <random>
#include <sstream>

#include "text/pretokenize.h"
#include "text/tokenizer.h"
#include "text/unicode.h"

namespace slv {
namespace {

using ::testing::ElementsAre;
using ::testing::HasSubstr;
using json = nlohmann::json;
using Ids = std::vector<int>;

std::string read_file(const std::string& path) {
  std::ifstream in(path, std::ios::binary);
  std::ostringstream text;
  text << in.rdbuf();
  return text.str();
}

const std::string& fixture_text() {
  static const std::string text = read_file(SLV_TEST_DATA_DIR "/neox_like_tokenizer.json");
  return text;
}

const Tokenizer& neox_like() {
  static const Tokenizer t = Tokenizer::from_json(fixture_text());
  return t;
}

// The canonical instructions and variants.
std::vector<std::string> instructions() {
  std::vector<std::string> corpus;
  for (const char* verb : {"Lift", "Roll", "Push", "Pick up"}) {
    for (const char* colour : {"red", "green", "blue", "yellow"}) {
      corpus.push_back(std::string(verb) + " the " + colour + " cube");
      corpus.push_back(std::string("Stack the ") + colour + " cube on the red");
      corpus.push_back(std::string("Stack the ") + colour + " cube to the red");
    }
  }
  return corpus;
}

const Tokenizer& trained() {
  static const Tokenizer t =
      Tokenizer::train(instructions(), 400, {"<|endoftext|>", "<|padding|>"});
  return t;
}

std::vector<std::string> split(std::string_view text) {
  std::vector<std::string> out;
  for (std::string_view w : text::split_gpt2(text)) out.emplace_back(w);
  return out;
}

// --- Unicode pieces -----------------------------------------------------------------------------

TEST(Unicode, ClassesOfCommonScripts) {
  for (char32_t c :
       {U'a', U'Z', U'é', U'ß', U'Ж', U'λ', U'א', U'ع', U'क', U'ก', U'日', U'ひ', U'カ', U'한'}) {
    EXPECT_TRUE(text::is_letter(c)) << std::hex << c;
  }
  for (char32_t c : {U'0', U'9', U'²', U'½', U'٣', U'३', U'Ⅻ', U'①', U'９'}) {
    EXPECT_TRUE(text::is_number(c)) << std::hex << c;
  }
  for (char32_t c : {U' ', U'\t', U'\n', U'\u0085', U'\u00A0', U'\u1680', U'\u2003', U'\u2028',
                     U'\u202F', U'\u205F', U'\u3000'}) {
    EXPECT_TRUE(text::is_space(c)) << std::hex << c;
  }
  for (char32_t c :
       {U'!', U'\'', U'_', U'×', U'÷', U'😀', U'\u0301', U'\u200B', text::kInvalidChar}) {
    EXPECT_FALSE(text::is_letter(c) || text::is_number(c) || text::is_space(c)) << std::hex << c;
  }
}

TEST(Unicode, InvalidBytesAreSingleCharacters) {
  // Overlong '/', a UTF-8 surrogate, a lone continuation byte, a truncated sequence, F5.
  for (std::string bad :
       {"\xC0\xAF", "\xE0\x80\xAF", "\xED\xA0\x80", "\x80", "\xE2\x82", "\xF5\x80"}) {
    const text::Utf8Char ch = text::next_char(bad, 0);
    EXPECT_EQ(ch.code_point, text::kInvalidChar);
    EXPECT_EQ(ch.length, 1u);
    EXPECT_FALSE(text::is_valid_utf8(bad));
  }
  const text::Utf8Char emoji = text::next_char("\xF0\x9F\x98\x80", 0);
  EXPECT_EQ(emoji.code_point, U'😀');
  EXPECT_EQ(emoji.length, 4u);
}

TEST(Unicode, NfcComposesLatinDiacritics) {
  EXPECT_EQ(text::nfc("Cafe\u0301 Sa\u0303o Ange\u0300le C\u0327a"), "Café São Angèle Ça");
  EXPECT_EQ(text::nfc("Z\u030Cluc\u030Cou\u030Ak"), "Žlučoůk");
  EXPECT_EQ(text::nfc("e\u0301\u0301"), "é\u0301");  // a second mark stays
  for (std::string same : {"", "Lift the red cube", "Café Ж 日本", "\u0301e", "\xFF\x80\xC3"}) {
    EXPECT_EQ(text::nfc(same), same);
  }
}

// --- Pre-tokenizer (expected splits checked against Python's `regex` with the GPT-2 pattern) ----

TEST(PreTokenizer, Gpt2Pattern) {
  EXPECT_THAT(split("Hello world"), ElementsAre("Hello", " world"));
  EXPECT_THAT(split("I'm here'll 're 's"),
              ElementsAre("I", "'m", " here", "'ll", " '", "re", " '", "s"));
  EXPECT_THAT(split("a   b"), ElementsAre("a", "  ", " b"));
  EXPECT_THAT(split("end  "), ElementsAre("end", "  "));
  EXPECT_THAT(split("x\tfoo\n\n"), ElementsAre("x", "\t", "foo", "\n\n"));
  EXPECT_THAT(split("3.14 km²!?"), ElementsAre("3", ".", "14", " km", "²", "!?"));
  EXPECT_THAT(split("日本語 テスト\u3000ok"), ElementsAre("日本語", " テスト", "\u3000", "ok"));
  EXPECT_THAT(split("a\u00A0b"), ElementsAre("a", "\u00A0", "b"));
  EXPECT_THAT(split("ab\xFF\x80 c"), ElementsAre("ab", "\xFF\x80", " c"));
  EXPECT_TRUE(split("").empty());
}

TEST(PreTokenizer, ByteAlphabet) {
  EXPECT_EQ(text::byte_to_symbol(' '), U'Ġ');
  EXPECT_EQ(text::byte_to_symbol('\n'), U'Ċ');
  EXPECT_EQ(text::byte_to_symbol('!'), U'!');
  EXPECT_EQ(text::byte_to_symbol(0x00), U'\u0100');
  EXPECT_EQ(text::byte_to_symbol(0xAD), U'\u0143');  // the last of the 68 shifted bytes
  EXPECT_EQ(text::symbol_to_byte(U'\u0144'), -1);
  std::string all;
  for (int b = 0; b < 256; ++b) all += static_cast<char>(b);
  EXPECT_EQ(text::from_byte_level(text::to_byte_level(all)), all);
  EXPECT_EQ(text::from_byte_level("a€b"), "a€b");  // outside the alphabet: kept as its UTF-8
}

// --- The NeoX-like fixture (ids computed by hand from its vocab and merge ranks) -----------------

TEST(NeoxFixture, Loads) {
  const Tokenizer& t = neox_like();
  EXPECT_EQ(t.vocab_size(), 51);
  EXPECT_EQ(t.token_id("<|endoftext|>"), 0);
  EXPECT_EQ(t.token_id("Ġworld"), 34);
  EXPECT_EQ(t.token_id("  "), 50);
  EXPECT_EQ(t.token_id("nope"), std::nullopt);
  EXPECT_EQ(t.token(22), "Ġ");
  EXPECT_EQ(t.token(48), "    ");
}

TEST(NeoxFixture, EncodesByMergeRank) {
  const Tokenizer& t = neox_like();
  EXPECT_THAT(t.encode("Hello world"), ElementsAre(29, 34));
  EXPECT_THAT(t.encode("Lift the red cube"), ElementsAre(44, 26, 41, 38));
  EXPECT_THAT(t.encode("Hello, world!\n"), ElementsAre(29, 3, 34, 2, 21));
  // "h e" (rank 1) and "l l" (rank 2) apply before "h ell" (rank 22) could: he + ll + o.
  EXPECT_THAT(t.encode("hello"), ElementsAre(24, 25, 16));
  EXPECT_TRUE(t.encode("").empty());
  EXPECT_EQ(t.decode({29, 3, 34, 2, 21}), "Hello, world!\n");
}

TEST(NeoxFixture, SpaceRunsAreAddedTokens) {
  const Tokenizer& t = neox_like();
  EXPECT_THAT(t.encode("a hello"),
              ElementsAre(7, 22, 24, 25, 16));  // one space stays with the word
  EXPECT_THAT(t.encode("a  hello"), ElementsAre(7, 50, 24, 25, 16));  // not ĠĠ (47), no Ġ on hello
  EXPECT_THAT(t.encode("a   hello"), ElementsAre(7, 49, 24, 25, 16));
  EXPECT_THAT(t.encode("a     hello"), ElementsAre(7, 48, 22, 24, 25, 16));  // longest first
  EXPECT_EQ(t.decode({7, 48, 22, 24, 25, 16}), "a     hello");
}

TEST(NeoxFixture, SpecialTokensAreOneIdOnRawText) {
  const Tokenizer& t = neox_like();
  EXPECT_THAT(t.encode("<|endoftext|>"), ElementsAre(0));
  EXPECT_THAT(t.encode("Hello<|endoftext|><|padding|> world"), ElementsAre(29, 0, 1, 34));
  EXPECT_EQ(t.decode({29, 0, 1, 34}), "Hello<|endoftext|><|padding|> world");
}

TEST(NeoxFixture, MergesAsPairsLoadTheSame) {
  json file = json::parse(fixture_text());
  for (json& merge : file["model"]["merges"]) {
    const std::string s = merge.get<std::string>();
    merge = json::array({s.substr(0, s.find(' ')), s.substr(s.find(' ') + 1)});
  }
  const Tokenizer pairs = Tokenizer::from_json(file.dump());
  EXPECT_EQ(pairs.to_json(), neox_like().to_json());
  for (const char* s : {"Hello world", "Lift the red cube", "a  hello<|endoftext|>"}) {
    EXPECT_EQ(pairs.encode(s), neox_like().encode(s)) << s;
  }
}

TEST(NeoxFixture, ToJsonRoundTrips) {
  const std::string written = neox_like().to_json();
  const json j = json::parse(written);
  EXPECT_EQ(j, json::parse(fixture_text()));  // same content, field for field
  const Tokenizer again = Tokenizer::from_json(written);
  EXPECT_EQ(again.to_json(), written);
  for (const char* s : {"Hello, world!\n", "a   hello", "<|padding|>Lift the red cube"}) {
    EXPECT_EQ(again.encode(s), neox_like().encode(s)) << s;
  }
  // The key order of 20B_tokenizer.json.
  EXPECT_EQ(written.find("\"version\""), 4u);
  EXPECT_LT(written.find("\"decoder\""), written.find("\"model\""));
}

TEST(NeoxFixture, MissingByteSymbolIsAnError) {
  EXPECT_THROW(neox_like().encode("zebra"), TokenizerError);
}

TEST(NeoxFixture, BadIdsAreErrors) {
  EXPECT_THROW(neox_like().decode({51}), TokenizerError);
  EXPECT_THROW(neox_like().decode({-1}), TokenizerError);
  EXPECT_THROW(neox_like().token(51), TokenizerError);
}

TEST(Tokenizer, SaveAndLoad) {
  const std::string path = ::testing::TempDir() + "tokenizer_roundtrip.json";
  trained().save(path);
  EXPECT_EQ(Tokenizer::load(path).to_json(), trained().to_json());
  std::remove(path.c_str());
  EXPECT_THROW(Tokenizer::load(path), TokenizerError);
}

TEST(Tokenizer, NfcNormalizerComposesBeforeBpe) {
  json file = json::parse(Tokenizer::train({"Café café"}, 300, {}).to_json());
  file["normalizer"] = {{"type", "NFC"}};
  const Tokenizer t = Tokenizer::from_json(file.dump());
  EXPECT_EQ(t.encode("Cafe\u0301"), t.encode("Café"));
  EXPECT_EQ(t.decode(t.encode("Cafe\u0301")), "Café");
}

// --- Round trips on arbitrary bytes --------------------------------------------------------------

TEST(RoundTrip, HandPickedStrings) {
  const std::vector<std::string> cases = {
      "",
      "Lift the red cube",
      "\x80\x80\xBF",               // lone continuation bytes
      "\xC0\xAF\xE0\x80\xAF",       // overlong encodings
      "\xED\xA0\x80\xED\xBF\xBF",   // UTF-8 surrogates
      "\xF0\x9F\x98\x80\xF0\x9F",   // emoji, then a truncated one
      "Привет, 世界! مرحبا 3½ 😀😀",  // mixed scripts
      "  leading and trailing  \n\n\t",
      std::string("nul\0byte", 8),
      "\xFF\xFE\xF5<|endoftext|>\xC3",
  };
  for (const std::string& s : cases) EXPECT_EQ(trained().decode(trained().encode(s)), s);
  EXPECT_THAT(trained().encode("<|endoftext|>"), ElementsAre(0));
}

TEST(RoundTrip, RandomBytes) {
  std::mt19937 rng(1234);
  std::uniform_int_distribution<int> byte(0, 255), length(0, 64);
  for (int trial = 0; trial < 2000; ++trial) {
    std::string s(length(rng), '\0');
    for (char& c : s) c = static_cast<char>(byte(rng));
    ASSERT_EQ(trained().decode(trained().encode(s)), s) << "trial " << trial;
  }
}

// --- Training ------------------------------------------------------------------------------------

TEST(Train, IdOrderAndHandComputedMerges) {
  // Words "ab" x1, "Ġab" x2, "b" x1: (a, b) occurs 3 times, then (Ġ, ab) twice, then nothing twice.
  const Tokenizer t = Tokenizer::train({"ab ab ab", "b"}, 1000, {"<|endoftext|>"});
  EXPECT_EQ(t.vocab_size(), 1 + 256 + 2);
  EXPECT_EQ(t.token(0), "<|endoftext|>");
  EXPECT_EQ(t.token(1), "!");    // bytes_to_unicode order
  EXPECT_EQ(t.token(256), "Ń");  // U+0143, byte 0xAD
  EXPECT_EQ(t.token(257), "ab");
  EXPECT_EQ(t.token(258), "Ġab");
  EXPECT_THAT(json::parse(t.to_json())["model"]["merges"], ElementsAre("a b", "Ġ ab"));
  EXPECT_THAT(t.encode("ab ab<|endoftext|>"), ElementsAre(257, 258, 0));
}

TEST(Train, TiesGoToTheSmallestSpelling) {
  // (a, b), (Ġ, c) and (c, d) all occur twice: "a" < "c" < "Ġ" byte-wise.
  const Tokenizer t = Tokenizer::train({"ab cd", "ab cd"}, 256 + 2, {});
  EXPECT_THAT(json::parse(t.to_json())["model"]["merges"], ElementsAre("a b", "c d"));
}

TEST(Train, InstructionsCompressAndTrainingIsDeterministic) {
  for (const std::string& s : instructions()) {
    const Ids ids = trained().encode(s);
    EXPECT_LE(ids.size() * 4, s.size()) << s;  // at least 4 bytes per token
    EXPECT_EQ(trained().decode(ids), s);
  }
  // 400 is not reached: training stops once no pair occurs twice.
  EXPECT_GT(trained().vocab_size(), 2 + 256 + 20);
  EXPECT_LT(trained().vocab_size(), 400);
  EXPECT_EQ(Tokenizer::train(instructions(), 400, {"<|endoftext|>", "<|padding|>"}).to_json(),
            trained().to_json());
  EXPECT_EQ(Tokenizer::from_json(trained().to_json()).to_json(), trained().to_json());
}

TEST(Train, BadArguments) {
  EXPECT_THROW(Tokenizer::train({"x"}, 256, {"<s>"}), TokenizerError);
  EXPECT_THROW(Tokenizer::train({"x"}, 300, {""}), TokenizerError);
  EXPECT_THROW(Tokenizer::train({"x"}, 300, {"<s>", "<s>"}), TokenizerError);
  EXPECT_THROW(Tokenizer::train({"x"}, 300, {"\xFF"}), TokenizerError);
}

// --- Malformed files -----------------------------------------------------------------------------

struct Malformed {
  const char* name;
  std::function<void(json&)> edit;
  const char* message;
};

TEST(Malformed, EachGivesAClearError) {
  const std::vector<Malformed> cases = {
      {"wrong model type", [](json& j) { j["model"]["type"] = "WordPiece"; },
       "tokenizer.json: model.type is \"WordPiece\", only \"BPE\" is supported"},
      {"missing vocab", [](json& j) { j["model"].erase("vocab"); }, "model.vocab is missing"},
      {"merge with unknown symbol",
       [](json& j) {
         j["model"]["vocab"].erase("Ġ");
         j["model"]["vocab"]["zz"] = 22;
       },
       "merge 0 \"Ġ t\": symbol \"Ġ\" is not in the vocabulary"},
      {"merged token not in vocab", [](json& j) { j["model"]["merges"].push_back("a b"); },
       "merge 25 \"a b\": the merged token \"ab\" is not in the vocabulary"},
      {"duplicate ids", [](json& j) { j["model"]["vocab"]["!"] = 3; },
       "model.vocab: id 3 is given to both \"!\" and \",\""},
      {"id gap", [](json& j) { j["model"]["vocab"]["Ġ"] = 60; }, "no token has id 22"},
      {"added token clash", [](json& j) { j["added_tokens"][2]["id"] = 5; },
       "added token \"    \" has id 5, which model.vocab gives to \"H\""},
      {"added tokens share an id", [](json& j) { j["added_tokens"][2]["id"] = 49; },
       "which another added token has"},
      {"duplicate merge", [](json& j) { j["model"]["merges"].push_back("Ġ t"); },
       "merge 25 \"Ġ t\" repeats merge 0"},
      {"merge with three parts", [](json& j) { j["model"]["merges"][0] = "Ġ t x"; },
       "expected two symbols separated by one space"},
      {"negative id", [](json& j) { j["model"]["vocab"]["!"] = -2; }, "outside 0.."},
      {"normalizer",
       [](json& j) {
         j["normalizer"] = {{"type", "NFKC"}};
       },
       "normalizer.type is \"NFKC\", only \"NFC\" is supported"},
      {"prefix space", [](json& j) { j["pre_tokenizer"]["add_prefix_space"] = true; },
       "pre_tokenizer.add_prefix_space is true, only false is supported"},
      {"dropout", [](json& j) { j["model"]["dropout"] = 0.1; }, "model.dropout is 0.1"},
      {"truncation",
       [](json& j) {
         j["truncation"] = {{"max_length", 8}};
       },
       "truncation is"},
      {"lstrip", [](json& j) { j["added_tokens"][0]["lstrip"] = true; },
       "lstrip true is not supported"},
      {"empty added token", [](json& j) { j["added_tokens"][2]["content"] = ""; },
       "content is empty"},
      {"not an object", [](json& j) { j = json::array(); },
       "the top level is an array, not an object"},
  };
  for (const Malformed& c : cases) {
    json file = json::parse(fixture_text());
    c.edit(file);
    try {
      Tokenizer::from_json(file.dump());
      ADD_FAILURE() << c.name << ": accepted";
    } catch (const TokenizerError& e) {
      EXPECT_THAT(e.what(), HasSubstr(c.message)) << c.name;
    }
  }
}

TEST(Malformed, BadJson) {
  try {
    Tokenizer::from_json("{\"model\": ");
    FAIL() << "accepted";
  } catch (const TokenizerError& e) {
    EXPECT_THAT(e.what(), HasSubstr("tokenizer.json: invalid JSON"));
  }
}

// --- Performance ---------------------------------------------------------------------------------

TEST(Performance, OneMegabyteEncodesQuickly) {
  std::string sentences, one_word(1 << 20, 'e');
  while (sentences.size() < (1 << 20)) sentences += "Stack the yellow cube on the red one.  ";
  for (const std::string* input : {&sentences, &one_word}) {
    const auto start = std::chrono::steady_clock::now();
    const Ids ids = trained().encode(*input);
    const double seconds =
        std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
    EXPECT_LT(seconds, 3.0);  // about 0.1 s in Release; the bound leaves room for sanitizers
    EXPECT_EQ(trained().decode(ids), *input);
  }
}

}  // namespace
}  // namespace slv
