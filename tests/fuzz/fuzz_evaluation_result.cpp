// libFuzzer target for an evaluation's result file read back (outcome_of, as `slv-sim eval
// --resume` reads the files already in its folder) and for the summary and the table made from
// it. Rejecting a file with std::invalid_argument is the expected outcome for garbage, with a
// message that is valid UTF-8; any other exception, crash or sanitizer report is a bug.
#include <nlohmann/json.hpp>
#include <stdexcept>

#include "evaluation.h"

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  const nlohmann::json file = nlohmann::json::parse(data, data + size, nullptr, false);
  if (file.is_discarded()) return 0;  // kept_outcome() runs the episode again
  slv::sim::EpisodeOutcome outcome;
  try {
    outcome = slv::sim::outcome_of(file);
  } catch (const std::invalid_argument& e) {
    (void)nlohmann::json(e.what()).dump();  // throws on invalid UTF-8
    return 0;
  }
  (void)slv::sim::table_markdown({outcome});
  (void)slv::sim::summary_json({outcome}, {}).dump();  // dump() throws on invalid UTF-8
  return 0;
}
