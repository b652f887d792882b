// libFuzzer target for the episode spec reader. Rejecting an input with SpecError is the expected
// outcome for garbage, with a message that is valid UTF-8; any other exception, crash or sanitizer
// report is a bug. What is accepted must survive writing and reading back unchanged.
#include <nlohmann/json.hpp>
#include <string>

#include "episode_spec.h"

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  std::vector<slv::sim::EpisodeSpec> specs;
  try {
    specs = slv::sim::parse_episode_specs(std::string(reinterpret_cast<const char*>(data), size));
  } catch (const slv::sim::SpecError& e) {
    (void)nlohmann::json(e.what()).dump();  // throws on invalid UTF-8
    return 0;
  }
  const std::string written = slv::sim::episode_specs_json(specs);
  if (slv::sim::episode_specs_json(slv::sim::parse_episode_specs(written)) != written)
    __builtin_trap();
  return 0;
}
