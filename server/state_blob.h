// The episode state of the stateless API (POST /v1/regress, POST /v1/step) as an opaque string the
// client carries: the SLV, the LSTM's state and the step count, bound to one model version and
// authenticated, so that any replica with the same model and key can serve the next step.
//
// Layout before base64: "SLVS", format version (u16), the model's weights SHA-256 (32 bytes),
// steps (u32), the instruction (u16 length + UTF-8 bytes), the SLV (u16 count + f32 values), the
// LSTM layers (u16 count, then per layer u32 count + f32 values of h, likewise c), then
// HMAC-SHA-256 of all of it under the server's state key. Little-endian throughout.
#pragma once

#include <stdexcept>
#include <string>

#include "server/engine.h"

namespace slv::server {

class StateError : public std::invalid_argument {
 public:
  // `other_model`: a well-formed blob, authenticated, but for another model version.
  StateError(const std::string& message, bool other_model)
      : std::invalid_argument(message), other_model(other_model) {}
  bool other_model;
};

class StateCodec {
 public:
  // `model_sha256`: 64 hex digits; `key`: the secret shared by the replicas (any bytes; an empty
  // key authenticates nothing against a client, but still catches damage).
  StateCodec(const std::string& model_sha256, std::string key);

  std::string encode(const EpisodeState& state) const;
  // Throws StateError: malformed, damaged or forged (other_model false), or for another model
  // version (other_model true).
  EpisodeState decode(const std::string& blob) const;

 private:
  std::string model_;  // 32 raw bytes
  std::string key_;
};

}  // namespace slv::server
