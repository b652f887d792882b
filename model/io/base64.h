// Base64 (RFC 4648, the standard alphabet) for images and state blobs inside JSON, on both sides
// of the API.
#pragma once

#include <cstdint>
#include <stdexcept>
#include <string>
#include <string_view>
#include <vector>

namespace slv {

class Base64Error : public std::invalid_argument {
 public:
  using std::invalid_argument::invalid_argument;
};

std::string base64_encode(const uint8_t* data, size_t size);

// Decodes the standard alphabet; '=' padding is optional, and line breaks (CR, LF), which the
// `base64` tool writes every 76 characters, are skipped. A "data:...;base64," prefix (a data URL)
// is skipped too. Anything else, or more than `max_bytes` of output, is a Base64Error naming the
// position.
std::vector<uint8_t> base64_decode(std::string_view text, size_t max_bytes = SIZE_MAX);

}  // namespace slv
