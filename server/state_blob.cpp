#include "server/state_blob.h"

#include <cmath>
#include <cstring>
#include <stdexcept>

#include "io/base64.h"
#include "io/sha256.h"

namespace slv::server {
namespace {

constexpr char kMagic[4] = {'S', 'L', 'V', 'S'};
constexpr uint16_t kVersion = 1;
constexpr size_t kMac = 32;
constexpr size_t kMaxBlobBytes = 1 << 20;

void put(std::string& out, uint32_t v, int bytes) {
  for (int i = 0; i < bytes; ++i) out += char(v >> (8 * i) & 0xff);
}

// A count in `bytes` bytes; a state too large for the format is the server's error, not a blob
// that would decode to another state.
void put_count(std::string& out, size_t n, int bytes) {
  if (bytes < 4 && n >> (8 * bytes) != 0)
    throw std::length_error("state: " + std::to_string(n) + " does not fit the blob's count");
  put(out, uint32_t(n), bytes);
}

void put_floats(std::string& out, const std::vector<float>& values, int count_bytes) {
  put_count(out, values.size(), count_bytes);
  for (float f : values) {
    uint32_t bits;
    std::memcpy(&bits, &f, 4);
    put(out, bits, 4);
  }
}

// Reads the payload front to back; every read past the end is a malformed blob.
struct Reader {
  const std::string& data;
  size_t at = 0;
  uint32_t get(int bytes) {
    if (data.size() - at < size_t(bytes)) throw StateError("state: the blob is truncated", false);
    uint32_t v = 0;
    for (int i = 0; i < bytes; ++i) v |= uint32_t(uint8_t(data[at + size_t(i)])) << (8 * i);
    at += size_t(bytes);
    return v;
  }
  std::vector<float> floats(int count_bytes) {
    const uint32_t n = get(count_bytes);
    if ((data.size() - at) / 4 < n) throw StateError("state: the blob is truncated", false);
    std::vector<float> out(n);
    for (float& f : out) {
      const uint32_t bits = get(4);
      std::memcpy(&f, &bits, 4);
    }
    return out;
  }
};

}  // namespace

StateCodec::StateCodec(const std::string& model_sha256, std::string key) : key_(std::move(key)) {
  if (model_sha256.size() != 64) throw std::invalid_argument("model sha256 must be 64 hex digits");
  for (size_t i = 0; i < 64; i += 2)
    model_ += char(std::stoi(model_sha256.substr(i, 2), nullptr, 16));
}

std::string StateCodec::encode(const EpisodeState& s) const {
  std::string payload(kMagic, 4);
  put(payload, kVersion, 2);
  payload += model_;
  put(payload, uint32_t(s.steps), 4);
  put_count(payload, s.instruction.size(), 2);
  payload += s.instruction;
  put_floats(payload, s.slv, 2);
  put_count(payload, s.lstm_h.size(), 2);
  for (size_t l = 0; l < s.lstm_h.size(); ++l) {
    put_floats(payload, s.lstm_h[l], 4);
    put_floats(payload, s.lstm_c[l], 4);
  }
  const auto mac = hmac_sha256(reinterpret_cast<const uint8_t*>(key_.data()), key_.size(),
                               reinterpret_cast<const uint8_t*>(payload.data()), payload.size());
  payload.append(reinterpret_cast<const char*>(mac.data()), mac.size());
  return base64_encode(reinterpret_cast<const uint8_t*>(payload.data()), payload.size());
}

EpisodeState StateCodec::decode(const std::string& blob) const {
  std::vector<uint8_t> bytes;
  try {
    bytes = base64_decode(blob, kMaxBlobBytes);
  } catch (const Base64Error& e) {
    throw StateError(std::string("state: ") + e.what(), false);
  }
  if (bytes.size() < 4 + 2 + 32 + kMac || std::memcmp(bytes.data(), kMagic, 4) != 0)
    throw StateError("state: not a state blob of this server", false);
  const std::string payload(bytes.begin(), bytes.end() - kMac);
  const auto mac = hmac_sha256(reinterpret_cast<const uint8_t*>(key_.data()), key_.size(),
                               reinterpret_cast<const uint8_t*>(payload.data()), payload.size());
  // Compared in constant time: the position of a first difference must not leak.
  uint8_t diff = 0;
  for (size_t i = 0; i < kMac; ++i) diff |= uint8_t(mac[i] ^ bytes[payload.size() + i]);
  if (diff != 0)
    throw StateError("state: the blob is damaged or was not made by this server", false);

  Reader r{payload, 4};
  if (r.get(2) != kVersion) throw StateError("state: unknown blob format version", false);
  if (payload.compare(r.at, 32, model_) != 0)
    throw StateError("state: the blob belongs to another model version", true);
  r.at += 32;
  EpisodeState s;
  s.steps = int(r.get(4));
  const uint32_t length = r.get(2);
  if (payload.size() - r.at < length) throw StateError("state: the blob is truncated", false);
  s.instruction = payload.substr(r.at, length);
  r.at += length;
  s.slv = r.floats(2);
  const uint32_t layers = r.get(2);
  for (uint32_t l = 0; l < layers; ++l) {
    s.lstm_h.push_back(r.floats(4));
    s.lstm_c.push_back(r.floats(4));
  }
  if (r.at != payload.size()) throw StateError("state: trailing bytes in the blob", false);
  if (s.steps < 0) throw StateError("state: bad step count", false);
  // Only a forger who knows the key gets here, but a NaN must not reach the model either way.
  const auto finite = [](const std::vector<float>& v) {
    for (float f : v)
      if (!std::isfinite(f)) return false;
    return true;
  };
  bool ok = finite(s.slv);
  for (size_t l = 0; l < s.lstm_h.size(); ++l)
    ok = ok && finite(s.lstm_h[l]) && finite(s.lstm_c[l]);
  if (!ok) throw StateError("state: a value that is not finite", false);
  return s;
}

}  // namespace slv::server
