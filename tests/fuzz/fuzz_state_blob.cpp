// libFuzzer target for the state blobs of the stateless API (StateCodec, fixed model version and
// key). The input is used three ways: as blob text, which decode must refuse with StateError or
// accept; as a payload signed with the key, so that the parsing behind the MAC is reached (by a
// forger who knows the key); and as the material of an EpisodeState, which must come back from
// encode and decode unchanged, be refused (with other_model) by a codec of another model or key,
// and be refused once any bit of its blob is flipped. Any other exception, crash or sanitizer
// report is a bug, and so is an accepted blob that does not encode back to the same bytes.
#include <fuzzer/FuzzedDataProvider.h>

#include <climits>
#include <cstring>

#include "io/base64.h"
#include "io/sha256.h"
#include "server/state_blob.h"

namespace {

using slv::server::EpisodeState;
using slv::server::StateCodec;
using slv::server::StateError;

const std::string kModel = "9f86d081884c7d659a2feaa0c55ad015a3bf4f1b2b0b822cd15d6c15b0f00a08";
const std::string kOtherModel = "60303ae22b998861bce3b28f33eec1be758a213c86c93c076dbe9f558c11c752";
const std::string kKey = "fuzz state key";

void check(bool ok) {
  if (!ok) __builtin_trap();
}

std::string text(const std::vector<uint8_t>& bytes) {
  return slv::base64_encode(bytes.data(), bytes.size());
}

bool same(const std::vector<float>& a, const std::vector<float>& b) {
  return a.size() == b.size() && (a.empty() || std::memcmp(a.data(), b.data(), 4 * a.size()) == 0);
}

bool same(const EpisodeState& a, const EpisodeState& b) {
  if (a.steps != b.steps || a.instruction != b.instruction || !same(a.slv, b.slv) ||
      a.lstm_h.size() != b.lstm_h.size() || a.lstm_c.size() != b.lstm_c.size())
    return false;
  for (size_t l = 0; l < a.lstm_h.size(); ++l)
    if (!same(a.lstm_h[l], b.lstm_h[l]) || !same(a.lstm_c[l], b.lstm_c[l])) return false;
  return true;
}

// A blob decode accepts is canonical: encoding the state gives back its bytes.
void decode_blob(const StateCodec& codec, const std::string& blob) {
  try {
    const EpisodeState s = codec.decode(blob);
    check(s.steps >= 0 && codec.encode(s) == text(slv::base64_decode(blob)));
  } catch (const StateError&) {
  }
}

std::vector<float> floats(FuzzedDataProvider& in) {
  std::vector<float> out(in.ConsumeIntegralInRange<size_t>(0, 24));
  for (float& f : out) {
    const uint32_t bits = in.ConsumeIntegral<uint32_t>();
    std::memcpy(&f, &bits, 4);
  }
  return out;
}

bool finite(const EpisodeState& s) {
  std::vector<float> all = s.slv;
  for (size_t l = 0; l < s.lstm_h.size(); ++l) {
    all.insert(all.end(), s.lstm_h[l].begin(), s.lstm_h[l].end());
    all.insert(all.end(), s.lstm_c[l].begin(), s.lstm_c[l].end());
  }
  for (float f : all)
    if (!std::isfinite(f)) return false;
  return true;
}

// Throws StateError, with `other_model` as given.
void refused(const StateCodec& codec, const std::string& blob, bool other_model) {
  try {
    codec.decode(blob);
  } catch (const StateError& e) {
    check(e.other_model == other_model);
    return;
  }
  __builtin_trap();
}

}  // namespace

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  static const StateCodec codec(kModel, kKey), other_model(kOtherModel, kKey),
      other_key(kModel, kKey + "!");
  const std::string input(reinterpret_cast<const char*>(data), size);
  decode_blob(codec, input);

  // The input as a signed payload, with the header in front when the first byte is odd.
  if (size > 0) {
    std::string payload;
    if (data[0] & 1) {
      payload = "SLVS" + std::string("\x01\x00", 2);
      for (size_t i = 0; i < 64; i += 2)
        payload += char(std::stoi(kModel.substr(i, 2), nullptr, 16));
    }
    payload += input.substr(1);
    const auto mac =
        slv::hmac_sha256(reinterpret_cast<const uint8_t*>(kKey.data()), kKey.size(),
                         reinterpret_cast<const uint8_t*>(payload.data()), payload.size());
    payload.append(reinterpret_cast<const char*>(mac.data()), mac.size());
    decode_blob(codec, slv::base64_encode(reinterpret_cast<const uint8_t*>(payload.data()),
                                          payload.size()));
  }

  // The input as the material of a state.
  FuzzedDataProvider in(data, size);
  EpisodeState s;
  s.steps = in.ConsumeIntegralInRange<int>(0, INT_MAX);
  s.instruction = in.ConsumeRandomLengthString(256);
  s.slv = floats(in);
  for (size_t l = in.ConsumeIntegralInRange<size_t>(0, 3); l > 0; --l) {
    s.lstm_h.push_back(floats(in));
    s.lstm_c.push_back(floats(in));
  }
  const std::string blob = codec.encode(s);
  if (finite(s))
    check(same(codec.decode(blob), s));
  else
    refused(codec, blob, false);
  refused(other_model, blob, true);
  refused(other_key, blob, false);
  std::vector<uint8_t> bytes = slv::base64_decode(blob);
  const size_t bit = in.ConsumeIntegralInRange<size_t>(0, 8 * bytes.size() - 1);
  bytes[bit / 8] ^= uint8_t(1 << (bit % 8));
  refused(codec, text(bytes), false);
  return 0;
}
