#include "server/requests.h"

#include <algorithm>
#include <cmath>
#include <set>

#include "io/base64.h"
#include "text/unicode.h"

namespace slv::server {
namespace {

using json = nlohmann::json;

constexpr const char* kImageFields[] = {"image", "mask_b", "mask_c"};

[[noreturn]] void bad(const std::string& code, const std::string& message) {
  throw ApiError(400, code, message);
}

bool is_image_field(const std::string& name) {
  return std::find(std::begin(kImageFields), std::end(kImageFields), name) !=
         std::end(kImageFields);
}

// JSON text of a client's value, with bytes that are not UTF-8 as U+FFFD.
std::string json_text(const json& v) {
  return v.dump(-1, ' ', false, json::error_handler_t::replace);
}

// The same for a message, cut short.
std::string brief(const json& v) {
  std::string s = json_text(v);
  return s.size() > 40 ? s.substr(0, 37) + "..." : s;
}

// A client's field name for a message, whole, in JSON quotes: a multipart name may hold a NUL
// (which would cut the message short) or bytes that are not UTF-8 (which the error body cannot
// carry).
std::string quoted(const std::string& name) {
  return json_text(json(name));
}

// Deeper values are refused while parsing: copying or printing a value recurses once per level,
// and a body of a few hundred kB nested 100k deep would overflow the stack.
constexpr int kMaxJsonDepth = 32;

json parse_json_text(const std::string& text, const std::string& what) {
  const json::parser_callback_t limit_depth = [&](int depth, json::parse_event_t, json&) {
    if (depth > kMaxJsonDepth)
      bad("invalid_json", what + " nests deeper than " + std::to_string(kMaxJsonDepth) + " levels");
    return true;
  };
  try {
    return json::parse(text, limit_depth);
  } catch (const json::parse_error& e) {
    // Not e.what(): it quotes the input, which need not be valid UTF-8.
    bad("invalid_json", what + " is not valid JSON (at byte " + std::to_string(e.byte) + ")");
  } catch (const json::exception&) {  // a number too large for a double
    bad("invalid_json", what + " is not valid JSON (a number out of range)");
  }
}

Image decode(const RequestBody& body, const std::string& field, const Limits& limits) {
  const std::string& bytes = body.files.at(field);
  try {
    return decode_image(reinterpret_cast<const uint8_t*>(bytes.data()), bytes.size(),
                        limits.max_image_pixels);
  } catch (const ImageError& e) {
    const bool too_large = std::string(e.what()).find("exceeds the limit") != std::string::npos;
    throw ApiError(too_large ? 413 : 400, too_large ? "image_too_large" : "invalid_image",
                   field + ": " + e.what());
  }
}

void allow_only(const RequestBody& body, std::set<std::string> allowed) {
  for (const auto& [key, value] : body.fields.items()) {
    (void)value;
    if (!allowed.count(key)) bad("unknown_field", "unknown field " + quoted(key));
  }
  for (const auto& [key, value] : body.files) {
    (void)value;
    if (!allowed.count(key)) bad("unknown_field", "unknown field " + quoted(key));
  }
}

std::vector<double> joints_field(const RequestBody& body, const ModelShape& m) {
  if (!body.fields.contains("joints")) bad("missing_field", "joints is missing");
  const json& j = body.fields["joints"];
  if (!j.is_array() || j.size() != m.joint_min.size())
    bad("invalid_field", "joints must be an array of " + std::to_string(m.joint_min.size()) +
                             " numbers, got " + brief(j));
  std::vector<double> out;
  for (size_t i = 0; i < j.size(); ++i) {
    const std::string at = "joints[" + std::to_string(i) + "]";
    if (!j[i].is_number()) bad("invalid_field", at + " must be a number, got " + brief(j[i]));
    const double v = j[i].get<double>();
    // The model's range is what it was trained on (the demonstrations' motion plus 20 %), not the
    // robot's limits, and a closed loop can leave it; the model extrapolates. So one range's width
    // is allowed on either side: the check stops values that cannot be this robot's joints (other
    // units, another order), not a pose a little outside the training.
    const double margin = m.joint_max[i] - m.joint_min[i];
    const double lo = m.joint_min[i] - margin, hi = m.joint_max[i] + margin;
    if (!std::isfinite(v) || v < lo || v > hi)
      bad("invalid_field", at + " = " + brief(j[i]) + " is outside the joint's range [" +
                               std::to_string(lo) + ", " + std::to_string(hi) + "]");
    out.push_back(v);
  }
  return out;
}

std::optional<ClientMasks> masks_field(const RequestBody& body, const ModelShape& m,
                                       const Limits& limits) {
  const bool b = body.files.count("mask_b") > 0, c = body.files.count("mask_c") > 0;
  if (!b && !c) return std::nullopt;
  if (b != c) bad("invalid_field", "mask_b and mask_c come together");
  ClientMasks masks;
  for (const auto& [field, into] : {std::pair{"mask_b", &masks.b}, {"mask_c", &masks.c}}) {
    const Image image = resize_image(decode(body, field, limits), m.image_size, m.image_size);
    into->resize(size_t(m.image_size) * m.image_size);
    for (size_t i = 0; i < into->size(); ++i)
      (*into)[i] = std::max({image.rgb[3 * i], image.rgb[3 * i + 1], image.rgb[3 * i + 2]}) >= 128;
  }
  return masks;
}

double number_in(const json& v, const std::string& at, double lo, double hi, bool lo_open) {
  if (!v.is_number()) bad("invalid_field", at + " must be a number, got " + brief(v));
  const double x = v.get<double>();
  if (!std::isfinite(x) || x > hi || (lo_open ? x <= lo : x < lo))
    bad("invalid_field", at + " must lie in " + (lo_open ? "(" : "[") + std::to_string(lo) + ", " +
                             std::to_string(hi) + "], got " + brief(v));
  return x;
}

// er.starts: the SLVs the regression starts from besides zero; [] is the paper's regression.
std::vector<std::vector<float>> starts_field(const json& v, const ModelShape& m,
                                             const Limits& limits) {
  const std::string rule = "er.starts must be an array of at most " +
                           std::to_string(limits.max_er_starts) + " arrays of " +
                           std::to_string(m.slv_dim) + " numbers in [-100, 100]";
  if (!v.is_array() || v.size() > limits.max_er_starts) bad("invalid_field", rule);
  std::vector<std::vector<float>> starts;
  for (const json& row : v) {
    if (!row.is_array() || row.size() != size_t(m.slv_dim)) bad("invalid_field", rule);
    std::vector<float>& start = starts.emplace_back();
    for (const json& x : row) start.push_back(float(number_in(x, "er.starts", -100, 100, false)));
  }
  return starts;
}

ErOptions er_field(const RequestBody& body, const ModelShape& m, const Limits& limits) {
  ErOptions er = m.er_defaults;
  if (!body.fields.contains("er")) return er;
  const json& o = body.fields["er"];
  if (!o.is_object()) bad("invalid_field", "er must be an object, got " + brief(o));
  for (const auto& [key, v] : o.items()) {
    if (key == "iterations") {
      if (!v.is_number_integer() || v.get<int64_t>() < 0 ||
          v.get<int64_t>() > limits.max_er_iterations)
        bad("invalid_field", "er.iterations must be an integer from 0 to " +
                                 std::to_string(limits.max_er_iterations) + ", got " + brief(v));
      er.iterations = int(v.get<int64_t>());
    } else if (key == "learning_rate") {
      er.learning_rate = number_in(v, "er.learning_rate", 0, 1, true);
    } else if (key == "max_gradient_norm") {
      er.max_gradient_norm = number_in(v, "er.max_gradient_norm", 0, 1000, false);
    } else if (key == "token_loss_cap") {
      er.token_loss_cap = number_in(v, "er.token_loss_cap", 0, 1000, false);
    } else if (key == "starts") {
      er.starts = starts_field(v, m, limits);
    } else {
      bad("unknown_field", "unknown field \"er." + key + "\"");
    }
  }
  // The regression runs from zero and from each start: its cost is the iterations of all runs.
  const size_t runs = 1 + er.starts.size();
  if (er.iterations > 0 && size_t(er.iterations) * runs > size_t(limits.max_er_iterations))
    bad("invalid_field", "er.iterations (" + std::to_string(er.iterations) + ") times the " +
                             std::to_string(runs) + " runs (from zero and each start) must be " +
                             "at most " + std::to_string(limits.max_er_iterations));
  return er;
}

}  // namespace

RequestBody body_from_json(const std::string& text, const Limits& limits) {
  RequestBody body;
  json doc = parse_json_text(text, "the body");
  if (!doc.is_object()) bad("invalid_json", "the body must be a JSON object");
  for (auto& [key, value] : doc.items()) {
    if (!is_image_field(key)) {
      body.fields[key] = value;
      continue;
    }
    if (!value.is_string()) bad("invalid_field", key + " must be a base64 string");
    try {
      const std::vector<uint8_t> bytes =
          base64_decode(value.get<std::string>(), limits.max_body_bytes);
      body.files[key] = std::string(bytes.begin(), bytes.end());
    } catch (const Base64Error& e) {
      bad("invalid_base64", key + ": " + e.what());
    }
  }
  return body;
}

RequestBody body_from_multipart(const std::vector<FormPart>& parts, const Limits&) {
  RequestBody body;
  for (const FormPart& p : parts) {
    if (body.fields.contains(p.name) || body.files.count(p.name))
      bad("invalid_field", "the field " + quoted(p.name) + " comes twice");
    if (is_image_field(p.name)) {
      body.files[p.name] = p.content;
    } else if (p.name == "joints" || p.name == "er") {
      body.fields[p.name] = parse_json_text(p.content, p.name);
    } else {
      if (!text::is_valid_utf8(p.content))
        bad("invalid_field", quoted(p.name) + " is not valid UTF-8");
      body.fields[p.name] = p.content;
    }
  }
  return body;
}

ModelShape model_shape(const Engine& engine) {
  const BundleInfo& info = engine.info();
  return {engine.image_size(), info.normalisation.joint_min, info.normalisation.joint_max, info.er,
          info.config.slv.dim};
}

RegressRequest regress_request(const RequestBody& body, const ModelShape& m, const Limits& limits) {
  allow_only(body, {"instruction", "image", "joints", "mask_b", "mask_c", "er"});
  RegressRequest r;
  if (!body.fields.contains("instruction")) bad("missing_field", "instruction is missing");
  const json& text = body.fields["instruction"];
  if (!text.is_string()) bad("invalid_field", "instruction must be a string, got " + brief(text));
  r.instruction = text.get<std::string>();
  if (r.instruction.empty() || r.instruction.size() > limits.max_instruction_bytes)
    bad("invalid_field",
        "instruction must have 1 to " + std::to_string(limits.max_instruction_bytes) + " bytes");
  if (!body.files.count("image")) bad("missing_field", "image is missing");
  r.image = decode(body, "image", limits);
  r.joints = joints_field(body, m);
  r.masks = masks_field(body, m, limits);
  r.er = er_field(body, m, limits);
  return r;
}

StepRequest step_request(const RequestBody& body, const ModelShape& m, const Limits& limits,
                         bool stateless) {
  if (stateless)
    allow_only(body, {"state", "image", "joints", "mask_b", "mask_c"});
  else
    allow_only(body, {"image", "joints", "mask_b", "mask_c"});
  StepRequest r;
  if (!body.files.count("image")) bad("missing_field", "image is missing");
  r.image = decode(body, "image", limits);
  r.joints = joints_field(body, m);
  r.masks = masks_field(body, m, limits);
  return r;
}

std::string state_field(const RequestBody& body) {
  if (!body.fields.contains("state")) bad("missing_field", "state is missing");
  const json& s = body.fields["state"];
  if (!s.is_string()) bad("invalid_field", "state must be a string");
  return s.get<std::string>();
}

}  // namespace slv::server
