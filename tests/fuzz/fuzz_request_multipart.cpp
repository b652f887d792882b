// libFuzzer target for multipart/form-data request bodies: body_from_multipart, then every request
// parser on what it returns, against the fixed model shape and limits of request_checks.h. An
// ApiError with a 400 or 413 is the expected outcome for bad input; any other exception, crash or
// sanitizer report is a bug, and so is an accepted request outside the limits.
//
// Debian's cpp-httplib is the split build: its MultipartFormDataParser lives in libcpp-httplib's
// .cc, absent from httplib.h, so the input is split here with a framing of its own. Parts are
// separated by "\r\n--slvboundary\r\n"; a part is its name, "\r\n", then its content (a part
// without "\r\n" is a name with empty content). As the server's convert() gets them from
// httplib's Request::files, a multimap, the parts are ordered by name, duplicates in input order.
// Content type and file name stay empty: body_from_multipart reads neither.
#include <algorithm>
#include <map>
#include <string>

#include "request_checks.h"

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  static const std::string kDelimiter = "\r\n--slvboundary\r\n";
  const std::string input(reinterpret_cast<const char*>(data), size);
  std::multimap<std::string, slv::server::FormPart> files;
  for (size_t at = 0; at <= input.size();) {
    const size_t end = std::min(input.find(kDelimiter, at), input.size());
    const std::string part = input.substr(at, end - at);
    const size_t eol = std::min(part.find("\r\n"), part.size());
    const std::string name = part.substr(0, eol);
    files.emplace(name,
                  slv::server::FormPart{name, part.substr(std::min(eol + 2, part.size())), "", ""});
    at = end + kDelimiter.size();
  }
  std::vector<slv::server::FormPart> parts;
  for (const auto& [name, part] : files) parts.push_back(part);

  slv::server::RequestBody body;
  try {
    body = slv::server::body_from_multipart(parts, slv::fuzz::limits());
  } catch (const slv::server::ApiError& e) {
    slv::fuzz::check_error(e);
    return 0;
  }
  slv::fuzz::parse_requests(body);
  return 0;
}
