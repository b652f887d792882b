// libFuzzer target for base64_decode (images and state blobs in JSON bodies) under a small output
// limit. Rejecting text with Base64Error is the expected outcome; any other exception, crash or
// sanitizer report is a bug, and so is an inconsistent decoding: what decodes must be 3 bytes per
// 4 characters of the alphabet, within the limit, and decode the same after re-encoding; the input
// bytes, encoded, must decode to themselves, with a limit of exactly their size but not one less.
#include <cctype>
#include <string>
#include <string_view>
#include <vector>

#include "io/base64.h"

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  constexpr size_t kMaxBytes = 1024;
  const std::string_view text(reinterpret_cast<const char*>(data), size);
  const std::vector<uint8_t> input(data, data + size);
  const std::string encoded = slv::base64_encode(data, size);
  if (slv::base64_decode(encoded, size) != input) __builtin_trap();
  if (size > 0) {
    try {
      slv::base64_decode(encoded, size - 1);
      __builtin_trap();
    } catch (const slv::Base64Error&) {
    }
  }
  try {
    const std::vector<uint8_t> bytes = slv::base64_decode(text, kMaxBytes);
    size_t digits = 0;
    for (char c : text.substr(text.substr(0, 5) == "data:" ? text.find(',') + 1 : 0))
      digits += std::isalnum(static_cast<unsigned char>(c)) || c == '+' || c == '/';
    const std::string again = slv::base64_encode(bytes.data(), bytes.size());
    if (bytes.size() > kMaxBytes || bytes.size() != digits * 3 / 4 ||
        again.size() != (bytes.size() + 2) / 3 * 4 || slv::base64_decode(again, kMaxBytes) != bytes)
      __builtin_trap();
  } catch (const slv::Base64Error&) {
  }
  return 0;
}
