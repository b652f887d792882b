// Shared by fuzz_request_json and fuzz_request_multipart: the model shape and limits requests are
// parsed against, and the invariants of what the parsers accept. A violated invariant is a
// __builtin_trap(); an ApiError must carry a 400 (or a 413 for an image over the pixel limit).
#pragma once

#include <cmath>
#include <string>

#include "server/requests.h"
#include "text/unicode.h"

namespace slv::fuzz {

inline const server::ModelShape& model() {
  // A Panda's seven joints (rad) and its gripper opening (m), as slv-train's defaults.
  static const server::ModelShape shape{
      16,
      {-2.8973f, -1.7628f, -2.8973f, -3.0718f, -2.8973f, -0.0175f, -2.8973f, 0.0f},
      {2.8973f, 1.7628f, 2.8973f, -0.0698f, 2.8973f, 3.7525f, 2.8973f, 0.04f},
      ErOptions{}};
  return shape;
}

inline const server::Limits& limits() {
  static const server::Limits l = [] {
    server::Limits l;
    l.max_body_bytes = 1 << 16;
    l.max_instruction_bytes = 64;
    l.max_image_pixels = 256 * 256;  // decompression bombs stay cheap
    l.max_er_iterations = 20;
    return l;
  }();
  return l;
}

inline void check(bool ok) {
  if (!ok) __builtin_trap();
}

inline void check_error(const server::ApiError& e) {
  check(!e.code.empty());
  check(e.status == 400 || (e.status == 413 && e.code == "image_too_large"));
}

// What either body_from_* returns: images in `files`, everything else in `fields`.
inline void check_body(const server::RequestBody& body) {
  for (const auto& [name, bytes] : body.files)
    check(name == "image" || name == "mask_b" || name == "mask_c");
  for (const auto& [name, value] : body.fields.items())
    check(name != "image" && name != "mask_b" && name != "mask_c");
}

inline void check_image(const Image& image) {
  check(image.width >= 1 && image.height >= 1 &&
        size_t(image.width) * size_t(image.height) <= limits().max_image_pixels &&
        image.rgb.size() == 3 * size_t(image.width) * size_t(image.height));
}

inline void check_frame(const Image& image, const std::vector<double>& joints,
                        const std::optional<server::ClientMasks>& masks) {
  check_image(image);
  const server::ModelShape& m = model();
  check(joints.size() == m.joint_min.size());
  for (size_t i = 0; i < joints.size(); ++i) {
    const double margin = 0.1 * (m.joint_max[i] - m.joint_min[i]);
    check(std::isfinite(joints[i]) && joints[i] >= m.joint_min[i] - margin &&
          joints[i] <= m.joint_max[i] + margin);
  }
  if (masks) {
    const size_t pixels = size_t(m.image_size) * size_t(m.image_size);
    check(masks->b.size() == pixels && masks->c.size() == pixels);
    for (size_t i = 0; i < pixels; ++i) check(masks->b[i] <= 1 && masks->c[i] <= 1);
  }
}

// Every request parser of the API on one body, as the service runs them: on the body itself (a
// copy would add a recursive copy of nested JSON that the server does not make).
inline void parse_requests(const server::RequestBody& body) {
  check_body(body);
  try {
    const server::RegressRequest r = server::regress_request(body, model(), limits());
    check(!r.instruction.empty() && r.instruction.size() <= limits().max_instruction_bytes &&
          text::is_valid_utf8(r.instruction));
    check_frame(r.image, r.joints, r.masks);
    check(r.er.iterations >= 0 && r.er.iterations <= limits().max_er_iterations);
    check(r.er.learning_rate > 0 && r.er.learning_rate <= 1);
    check(r.er.max_gradient_norm >= 0 && r.er.max_gradient_norm <= 1000);
    check(r.er.max_decoded_tokens == model().er_defaults.max_decoded_tokens);
    check(r.er.token_loss_cap >= 0 && r.er.token_loss_cap <= 1000);
    check(r.er.starts.size() <= limits().max_er_starts);
    check(size_t(r.er.iterations) * (1 + r.er.starts.size()) <=
          size_t(limits().max_er_iterations));
    for (const std::vector<float>& start : r.er.starts) {
      check(Index(start.size()) == model().slv_dim);
      for (float x : start) check(x >= -100 && x <= 100);
    }
  } catch (const server::ApiError& e) {
    check_error(e);
  }
  for (const bool stateless : {false, true}) {
    try {
      const server::StepRequest r = server::step_request(body, model(), limits(), stateless);
      check(stateless || !body.fields.contains("state"));
      check_frame(r.image, r.joints, r.masks);
    } catch (const server::ApiError& e) {
      check_error(e);
    }
  }
  try {
    check(text::is_valid_utf8(server::state_field(body)));
  } catch (const server::ApiError& e) {
    check_error(e);
  }
}

}  // namespace slv::fuzz
