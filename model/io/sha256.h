// SHA-256 (FIPS 180-4), for the model bundle's checksum of its weights file. None of the
// project's dependencies provides it.
#pragma once

#include <array>
#include <cstddef>
#include <cstdint>
#include <string>
#include <string_view>

namespace slv {

// Incremental: update() any number of times, then hex_digest() once.
class Sha256 {
 public:
  Sha256();
  void update(const uint8_t* data, size_t size);
  // Pads and finishes the message; the object is spent afterwards.
  std::array<uint8_t, 32> digest();
  std::string hex_digest();

 private:
  void compress(const uint8_t* block);

  std::array<uint32_t, 8> state_;
  std::array<uint8_t, 64> block_{};
  size_t filled_ = 0;    // bytes waiting in block_
  uint64_t length_ = 0;  // message length in bytes
};

// The digest of a whole buffer as 64 lowercase hex digits.
std::string sha256_hex(const uint8_t* data, size_t size);
std::string sha256_hex(std::string_view bytes);

// HMAC-SHA-256 (RFC 2104): authenticates `data` under `key`.
std::array<uint8_t, 32> hmac_sha256(const uint8_t* key, size_t key_size, const uint8_t* data,
                                    size_t size);

}  // namespace slv
