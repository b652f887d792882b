// libFuzzer target for the tokenizer: the tokenizer.json parser and encode/decode on arbitrary
// bytes. TokenizerError is the expected outcome for a malformed file or an unencodable byte; any
// other exception, crash, sanitizer report or broken round trip is a bug.
#include <nlohmann/json.hpp>
#include <optional>

#include "text/tokenizer.h"

namespace {

// A small vocabulary with special tokens and NeoX-style normalized space-run tokens.
slv::Tokenizer fixed_tokenizer(bool nfc) {
  const slv::Tokenizer trained = slv::Tokenizer::train(
      {"Lift the red cube", "Roll the green cube", "Stack the blue cube to the red", "ab  ab   ab"},
      320, {"<|endoftext|>", "<|padding|>"});
  nlohmann::json file = nlohmann::json::parse(trained.to_json());
  for (int length = 3; length >= 2; --length) {
    file["added_tokens"].push_back({{"id", trained.vocab_size() + 3 - length},
                                    {"content", std::string(length, ' ')},
                                    {"special", false},
                                    {"normalized", true}});
  }
  if (nfc) file["normalizer"] = {{"type", "NFC"}};
  return slv::Tokenizer::from_json(file.dump());
}

}  // namespace

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  const std::string input(reinterpret_cast<const char*>(data), size);

  // Without a normalizer every byte string round-trips exactly; with NFC, a decoded text is stable.
  static const slv::Tokenizer exact = fixed_tokenizer(false), nfc = fixed_tokenizer(true);
  if (exact.decode(exact.encode(input)) != input) __builtin_trap();
  const std::string normalized = nfc.decode(nfc.encode(input));
  if (nfc.decode(nfc.encode(normalized)) != normalized) __builtin_trap();

  // Whatever parses must write out and parse back to the same file, and encode like the original.
  std::optional<slv::Tokenizer> parsed;
  try {
    parsed = slv::Tokenizer::from_json(input);
  } catch (const slv::TokenizerError&) {
    return 0;
  }
  const std::string written = parsed->to_json();
  const slv::Tokenizer again = slv::Tokenizer::from_json(written);
  if (again.to_json() != written) __builtin_trap();
  try {
    const std::vector<int> ids = parsed->encode(input);
    if (again.encode(input) != ids) __builtin_trap();
    parsed->decode(ids);
  } catch (const slv::TokenizerError&) {
    // A vocabulary without some byte's symbol cannot encode that byte.
  }
  return 0;
}
