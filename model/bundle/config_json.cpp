// config.json of the model bundle. Each section's fields are listed once, in a function over a
// visitor: Writer puts every field into the JSON, Reader takes it out with its type and range
// checked, so the two directions cannot drift apart and every field carries its rule in one place.
#include <algorithm>
#include <charconv>
#include <cmath>
#include <limits>
#include <set>

#include "bundle/bundle.h"

namespace slv {
namespace {

using json = nlohmann::json;

constexpr const char* kFormat = "slv-bundle";
constexpr int64_t kVersion = 1;
// Every architecture size and layer count is at most kMaxSize (rwkv.vocab at most kMaxVocab): then
// each weight's element count, a product of at most four of them, fits in 64 bits, so no config can
// overflow a shape when the model is built from it.
constexpr int64_t kMaxSize = 1 << 16;
constexpr int64_t kMaxVocab = 1 << 24;
// Each start is one more regression per request.
constexpr Index kMaxErStarts = 64;

enum class Sign { Any, NonNegative, Positive };

// Text for an error message, cut short so a huge input cannot make a huge message, and never
// inside a UTF-8 sequence: messages stay valid UTF-8, so a server can put them into JSON.
std::string clip(std::string s) {
  if (s.size() <= 60) return s;
  size_t end = 57;
  while (end > 0 && (static_cast<unsigned char>(s[end]) & 0xC0) == 0x80) --end;
  return s.substr(0, end) + "...";
}
std::string brief(const json& value) {
  return clip(value.dump());
}

// The shortest decimal that reads back as the same float, so config.json shows 0.1 rather than
// the double 0.10000000149011612 (JSON numbers are doubles).
double shortest(float value) {
  char text[32];
  const char* end = std::to_chars(text, text + sizeof text, value).ptr;
  double d = 0;
  std::from_chars(text, end, d);
  return d;
}

class Writer {
 public:
  explicit Writer(json& out) : out_(out) {}

  void version(const char* key) { out_[key] = kVersion; }
  void constant(const char* key, const json& value) { out_[key] = value; }
  template <typename T>
  void integer(const char* key, T& value, Sign, int64_t = kMaxSize) {
    out_[key] = value;
  }
  void integers(const char* key, std::array<Index, 3>& values, Sign) { out_[key] = values; }
  void real(const char* key, float& value, Sign) { out_[key] = shortest(value); }
  void real(const char* key, double& value, Sign) { out_[key] = value; }
  void reals(const char* key, std::vector<float>& values) {
    json& array = out_[key] = json::array();
    for (float v : values) array.push_back(shortest(v));
  }
  void rows_of_reals(const char* key, std::vector<std::vector<float>>& rows) {
    json& array = out_[key] = json::array();
    for (const std::vector<float>& row : rows) {
      json& values = array.emplace_back(json::array());
      for (float v : row) values.push_back(shortest(v));
    }
  }
  void dtype(const char* key, DType& value) { out_[key] = value == DType::F16 ? "F16" : "F32"; }
  void digest(const char* key, std::string& value) { out_[key] = value; }
  void object(const char* key, json& value) { out_[key] = value; }
  template <typename Fields>
  void section(const char* key, Fields&& fields) {
    Writer inner(out_[key] = json::object());
    fields(inner);
  }

 private:
  json& out_;
};

// Reads one JSON object; `path` is its place in the document ("" or "satrrnn", ...).
class Reader {
 public:
  Reader(const json& object, std::string path) : object_(object), path_(std::move(path)) {}

  void version(const char* key) {
    int64_t version = 0;
    integer(key, version, Sign::NonNegative, std::numeric_limits<int64_t>::max());
    if (version != kVersion) {
      fail(key, std::to_string(version) + " is not supported (this build reads version " +
                    std::to_string(kVersion) + ")");
    }
  }
  void constant(const char* key, const json& expected) {
    const json& v = at(key);
    if (v != expected) fail(key, "must be " + expected.dump() + ", got " + brief(v));
  }
  template <typename T>
  void integer(const char* key, T& value, Sign sign, int64_t max = kMaxSize) {
    max = std::min<int64_t>(max, std::numeric_limits<T>::max());  // never narrow out of range
    const json& v = at(key);
    if (!is_integer(v, sign, max)) {
      fail(key, "must be a " + integer_rule(sign, max) + ", got " + brief(v));
    }
    value = static_cast<T>(v.get<int64_t>());
  }
  void integers(const char* key, std::array<Index, 3>& values, Sign sign) {
    const json& v = at(key);
    const bool ok = v.is_array() && v.size() == values.size() &&
                    std::all_of(v.begin(), v.end(),
                                [&](const json& e) { return is_integer(e, sign, kMaxSize); });
    if (!ok) {
      fail(key,
           "must be an array of 3, each a " + integer_rule(sign, kMaxSize) + ", got " + brief(v));
    }
    for (size_t i = 0; i < values.size(); ++i) values[i] = v[i].get<Index>();
  }
  template <typename T>
  void real(const char* key, T& value, Sign sign) {
    const json& v = at(key);
    if (!is_real<T>(v, sign)) fail(key, "must be " + real_kind(sign) + ", got " + brief(v));
    value = static_cast<T>(v.get<double>());
  }
  void reals(const char* key, std::vector<float>& values) {
    const json& v = at(key);
    if (!v.is_array() || !std::all_of(v.begin(), v.end(),
                                      [](const json& e) { return is_real<float>(e, Sign::Any); })) {
      fail(key, "must be an array of finite numbers, got " + brief(v));
    }
    values.clear();
    for (const json& e : v) values.push_back(static_cast<float>(e.get<double>()));
  }
  void rows_of_reals(const char* key, std::vector<std::vector<float>>& rows) {
    const json& v = at(key);
    const auto finite_row = [](const json& row) {
      return row.is_array() && std::all_of(row.begin(), row.end(), [](const json& e) {
               return is_real<float>(e, Sign::Any);
             });
    };
    if (!v.is_array() || !std::all_of(v.begin(), v.end(), finite_row)) {
      fail(key, "must be an array of arrays of finite numbers, got " + brief(v));
    }
    rows.clear();
    for (const json& row : v) {
      std::vector<float>& out = rows.emplace_back();
      for (const json& e : row) out.push_back(static_cast<float>(e.get<double>()));
    }
  }
  void dtype(const char* key, DType& value) {
    const json& v = at(key);
    if (v == "F32" || v == "F16") {
      value = v == "F16" ? DType::F16 : DType::F32;
    } else {
      fail(key, "must be \"F32\" or \"F16\", got " + brief(v));
    }
  }
  void digest(const char* key, std::string& value) {
    const json& v = at(key);
    const auto hex = [](char c) { return (c >= '0' && c <= '9') || (c >= 'a' && c <= 'f'); };
    const std::string* s = v.get_ptr<const std::string*>();
    if (!s || s->size() != 64 || !std::all_of(s->begin(), s->end(), hex)) {
      fail(key, "must be 64 lowercase hex digits, got " + brief(v));
    }
    value = *s;
  }
  void object(const char* key, json& value) {
    const json& v = at(key);
    if (!v.is_object()) fail(key, "must be an object, got " + brief(v));
    value = v;
  }
  template <typename Fields>
  void section(const char* key, Fields&& fields) {
    const json& v = at(key);
    if (!v.is_object()) fail(key, "must be an object, got " + brief(v));
    Reader inner(v, name(key));
    fields(inner);
    inner.reject_unread();
  }

  // A misspelt field would otherwise be ignored silently and its default used.
  void reject_unread() const {
    for (const auto& item : object_.items()) {
      if (!read_.count(item.key())) fail(item.key(), "is not a field of version 1");
    }
  }

 private:
  // JSON keeps integer literals, and only those, as integers; 3.5 and 1e300 are floats.
  static bool is_integer(const json& v, Sign sign, int64_t max) {
    const int64_t min = sign == Sign::Positive ? 1 : 0;
    if (v.is_number_unsigned()) {
      return v.get<uint64_t>() <= uint64_t(max) && v.get<int64_t>() >= min;
    }
    return v.is_number_integer() && v.get<int64_t>() >= min && v.get<int64_t>() <= max;
  }
  template <typename T>
  static bool is_real(const json& v, Sign sign) {
    if (!v.is_number()) return false;
    const double d = v.get<double>();
    if (!(std::abs(d) <= std::numeric_limits<T>::max())) return false;  // also rejects NaN
    const T t = static_cast<T>(d);  // checked after narrowing: 1e-50 is 0 as a float
    return sign == Sign::Any || (sign == Sign::NonNegative ? t >= 0 : t > 0);
  }
  static std::string integer_rule(Sign sign, int64_t max) {
    return std::string(sign == Sign::Positive ? "positive" : "non-negative") +
           " integer no larger than " + std::to_string(max);
  }
  static std::string real_kind(Sign sign) {
    return sign == Sign::Positive      ? "a positive finite number"
           : sign == Sign::NonNegative ? "a non-negative finite number"
                                       : "a finite number";
  }

  const json& at(const char* key) {
    read_.insert(key);
    const auto it = object_.find(key);
    if (it == object_.end()) fail(key, "is missing");
    return *it;
  }
  std::string name(const std::string& key) const { return path_.empty() ? key : path_ + "." + key; }
  [[noreturn]] void fail(const std::string& key, const std::string& problem) const {
    throw BundleError("config.json: " + clip(name(key)) + " " + problem);
  }

  const json& object_;
  std::string path_;
  std::set<std::string> read_;
};

template <typename V>
void satrrnn_fields(V& v, SatrrnnConfig& c) {
  v.integer("image_size", c.image_size, Sign::Positive);
  v.integer("joints", c.joints, Sign::Positive);
  v.integer("kernel", c.kernel, Sign::Positive);
  v.integers("image_channels", c.image_channels, Sign::Positive);
  v.integers("point_channels", c.point_channels, Sign::Positive);
  v.real("leaky_slope", c.leaky_slope, Sign::NonNegative);
  v.real("temperature", c.temperature, Sign::Positive);
  v.real("heatmap_size", c.heatmap_size, Sign::Positive);
  v.integer("token_width", c.token_width, Sign::Positive);
  v.integer("transformer_layers", c.transformer_layers, Sign::Positive);
  v.integer("transformer_heads", c.transformer_heads, Sign::Positive);
  v.integer("feed_forward", c.feed_forward, Sign::Positive);
  v.integer("lstm_hidden", c.lstm_hidden, Sign::Positive);
  v.integer("lstm_layers", c.lstm_layers, Sign::Positive);
  v.integer("context_width", c.context_width, Sign::Positive);
}

template <typename V>
void rwkv_fields(V& v, RwkvConfig& c) {
  v.integer("n_layer", c.n_layer, Sign::Positive);
  v.integer("n_embd", c.n_embd, Sign::Positive);
  v.integer("vocab", c.vocab, Sign::Positive, kMaxVocab);
  v.integer("ffn", c.ffn, Sign::NonNegative);  // 0: 4 * n_embd
}

template <typename V>
void slv_fields(V& v, SharedLatentConfig& c) {
  v.integer("dim", c.dim, Sign::Positive);
  v.integer("motion_width", c.motion_width, Sign::Positive);
  v.integer("motion_layers", c.motion_layers, Sign::Positive);
  v.integer("language_layers", c.language_layers, Sign::Positive);
}

template <typename V>
void loss_weight_fields(V& v, LossWeights& w) {
  v.real("joint", w.joint, Sign::NonNegative);
  v.real("sensory", w.sensory, Sign::NonNegative);
  v.real("language", w.language, Sign::NonNegative);
}

template <typename V>
void normalisation_fields(V& v, Normalisation& n) {
  v.reals("joint_min", n.joint_min);
  v.reals("joint_max", n.joint_max);
  v.real("low", n.low, Sign::Any);
  v.real("high", n.high, Sign::Any);
}

template <typename V>
void er_fields(V& v, ErOptions& er) {
  v.integer("iterations", er.iterations, Sign::NonNegative);
  v.real("learning_rate", er.learning_rate, Sign::Positive);
  v.real("max_gradient_norm", er.max_gradient_norm, Sign::NonNegative);
  v.integer("max_decoded_tokens", er.max_decoded_tokens, Sign::NonNegative);
  v.real("token_loss_cap", er.token_loss_cap, Sign::NonNegative);
  v.rows_of_reals("starts", er.starts);
}

template <typename V>
void document_fields(V& v, BundleConfig& c) {
  JointConfig& model = c.info.config;
  v.constant("format", kFormat);
  v.version("version");
  v.section("satrrnn", [&](V& s) { satrrnn_fields(s, model.satrrnn); });
  v.section("rwkv", [&](V& s) { rwkv_fields(s, model.rwkv); });
  v.section("slv", [&](V& s) { slv_fields(s, model.slv); });
  v.section("loss_weights", [&](V& s) { loss_weight_fields(s, model.weights); });
  v.section("normalisation", [&](V& s) { normalisation_fields(s, c.info.normalisation); });
  v.section("er", [&](V& s) { er_fields(s, c.info.er); });
  v.object("mask_predictor", c.info.mask_predictor);
  v.section("tokenizer", [&](V& s) {
    s.constant("file", kTokenizerFile);
    s.constant("end_of_text", kEndOfText);  // the model's framing of sentences assumes this id
  });
  v.section("weights", [&](V& s) {
    s.constant("file", kWeightsFile);
    s.dtype("dtype", c.weights.dtype);
    s.digest("sha256", c.weights.sha256);
  });
}

// The rules between fields, which would otherwise fail only when the model first runs.
void check_consistency(const BundleConfig& c) {
  const auto require = [](bool ok, const std::string& problem) {
    if (!ok) throw BundleError("config.json: " + problem);
  };
  const SatrrnnConfig& s = c.info.config.satrrnn;
  const Normalisation& n = c.info.normalisation;
  require(s.feature_size() >= 1, "satrrnn.image_size " + std::to_string(s.image_size) +
                                     " is too small for three convolutions of satrrnn.kernel " +
                                     std::to_string(s.kernel));
  require(s.token_width % s.transformer_heads == 0,
          "satrrnn.transformer_heads (" + std::to_string(s.transformer_heads) +
              ") must divide satrrnn.token_width (" + std::to_string(s.token_width) + ")");
  require(s.context_width == c.info.config.slv.motion_width,
          "satrrnn.context_width (" + std::to_string(s.context_width) +
              ") must equal slv.motion_width (" + std::to_string(c.info.config.slv.motion_width) +
              "), the width of the SLV's input to the LSTM");
  const auto one_per_joint = [&](const char* key, const std::vector<float>& bounds) {
    require(Index(bounds.size()) == s.joints,
            std::string("normalisation.") + key + " has " + std::to_string(bounds.size()) +
                " values, satrrnn.joints is " + std::to_string(s.joints));
  };
  one_per_joint("joint_min", n.joint_min);
  one_per_joint("joint_max", n.joint_max);
  for (size_t j = 0; j < n.joint_min.size(); ++j) {
    require(n.joint_min[j] < n.joint_max[j], "normalisation.joint_min[" + std::to_string(j) +
                                                 "] must be below joint_max[" + std::to_string(j) +
                                                 "]");
  }
  require(n.low < n.high, "normalisation.low must be below normalisation.high");
  const std::vector<std::vector<float>>& starts = c.info.er.starts;
  require(Index(starts.size()) <= kMaxErStarts, "er.starts has " + std::to_string(starts.size()) +
                                                    " SLVs, at most " +
                                                    std::to_string(kMaxErStarts) + " are allowed");
  for (size_t i = 0; i < starts.size(); ++i) {
    require(Index(starts[i].size()) == c.info.config.slv.dim,
            "er.starts[" + std::to_string(i) + "] has " + std::to_string(starts[i].size()) +
                " values, slv.dim is " + std::to_string(c.info.config.slv.dim));
  }
}

}  // namespace

json config_to_json(const BundleInfo& info, const WeightsEntry& weights) {
  BundleConfig copy{info, weights};  // the visitor takes its fields by reference
  json doc = json::object();
  Writer writer(doc);
  document_fields(writer, copy);
  return doc;
}

BundleConfig config_from_json(const std::string& text) {
  json doc;
  try {
    doc = json::parse(text);
  } catch (const json::exception& e) {  // parse_error, and out_of_range for numbers like 1e999
    // The message quotes the bytes last read, which need not be UTF-8.
    std::string what = e.what();
    std::replace_if(
        what.begin(), what.end(), [](char c) { return c & 0x80; }, '?');
    throw BundleError("config.json: not valid JSON: " + what);
  }
  if (!doc.is_object()) throw BundleError("config.json: must be a JSON object, got " + brief(doc));
  BundleConfig config;
  Reader reader(doc, "");
  document_fields(reader, config);
  reader.reject_unread();
  check_consistency(config);
  return config;
}

}  // namespace slv
