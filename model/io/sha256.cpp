#include "io/sha256.h"

#include <algorithm>

namespace slv {
namespace {

// FIPS 180-4 §4.2.2: the first 32 bits of the fractional parts of the cube roots of the first
// 64 primes.
constexpr uint32_t kRound[64] = {
    0x428a2f98, 0x71374491, 0xb5c0fbcf, 0xe9b5dba5, 0x3956c25b, 0x59f111f1, 0x923f82a4, 0xab1c5ed5,
    0xd807aa98, 0x12835b01, 0x243185be, 0x550c7dc3, 0x72be5d74, 0x80deb1fe, 0x9bdc06a7, 0xc19bf174,
    0xe49b69c1, 0xefbe4786, 0x0fc19dc6, 0x240ca1cc, 0x2de92c6f, 0x4a7484aa, 0x5cb0a9dc, 0x76f988da,
    0x983e5152, 0xa831c66d, 0xb00327c8, 0xbf597fc7, 0xc6e00bf3, 0xd5a79147, 0x06ca6351, 0x14292967,
    0x27b70a85, 0x2e1b2138, 0x4d2c6dfc, 0x53380d13, 0x650a7354, 0x766a0abb, 0x81c2c92e, 0x92722c85,
    0xa2bfe8a1, 0xa81a664b, 0xc24b8b70, 0xc76c51a3, 0xd192e819, 0xd6990624, 0xf40e3585, 0x106aa070,
    0x19a4c116, 0x1e376c08, 0x2748774c, 0x34b0bcb5, 0x391c0cb3, 0x4ed8aa4a, 0x5b9cca4f, 0x682e6ff3,
    0x748f82ee, 0x78a5636f, 0x84c87814, 0x8cc70208, 0x90befffa, 0xa4506ceb, 0xbef9a3f7, 0xc67178f2};

// §5.3.3: the first 32 bits of the fractional parts of the square roots of the first 8 primes.
constexpr std::array<uint32_t, 8> kInitial = {0x6a09e667, 0xbb67ae85, 0x3c6ef372, 0xa54ff53a,
                                              0x510e527f, 0x9b05688c, 0x1f83d9ab, 0x5be0cd19};

uint32_t rotr(uint32_t x, int n) {
  return (x >> n) | (x << (32 - n));
}

}  // namespace

Sha256::Sha256() : state_(kInitial) {}

// §6.2.2, one 512-bit block; words are big-endian.
void Sha256::compress(const uint8_t* block) {
  uint32_t w[64];
  for (int t = 0; t < 16; ++t) {
    w[t] = uint32_t(block[4 * t]) << 24 | uint32_t(block[4 * t + 1]) << 16 |
           uint32_t(block[4 * t + 2]) << 8 | uint32_t(block[4 * t + 3]);
  }
  for (int t = 16; t < 64; ++t) {
    const uint32_t s0 = rotr(w[t - 15], 7) ^ rotr(w[t - 15], 18) ^ (w[t - 15] >> 3);
    const uint32_t s1 = rotr(w[t - 2], 17) ^ rotr(w[t - 2], 19) ^ (w[t - 2] >> 10);
    w[t] = w[t - 16] + s0 + w[t - 7] + s1;
  }
  uint32_t a = state_[0], b = state_[1], c = state_[2], d = state_[3];
  uint32_t e = state_[4], f = state_[5], g = state_[6], h = state_[7];
  for (int t = 0; t < 64; ++t) {
    const uint32_t t1 =
        h + (rotr(e, 6) ^ rotr(e, 11) ^ rotr(e, 25)) + ((e & f) ^ (~e & g)) + kRound[t] + w[t];
    const uint32_t t2 = (rotr(a, 2) ^ rotr(a, 13) ^ rotr(a, 22)) + ((a & b) ^ (a & c) ^ (b & c));
    h = g;
    g = f;
    f = e;
    e = d + t1;
    d = c;
    c = b;
    b = a;
    a = t1 + t2;
  }
  const uint32_t out[8] = {a, b, c, d, e, f, g, h};
  for (int i = 0; i < 8; ++i) state_[i] += out[i];
}

void Sha256::update(const uint8_t* data, size_t size) {
  length_ += size;
  while (size > 0) {
    if (filled_ == 0 && size >= 64) {  // whole blocks straight from the input
      compress(data);
      data += 64;
      size -= 64;
      continue;
    }
    const size_t n = std::min(size, 64 - filled_);
    std::copy(data, data + n, block_.begin() + filled_);
    filled_ += n;
    data += n;
    size -= n;
    if (filled_ == 64) {
      compress(block_.data());
      filled_ = 0;
    }
  }
}

std::array<uint8_t, 32> Sha256::digest() {
  // §5.1.1: a 1 bit, zeros up to 56 bytes mod 64, then the bit length as a big-endian 64-bit word.
  const uint64_t bits = length_ * 8;
  const uint8_t one = 0x80, zero = 0;
  update(&one, 1);
  while (filled_ != 56) update(&zero, 1);
  uint8_t tail[8];
  for (int i = 0; i < 8; ++i) tail[i] = uint8_t(bits >> (56 - 8 * i));
  update(tail, 8);
  std::array<uint8_t, 32> out;
  for (size_t w = 0; w < 8; ++w)
    for (size_t b = 0; b < 4; ++b) out[4 * w + b] = uint8_t(state_[w] >> (24 - 8 * b));
  return out;
}

std::string Sha256::hex_digest() {
  static constexpr char kHex[] = "0123456789abcdef";
  std::string hex;
  for (uint8_t byte : digest()) {
    hex += kHex[byte >> 4];
    hex += kHex[byte & 0xf];
  }
  return hex;
}

std::array<uint8_t, 32> hmac_sha256(const uint8_t* key, size_t key_size, const uint8_t* data,
                                    size_t size) {
  // RFC 2104: a key longer than the block is hashed first; then H(K ^ opad || H(K ^ ipad || m)).
  std::array<uint8_t, 64> block{};
  if (key_size > block.size()) {
    Sha256 sha;
    sha.update(key, key_size);
    const std::array<uint8_t, 32> hashed = sha.digest();
    std::copy(hashed.begin(), hashed.end(), block.begin());
  } else {
    std::copy(key, key + key_size, block.begin());
  }
  std::array<uint8_t, 64> inner_key, outer_key;
  for (size_t i = 0; i < block.size(); ++i) {
    inner_key[i] = uint8_t(block[i] ^ 0x36);
    outer_key[i] = uint8_t(block[i] ^ 0x5c);
  }
  Sha256 inner;
  inner.update(inner_key.data(), inner_key.size());
  inner.update(data, size);
  const std::array<uint8_t, 32> inner_digest = inner.digest();
  Sha256 outer;
  outer.update(outer_key.data(), outer_key.size());
  outer.update(inner_digest.data(), inner_digest.size());
  return outer.digest();
}

std::string sha256_hex(const uint8_t* data, size_t size) {
  Sha256 sha;
  sha.update(data, size);
  return sha.hex_digest();
}

std::string sha256_hex(std::string_view bytes) {
  return sha256_hex(reinterpret_cast<const uint8_t*>(bytes.data()), bytes.size());
}

}  // namespace slv
