// libFuzzer target for JSON request bodies (POST /v1/sessions, /v1/regress, /v1/step and
// /v1/sessions/{id}/step): body_from_json, then every request parser on what it returns, against a
// fixed model shape and small limits (request_checks.h). An ApiError with a 400 or 413 is the
// expected outcome for bad input; any other exception, crash or sanitizer report is a bug, and so
// is an accepted request outside the limits (joints, instruction, ER options, image size).
#include <string>

#include "request_checks.h"

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  slv::server::RequestBody body;
  try {
    body = slv::server::body_from_json(std::string(reinterpret_cast<const char*>(data), size),
                                       slv::fuzz::limits());
  } catch (const slv::server::ApiError& e) {
    slv::fuzz::check_error(e);
    return 0;
  }
  slv::fuzz::parse_requests(body);
  return 0;
}
