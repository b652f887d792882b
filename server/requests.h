// Request bodies of the API into the engine's requests, with every field checked: the JSON form
// (images as base64 strings) and the multipart form (`curl -F image=@frame.png -F instruction=...`)
// give the same fields, and every problem is an ApiError with the HTTP status, a stable code and a
// message for the client. Nothing here knows HTTP; the routes pass bodies in and errors out.
//
// JSON (the body, and multipart's joints and er) nested deeper than 32 levels is invalid_json.
//
// Fields (both forms):
//   instruction  text, 1..max_instruction_bytes, valid UTF-8
//   image        PNG or JPEG, any size up to max_image_pixels (JSON: base64 or a data URL)
//   joints       array of the model's joint count, finite, within each joint's range (rad, m)
//                widened by the range's own width on either side (multipart: the JSON array
//                as text)
//   mask_b, mask_c  optional, both or neither: PNG images of any size, resized to the model's
//                image; a pixel is shown where any channel is 128 or more
//   er           optional object: iterations 0..max_er_iterations, learning_rate (0, 1],
//                max_gradient_norm [0, 1000], token_loss_cap [0, 1000], starts (at most
//                max_er_starts SLVs, each of the model's SLV size, values in [-100, 100]);
//                iterations times the runs (zero and each start) at most max_er_iterations
//                (multipart: the JSON object as text)
//   state        the stateless step's blob (text)
#pragma once

#include <map>
#include <nlohmann/json.hpp>
#include <stdexcept>
#include <string>
#include <vector>

#include "server/engine.h"

namespace slv::server {

class ApiError : public std::runtime_error {
 public:
  ApiError(int status, std::string code, const std::string& message)
      : std::runtime_error(message), status(status), code(std::move(code)) {}
  int status;
  std::string code;
};

struct Limits {
  size_t max_body_bytes = 8 << 20;
  size_t max_instruction_bytes = 500;
  size_t max_image_pixels = 4096 * 4096;  // decoded, checked from the header first
  int max_er_iterations = 100;            // of all the regression's runs together
  size_t max_er_starts = 4;               // each start is one more regression
};

// One part of a multipart/form-data body.
struct FormPart {
  std::string name, content, content_type, filename;
};

// The fields of one request: text and numbers in `fields`, image bytes in `files`.
struct RequestBody {
  nlohmann::json fields = nlohmann::json::object();
  std::map<std::string, std::string> files;
};

RequestBody body_from_json(const std::string& text, const Limits& limits);
RequestBody body_from_multipart(const std::vector<FormPart>& parts, const Limits& limits);

// What the model needs to know to check a request.
struct ModelShape {
  int image_size = 64;
  std::vector<float> joint_min, joint_max;
  ErOptions er_defaults;
  Index slv_dim = 5;
};
ModelShape model_shape(const Engine& engine);

// POST /v1/sessions and POST /v1/regress.
RegressRequest regress_request(const RequestBody& body, const ModelShape& model,
                               const Limits& limits);
// POST /v1/sessions/{id}/step and POST /v1/step; the instruction is the session's.
StepRequest step_request(const RequestBody& body, const ModelShape& model, const Limits& limits,
                         bool stateless);
// POST /v1/step: the state blob.
std::string state_field(const RequestBody& body);

}  // namespace slv::server
