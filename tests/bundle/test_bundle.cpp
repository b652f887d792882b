// The model bundle: exact round trips in F32 and F16, and one test per way a bundle can be broken,
// each checking that the error names the file and the problem.
#include <gmock/gmock.h>
#include <gtest/gtest.h>
#include <unistd.h>

#include <cstring>
#include <filesystem>
#include <fstream>
#include <functional>
#include <iterator>

#include "bundle/bundle.h"
#include "io/sha256.h"

namespace slv {
namespace {

namespace fs = std::filesystem;
using json = nlohmann::json;
using ::testing::HasSubstr;

// Every field differs from its default, so a field lost on the way out or in shows.
BundleInfo small_info() {
  BundleInfo info;
  SatrrnnConfig& s = info.config.satrrnn;
  s.image_size = 16;
  s.joints = 4;
  s.kernel = 2;
  s.image_channels = {5, 6, 7};
  s.point_channels = {3, 4, 2};
  s.leaky_slope = 0.25f;
  s.temperature = 2e-4f;
  s.heatmap_size = 0.05f;
  s.token_width = 12;
  s.transformer_layers = 1;
  s.transformer_heads = 3;
  s.feed_forward = 24;
  s.lstm_hidden = 10;
  s.lstm_layers = 2;
  s.context_width = 9;
  info.config.rwkv = RwkvConfig{2, 16, 288, 40};
  info.config.slv = SharedLatentConfig{3, 9, 1, 3};
  info.config.weights = LossWeights{0.5f, 0.25f, 0.125f};
  info.normalisation =
      Normalisation{{-2.9f, -1.8f, -2.9f, 0.0f}, {2.9f, 1.8f, 2.9f, 0.08f}, 0.05f, 0.95f};
  info.er.iterations = 7;
  info.er.learning_rate = 0.02;
  info.er.max_gradient_norm = 0.5;
  info.er.max_decoded_tokens = 12;
  info.er.token_loss_cap = 6;
  info.er.starts = {{0.125f, -0.5f, 3.0f}, {0.0f, 1e-7f, -2.0f}};
  info.mask_predictor = {{"threshold", 0.5}, {"colours", {"red", "green"}}};
  info.card =
      "# Model card\n\nTrained on nothing at all \xe2\x80\x94 a test.\r\n  no final newline";
  return info;
}

std::vector<std::string> sentences() {
  std::vector<std::string> corpus;
  for (const char* verb : {"Lift", "Roll", "Push", "Stack"}) {
    for (const char* colour : {"red", "green", "blue"}) {
      corpus.push_back(std::string(verb) + " the " + colour + " cube");
    }
  }
  return corpus;
}

Tokenizer small_tokenizer() {
  return Tokenizer::train(sentences(), 270, {"<|endoftext|>"});
}

void expect_same(const JointConfig& a, const JointConfig& b) {
  EXPECT_EQ(a.satrrnn.image_size, b.satrrnn.image_size);
  EXPECT_EQ(a.satrrnn.joints, b.satrrnn.joints);
  EXPECT_EQ(a.satrrnn.kernel, b.satrrnn.kernel);
  EXPECT_EQ(a.satrrnn.image_channels, b.satrrnn.image_channels);
  EXPECT_EQ(a.satrrnn.point_channels, b.satrrnn.point_channels);
  EXPECT_EQ(a.satrrnn.leaky_slope, b.satrrnn.leaky_slope);
  EXPECT_EQ(a.satrrnn.temperature, b.satrrnn.temperature);
  EXPECT_EQ(a.satrrnn.heatmap_size, b.satrrnn.heatmap_size);
  EXPECT_EQ(a.satrrnn.token_width, b.satrrnn.token_width);
  EXPECT_EQ(a.satrrnn.transformer_layers, b.satrrnn.transformer_layers);
  EXPECT_EQ(a.satrrnn.transformer_heads, b.satrrnn.transformer_heads);
  EXPECT_EQ(a.satrrnn.feed_forward, b.satrrnn.feed_forward);
  EXPECT_EQ(a.satrrnn.lstm_hidden, b.satrrnn.lstm_hidden);
  EXPECT_EQ(a.satrrnn.lstm_layers, b.satrrnn.lstm_layers);
  EXPECT_EQ(a.satrrnn.context_width, b.satrrnn.context_width);
  EXPECT_EQ(a.rwkv.n_layer, b.rwkv.n_layer);
  EXPECT_EQ(a.rwkv.n_embd, b.rwkv.n_embd);
  EXPECT_EQ(a.rwkv.vocab, b.rwkv.vocab);
  EXPECT_EQ(a.rwkv.ffn, b.rwkv.ffn);
  EXPECT_EQ(a.slv.dim, b.slv.dim);
  EXPECT_EQ(a.slv.motion_width, b.slv.motion_width);
  EXPECT_EQ(a.slv.motion_layers, b.slv.motion_layers);
  EXPECT_EQ(a.slv.language_layers, b.slv.language_layers);
  EXPECT_EQ(a.weights.joint, b.weights.joint);
  EXPECT_EQ(a.weights.sensory, b.weights.sensory);
  EXPECT_EQ(a.weights.language, b.weights.language);
}

void expect_same(const BundleInfo& a, const BundleInfo& b) {
  expect_same(a.config, b.config);
  EXPECT_EQ(a.normalisation.joint_min, b.normalisation.joint_min);
  EXPECT_EQ(a.normalisation.joint_max, b.normalisation.joint_max);
  EXPECT_EQ(a.normalisation.low, b.normalisation.low);
  EXPECT_EQ(a.normalisation.high, b.normalisation.high);
  EXPECT_EQ(a.er.iterations, b.er.iterations);
  EXPECT_EQ(a.er.learning_rate, b.er.learning_rate);
  EXPECT_EQ(a.er.max_gradient_norm, b.er.max_gradient_norm);
  EXPECT_EQ(a.er.max_decoded_tokens, b.er.max_decoded_tokens);
  EXPECT_EQ(a.er.token_loss_cap, b.er.token_loss_cap);
  EXPECT_EQ(a.er.starts, b.er.starts);
  EXPECT_EQ(a.mask_predictor, b.mask_predictor);
  EXPECT_EQ(a.card, b.card);
}

std::string read(const fs::path& path) {
  std::ifstream in(path, std::ios::binary);
  return std::string(std::istreambuf_iterator<char>(in), std::istreambuf_iterator<char>());
}

void write(const fs::path& path, const std::string& bytes) {
  std::ofstream(path, std::ios::binary) << bytes;
}

// The message of the BundleError that `f` throws, or "" when it throws none.
std::string error_of(const std::function<void()>& f) {
  try {
    f();
  } catch (const BundleError& e) {
    return e.what();
  }
  return "";
}

class Bundle : public ::testing::Test {
 protected:
  Bundle()
      : dir_(fs::temp_directory_path() /
             ("slv_bundle_" + std::to_string(::getpid()) + "_" +
              ::testing::UnitTest::GetInstance()->current_test_info()->name())),
        info_(small_info()),
        tokenizer_(small_tokenizer()) {
    Rng rng(7);
    model_ = std::make_unique<JointModel>(info_.config, rng);
    // Random values everywhere (the model starts with zero biases and unit gains), with a few tiny
    // ones for F16's subnormal range.
    for (Parameter* p : model_->parameters().all()) {
      p->value() = uniform(p->value().shape, -2.0f, 2.0f, rng);
      p->value().data(0) *= 1e-6f;
    }
  }
  ~Bundle() override { fs::remove_all(dir_); }

  void save(DType dtype = DType::F32) {
    save_bundle(dir_.string(), *model_, tokenizer_, info_, dtype);
  }
  std::string load_error() {
    return error_of([&] { load_bundle(dir_.string()); });
  }

  // Rewrites model.safetensors (as F32, or `dtype`) after `edit`, with config.json's checksum
  // updated so that the check under test, not the checksum, fires.
  void rewrite_weights(const std::function<void(std::map<std::string, Tensor>&)>& edit,
                       DType dtype = DType::F32) {
    std::map<std::string, Tensor> tensors =
        load_safetensors((dir_ / kWeightsFile).string()).tensors;
    edit(tensors);
    save_safetensors((dir_ / kWeightsFile).string(), tensors, {}, dtype);
    set_checksum();
  }
  void set_checksum() {
    const std::string bytes = read(dir_ / kWeightsFile);
    json config = json::parse(read(dir_ / kConfigFile));
    config["weights"]["sha256"] =
        sha256_hex(reinterpret_cast<const uint8_t*>(bytes.data()), bytes.size());
    write(dir_ / kConfigFile, config.dump());
  }

  fs::path dir_;
  BundleInfo info_;
  Tokenizer tokenizer_;
  std::unique_ptr<JointModel> model_;
};

TEST_F(Bundle, F32RoundTripIsExact) {
  save();
  const LoadedBundle loaded = load_bundle(dir_.string());
  expect_same(loaded.info, info_);
  EXPECT_EQ(loaded.tokenizer.to_json(), tokenizer_.to_json());
  const auto saved = model_->parameters().values(), back = loaded.model->parameters().values();
  ASSERT_EQ(back.size(), saved.size());
  for (const auto& [name, tensor] : saved) {
    const Tensor& t = back.at(name);
    ASSERT_EQ(t.shape, tensor.shape) << name;
    EXPECT_EQ(std::memcmp(t.ptr(), tensor.ptr(), sizeof(float) * t.numel()), 0) << name;
  }
  const json config = json::parse(read(dir_ / kConfigFile));
  EXPECT_EQ(config["format"], "slv-bundle");
  EXPECT_EQ(config["version"], 1);
  EXPECT_EQ(config["weights"]["dtype"], "F32");
  EXPECT_EQ(load_safetensors((dir_ / kWeightsFile).string()).metadata.at("format"), "slv");
}

TEST_F(Bundle, F16RoundTripKeepsHalfPrecision) {
  save(DType::F16);
  const LoadedBundle loaded = load_bundle(dir_.string());
  expect_same(loaded.info, info_);
  EXPECT_EQ(json::parse(read(dir_ / kConfigFile))["weights"]["dtype"], "F16");
  int rounded = 0;
  for (const auto& [name, tensor] : model_->parameters().values()) {
    const Tensor& t = loaded.model->parameters().at(name).value();
    ASSERT_EQ(t.shape, tensor.shape) << name;
    for (Index i = 0; i < t.numel(); ++i) {
      const float a = tensor.data(i), b = t.data(i);
      // Half of F16's unit in the last place: 2^-11 relative, 2^-25 absolute among subnormals.
      ASSERT_LE(std::abs(a - b), std::max(std::abs(a) * 0x1p-11f, 0x1p-25f))
          << name << "[" << i << "]";
      rounded += a != b;
    }
  }
  EXPECT_GT(rounded, 0);  // the file really holds halves
}

TEST_F(Bundle, ChecksumMismatchIsNamed) {
  save();
  std::string bytes = read(dir_ / kWeightsFile);
  bytes.back() ^= 0x01;
  write(dir_ / kWeightsFile, bytes);
  EXPECT_THAT(load_error(), HasSubstr("model.safetensors: sha256 is "));
  EXPECT_THAT(load_error(), HasSubstr(", config.json says "));
}

TEST_F(Bundle, MalformedSafetensorsIsNamed) {
  save();
  write(dir_ / kWeightsFile, "not a safetensors file");
  set_checksum();
  EXPECT_THAT(load_error(), HasSubstr("model.safetensors: "));
}

TEST_F(Bundle, MissingTensor) {
  save();
  rewrite_weights([](auto& t) { ASSERT_EQ(t.erase("satrrnn.joint_head.weight"), 1u); });
  EXPECT_THAT(load_error(),
              HasSubstr("model.safetensors: missing tensor 'satrrnn.joint_head.weight'"));
}

TEST_F(Bundle, RenamedTensor) {
  save();
  rewrite_weights([](auto& t) {
    t["rwkv.emb.weights"] = t.at("rwkv.emb.weight");
    t.erase("rwkv.emb.weight");
  });
  EXPECT_THAT(load_error(), HasSubstr("model.safetensors: unexpected tensor 'rwkv.emb.weights'"));
}

TEST_F(Bundle, ReshapedTensor) {
  save();
  rewrite_weights([](auto& t) {
    Tensor& emb = t.at("rwkv.emb.weight");
    emb.shape = {emb.shape[1], emb.shape[0]};
  });
  EXPECT_THAT(load_error(),
              HasSubstr("model.safetensors: tensor 'rwkv.emb.weight' has shape [16, 288], "
                        "the model needs [288, 16]"));
}

TEST_F(Bundle, DTypeDifferentFromConfig) {
  save(DType::F32);
  rewrite_weights([](auto&) {}, DType::F16);
  EXPECT_THAT(load_error(), HasSubstr("model.safetensors: tensor '"));
  EXPECT_THAT(load_error(), HasSubstr("' is F16, config.json says F32"));
}

TEST_F(Bundle, MissingFilesAreNamed) {
  EXPECT_THAT(load_error(), HasSubstr("no such bundle folder"));
  for (const char* file : {kConfigFile, kWeightsFile, kTokenizerFile, kCardFile}) {
    save();
    fs::remove(dir_ / file);
    EXPECT_THAT(load_error(), HasSubstr(std::string(file) + ": missing from " + dir_.string()));
  }
}

TEST_F(Bundle, TokenizerLargerThanTheVocabulary) {
  save();
  const Tokenizer large = Tokenizer::train(sentences(), 400, {"<|endoftext|>", "<|padding|>"});
  ASSERT_GT(large.vocab_size(), info_.config.rwkv.vocab);
  large.save((dir_ / kTokenizerFile).string());
  const std::string tokens = std::to_string(large.vocab_size()) + " tokens";
  EXPECT_THAT(load_error(), HasSubstr("tokenizer.json: has " + tokens +
                                      ", more than the model's vocabulary (rwkv.vocab 288"));
  EXPECT_THAT(error_of([&] { save_bundle(dir_.string(), *model_, large, info_, DType::F32); }),
              HasSubstr("save_bundle: tokenizer.json: has " + tokens));
}

TEST_F(Bundle, MalformedTokenizerIsNamed) {
  save();
  write(dir_ / kTokenizerFile, "{}");
  EXPECT_THAT(load_error(), HasSubstr("tokenizer.json: "));
}

TEST_F(Bundle, SaveRefusesWhatLoadWouldReject) {
  BundleInfo other = info_;
  other.config.satrrnn.lstm_hidden = 11;
  EXPECT_THAT(error_of([&] { save_bundle(dir_.string(), *model_, tokenizer_, other, DType::F32); }),
              HasSubstr("save_bundle: info.config is not the model's config"));
  BundleInfo unbounded = info_;
  unbounded.normalisation = Normalisation{};
  EXPECT_THAT(
      error_of([&] { save_bundle(dir_.string(), *model_, tokenizer_, unbounded, DType::F32); }),
      HasSubstr(
          "save_bundle: config.json: normalisation.joint_min has 0 values, satrrnn.joints is 4"));
  EXPECT_FALSE(fs::exists(dir_));  // nothing written
}

TEST_F(Bundle, LoadChecksConfigJson) {
  save();
  write(dir_ / kConfigFile, "{\"format\": \"slv-bundle\", ");
  EXPECT_THAT(load_error(), HasSubstr("config.json: not valid JSON"));
}

// config.json alone: each case breaks one thing in a valid document.
struct Malformed {
  const char* name;
  std::function<void(json&)> edit;
  const char* message;
};

void PrintTo(const Malformed& m, std::ostream* os) {
  *os << m.name;
}

class MalformedConfig : public ::testing::TestWithParam<Malformed> {};

json valid_config() {
  return config_to_json(small_info(), WeightsEntry{DType::F32, std::string(64, 'a')});
}

TEST(ConfigJson, ValidDocumentReadsBack) {
  const BundleConfig c = config_from_json(valid_config().dump());
  BundleInfo expected = small_info();
  expected.card.clear();  // the card is not part of config.json
  expect_same(c.info, expected);
  EXPECT_EQ(c.weights.dtype, DType::F32);
  EXPECT_EQ(c.weights.sha256, std::string(64, 'a'));
  // Floats are written as their shortest decimal.
  EXPECT_THAT(valid_config().dump(), HasSubstr("\"temperature\":0.0002,"));
}

TEST_P(MalformedConfig, IsRejectedWithItsPath) {
  json doc = valid_config();
  GetParam().edit(doc);
  EXPECT_THAT(error_of([&] { config_from_json(doc.dump()); }),
              HasSubstr(std::string("config.json: ") + GetParam().message));
}

TEST(ConfigJson, NotJson) {
  EXPECT_THAT(error_of([] { config_from_json("{\"format\": "); }),
              HasSubstr("config.json: not valid JSON"));
  EXPECT_THAT(error_of([] { config_from_json("[1, 2]"); }),
              HasSubstr("config.json: must be a JSON object, got [1,2]"));
  EXPECT_THAT(error_of([] { config_from_json("{\"x\": 1e999}"); }),
              HasSubstr("config.json: not valid JSON"));
}

// A server puts these messages into JSON, whose dump() throws on invalid UTF-8.
TEST(ConfigJson, MessagesAreValidUtf8) {
  const std::string bad_byte = error_of([] { config_from_json("{\"a\": \xff}"); });
  EXPECT_THAT(bad_byte, HasSubstr("config.json: not valid JSON"));
  EXPECT_NO_THROW(json(bad_byte).dump());
  json doc = valid_config();
  std::string key(48, 'k');
  for (int i = 0; i < 10; ++i) key += "\xc3\xa9";  // a long key cut short inside an "é"
  doc["satrrnn"][key] = 1;
  const std::string clipped = error_of([&] { config_from_json(doc.dump()); });
  EXPECT_THAT(clipped, HasSubstr("config.json: satrrnn." + std::string(48, 'k') + "... is not"));
  EXPECT_NO_THROW(json(clipped).dump());
}

INSTANTIATE_TEST_SUITE_P(
    Bundle, MalformedConfig,
    ::testing::Values(
        Malformed{"WrongFormat", [](json& d) { d["format"] = "gguf"; },
                  "format must be \"slv-bundle\", got \"gguf\""},
        Malformed{"UnsupportedVersion", [](json& d) { d["version"] = 2; },
                  "version 2 is not supported (this build reads version 1)"},
        Malformed{"MissingField", [](json& d) { d["satrrnn"].erase("lstm_hidden"); },
                  "satrrnn.lstm_hidden is missing"},
        Malformed{"MissingSection", [](json& d) { d.erase("er"); }, "er is missing"},
        Malformed{"SectionNotAnObject", [](json& d) { d["rwkv"] = 3; },
                  "rwkv must be an object, got 3"},
        Malformed{"UnknownField", [](json& d) { d["satrrnn"]["lstm_hiden"] = 100; },
                  "satrrnn.lstm_hiden is not a field of version 1"},
        Malformed{"UnknownSection", [](json& d) { d["extra"] = json::object(); },
                  "extra is not a field of version 1"},
        Malformed{"IntegerAsString", [](json& d) { d["satrrnn"]["lstm_hidden"] = "100"; },
                  "satrrnn.lstm_hidden must be a positive integer"},
        Malformed{"HugeInteger", [](json& d) { d["satrrnn"]["lstm_hidden"] = 1e300; },
                  "satrrnn.lstm_hidden must be a positive integer"},
        Malformed{"NegativeInteger", [](json& d) { d["rwkv"]["n_layer"] = -5; },
                  "rwkv.n_layer must be a positive integer"},
        Malformed{"FractionalInteger", [](json& d) { d["rwkv"]["n_layer"] = 3.5; },
                  "rwkv.n_layer must be a positive integer"},
        Malformed{"ZeroWidth", [](json& d) { d["rwkv"]["n_embd"] = 0; },
                  "rwkv.n_embd must be a positive integer"},
        Malformed{"Uint64Max", [](json& d) { d["slv"]["dim"] = UINT64_MAX; },
                  "slv.dim must be a positive integer no larger than 65536, got "
                  "18446744073709551615"},
        Malformed{"AboveTheSizeLimit", [](json& d) { d["satrrnn"]["token_width"] = 65537; },
                  "satrrnn.token_width must be a positive integer no larger than 65536"},
        Malformed{"VocabAboveItsLimit", [](json& d) { d["rwkv"]["vocab"] = 1 << 25; },
                  "rwkv.vocab must be a positive integer no larger than 16777216"},
        Malformed{"NegativeFfn", [](json& d) { d["rwkv"]["ffn"] = -1; },
                  "rwkv.ffn must be a non-negative integer"},
        Malformed{"ShortChannelList",
                  [](json& d) {
                    d["satrrnn"]["image_channels"] = {18, 36};
                  },
                  "satrrnn.image_channels must be an array of 3, each a positive integer"},
        Malformed{"ZeroChannel", [](json& d) { d["satrrnn"]["point_channels"][1] = 0; },
                  "satrrnn.point_channels must be an array of 3, each a positive integer"},
        Malformed{"FloatOutOfFloatRange", [](json& d) { d["satrrnn"]["temperature"] = 1e300; },
                  "satrrnn.temperature must be a positive finite number, got 1e+300"},
        Malformed{"FloatUnderflowsToZero", [](json& d) { d["satrrnn"]["heatmap_size"] = 1e-50; },
                  "satrrnn.heatmap_size must be a positive finite number"},
        Malformed{"NegativeLossWeight", [](json& d) { d["loss_weights"]["joint"] = -1; },
                  "loss_weights.joint must be a non-negative finite number"},
        Malformed{"FloatAsBool", [](json& d) { d["satrrnn"]["leaky_slope"] = true; },
                  "satrrnn.leaky_slope must be a non-negative finite number, got true"},
        Malformed{"ZeroLearningRate", [](json& d) { d["er"]["learning_rate"] = 0; },
                  "er.learning_rate must be a positive finite number"},
        Malformed{"NegativeIterations", [](json& d) { d["er"]["iterations"] = -1; },
                  "er.iterations must be a non-negative integer"},
        Malformed{"NegativeTokenLossCap", [](json& d) { d["er"]["token_loss_cap"] = -1; },
                  "er.token_loss_cap must be a non-negative finite number"},
        Malformed{"StartsNotRows",
                  [](json& d) {
                    d["er"]["starts"] = {1, 2, 3};
                  },
                  "er.starts must be an array of arrays of finite numbers, got [1,2,3]"},
        Malformed{"StartOfTheWrongSize",
                  [](json& d) {
                    d["er"]["starts"][1] = {1, 2};
                  },
                  "er.starts[1] has 2 values, slv.dim is 3"},
        Malformed{"TooManyStarts",
                  [](json& d) {
                    d["er"]["starts"] = json::array();
                    for (int i = 0; i < 65; ++i) d["er"]["starts"].push_back({0, 0, 0});
                  },
                  "er.starts has 65 SLVs, at most 64 are allowed"},
        Malformed{"BoundsOfTheWrongLength",
                  [](json& d) {
                    d["normalisation"]["joint_min"] = {0, 0, 0};
                  },
                  "normalisation.joint_min has 3 values, satrrnn.joints is 4"},
        Malformed{"BoundsNotNumbers", [](json& d) { d["normalisation"]["joint_max"][2] = "pi"; },
                  "normalisation.joint_max must be an array of finite numbers"},
        Malformed{"EmptyJointRange", [](json& d) { d["normalisation"]["joint_max"][1] = -1.8; },
                  "normalisation.joint_min[1] must be below joint_max[1]"},
        Malformed{"InvertedTarget", [](json& d) { d["normalisation"]["low"] = 0.95; },
                  "normalisation.low must be below normalisation.high"},
        Malformed{"HeadsDoNotDivide", [](json& d) { d["satrrnn"]["transformer_heads"] = 5; },
                  "satrrnn.transformer_heads (5) must divide satrrnn.token_width (12)"},
        Malformed{"ContextWidthMismatch", [](json& d) { d["slv"]["motion_width"] = 8; },
                  "satrrnn.context_width (9) must equal slv.motion_width (8)"},
        Malformed{"ImageTooSmall", [](json& d) { d["satrrnn"]["image_size"] = 3; },
                  "satrrnn.image_size 3 is too small for three convolutions of satrrnn.kernel 2"},
        Malformed{"MaskPredictorNotAnObject", [](json& d) { d["mask_predictor"] = json::array(); },
                  "mask_predictor must be an object, got []"},
        Malformed{"OtherEndOfText", [](json& d) { d["tokenizer"]["end_of_text"] = 2; },
                  "tokenizer.end_of_text must be 0, got 2"},
        Malformed{"OtherWeightsFile",
                  [](json& d) { d["weights"]["file"] = "../model.safetensors"; },
                  "weights.file must be \"model.safetensors\""},
        Malformed{"UnknownDType", [](json& d) { d["weights"]["dtype"] = "BF16"; },
                  "weights.dtype must be \"F32\" or \"F16\", got \"BF16\""},
        Malformed{"ShortDigest", [](json& d) { d["weights"]["sha256"] = "abc"; },
                  "weights.sha256 must be 64 lowercase hex digits, got \"abc\""},
        Malformed{"UppercaseDigest", [](json& d) { d["weights"]["sha256"] = std::string(64, 'A'); },
                  "weights.sha256 must be 64 lowercase hex digits"}),
    [](const ::testing::TestParamInfo<Malformed>& p) { return std::string(p.param.name); });

}  // namespace
}  // namespace slv
