// libFuzzer target for the demonstration manifest reader. Rejecting an input with
// std::runtime_error is the expected outcome for garbage, with a message that is valid UTF-8; any
// other exception, crash or sanitizer report is a bug. Mutated inputs rarely keep a matching
// content hash, so each one that is a JSON object is also read with its hash made to match, which
// lets the fuzzer reach the checks of the sequence entries.
#include <nlohmann/json.hpp>
#include <string>

#include "io/sha256.h"
#include "train/demonstrations.h"

namespace {

void parse(const std::string& text) {
  try {
    const slv::DemonstrationSet set = slv::parse_demonstration_manifest(text);
    if (set.sequences.empty() || set.joint_names.size() != set.joint_lower.size()) __builtin_trap();
  } catch (const std::runtime_error& e) {
    (void)nlohmann::json(e.what()).dump();  // throws on invalid UTF-8
  }
}

}  // namespace

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  const std::string text(reinterpret_cast<const char*>(data), size);
  parse(text);
  nlohmann::json m = nlohmann::json::parse(text, nullptr, false);
  if (m.is_object() && m.contains("sequences")) {
    const std::string sequences =
        m["sequences"].dump(-1, ' ', false, nlohmann::json::error_handler_t::replace);
    m["content_sha256"] = slv::sha256_hex(sequences);
    parse(m.dump(-1, ' ', false, nlohmann::json::error_handler_t::replace));
  }
  return 0;
}
