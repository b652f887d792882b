// libFuzzer target for the bundle's config.json reader and the mask options inside it, which the
// server reads when it loads the bundle. Rejecting an input with BundleError (the config) or
// std::invalid_argument (the mask options) is the expected outcome for garbage, with a message
// that is valid UTF-8; any other exception, crash or sanitizer report is a bug.
#include <string>

#include "bundle/bundle.h"
#include "perception/mask_predictor.h"

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  slv::BundleConfig config;
  try {
    config = slv::config_from_json(std::string(reinterpret_cast<const char*>(data), size));
  } catch (const slv::BundleError& e) {
    // Messages must be valid UTF-8 (dump throws otherwise), so that a server can send them as JSON.
    (void)nlohmann::json(e.what()).dump();
    return 0;
  }
  // Whatever is accepted must be written back and read again to the same document, so the writer
  // is fuzzed too.
  const nlohmann::json doc = slv::config_to_json(config.info, config.weights);
  if (slv::config_to_json(slv::config_from_json(doc.dump()).info, config.weights) != doc) {
    __builtin_trap();
  }
  // Mask options that read must write back to the same options.
  try {
    const nlohmann::json masks =
        slv::mask_options_json(slv::parse_mask_options(config.info.mask_predictor));
    if (slv::mask_options_json(slv::parse_mask_options(masks)) != masks) __builtin_trap();
  } catch (const std::invalid_argument& e) {
    (void)nlohmann::json(e.what()).dump();
  }
  return 0;
}
