#include "bundle/bundle.h"

#include <filesystem>
#include <fstream>
#include <iterator>
#include <new>

#include "io/sha256.h"

namespace slv {
namespace {

namespace fs = std::filesystem;
using json = nlohmann::json;

[[noreturn]] void fail(const char* file, const std::string& problem) {
  throw BundleError(std::string(file) + ": " + problem);
}

std::string read_file(const fs::path& dir, const char* name) {
  std::error_code ec;
  if (!fs::is_regular_file(dir / name, ec)) fail(name, "missing from " + dir.string());
  std::ifstream in(dir / name, std::ios::binary);
  std::string bytes((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());
  if (!in.is_open() || in.bad()) fail(name, "cannot be read");
  return bytes;
}

void write_file(const fs::path& dir, const char* name, const char* data, size_t size) {
  std::ofstream out(dir / name, std::ios::binary | std::ios::trunc);
  out.write(data, static_cast<std::streamsize>(size));
  out.close();
  if (!out) fail(name, "cannot be written in " + dir.string());
}

// parse_safetensors converts every dtype to float32 without reporting it, so the dtypes are read
// from the header of the file it has already validated.
void check_dtype(const std::string& bytes, DType declared) {
  const std::string expected = declared == DType::F16 ? "F16" : "F32";
  uint64_t header_size = 0;
  for (int i = 0; i < 8; ++i) header_size |= uint64_t(uint8_t(bytes[i])) << (8 * i);
  const json header = json::parse(bytes.substr(8, header_size));
  for (const auto& [name, entry] : header.items()) {
    if (name == "__metadata__") continue;
    const std::string dtype = entry.at("dtype").get<std::string>();
    if (dtype != expected) {
      fail(kWeightsFile, "tensor '" + name + "' is " + dtype + ", config.json says " + expected);
    }
  }
}

void check_tokenizer(const Tokenizer& tokenizer, const JointConfig& config) {
  if (tokenizer.vocab_size() > config.rwkv.vocab) {
    fail(kTokenizerFile, "has " + std::to_string(tokenizer.vocab_size()) +
                             " tokens, more than the model's vocabulary (rwkv.vocab " +
                             std::to_string(config.rwkv.vocab) + " in config.json)");
  }
  if (tokenizer.vocab_size() <= kEndOfText) {
    fail(kTokenizerFile, "has no end-of-text token (id " + std::to_string(kEndOfText) + ")");
  }
}

// The weights are overwritten right after, so the seed does not matter.
std::unique_ptr<JointModel> build_model(const JointConfig& config) {
  Rng rng(0);
  try {
    return std::make_unique<JointModel>(config, rng);
  } catch (const std::bad_alloc&) {
    fail(kConfigFile, "describes a model too large for this machine's memory");
  } catch (const std::invalid_argument& e) {
    fail(kConfigFile, e.what());
  }
}

}  // namespace

void save_bundle(const std::string& dir, JointModel& model, const Tokenizer& tokenizer,
                 const BundleInfo& info, DType dtype) {
  if (dtype == DType::BF16) throw BundleError("save_bundle: weights are saved as F32 or F16");
  const std::vector<uint8_t> weights =
      serialize_safetensors(model.parameters().values(), {{"format", "slv"}}, dtype);
  const WeightsEntry entry{dtype, sha256_hex(weights.data(), weights.size())};
  const json doc = config_to_json(info, entry);
  const std::string config = doc.dump(2) + "\n";
  try {  // refuse to write a bundle that load_bundle would reject
    config_from_json(config);
    check_tokenizer(tokenizer, info.config);
  } catch (const BundleError& e) {
    throw BundleError(std::string("save_bundle: ") + e.what());
  }
  BundleInfo own = info;  // compared as JSON, which holds every field (and no NaN, checked above)
  own.config = model.config();
  if (config_to_json(own, entry) != doc) {
    throw BundleError("save_bundle: info.config is not the model's config");
  }

  std::error_code ec;
  fs::create_directories(dir, ec);
  if (ec) throw BundleError(dir + ": cannot create the bundle folder: " + ec.message());
  write_file(dir, kWeightsFile, reinterpret_cast<const char*>(weights.data()), weights.size());
  try {
    tokenizer.save((fs::path(dir) / kTokenizerFile).string());
  } catch (const TokenizerError& e) {
    fail(kTokenizerFile, e.what());
  }
  write_file(dir, kCardFile, info.card.data(), info.card.size());
  // Last, so that a save cut short leaves a folder that does not load rather than a mixed bundle.
  write_file(dir, kConfigFile, config.data(), config.size());
}

LoadedBundle load_bundle(const std::string& dir) {
  std::error_code ec;
  if (!fs::is_directory(dir, ec)) throw BundleError(dir + ": no such bundle folder");
  BundleConfig config = config_from_json(read_file(dir, kConfigFile));

  const std::string bytes = read_file(dir, kWeightsFile);
  const auto* data = reinterpret_cast<const uint8_t*>(bytes.data());
  const std::string sha = sha256_hex(data, bytes.size());
  if (sha != config.weights.sha256) {
    fail(kWeightsFile, "sha256 is " + sha + ", config.json says " + config.weights.sha256);
  }
  SafetensorsFile file;
  try {
    file = parse_safetensors(data, bytes.size());
  } catch (const SafetensorsError& e) {
    fail(kWeightsFile, e.what());
  }
  check_dtype(bytes, config.weights.dtype);
  std::unique_ptr<JointModel> model = build_model(config.info.config);
  try {
    model->parameters().assign(file.tensors);
  } catch (const std::invalid_argument& e) {  // a missing, unexpected or misshapen tensor
    fail(kWeightsFile, e.what());
  }

  Tokenizer tokenizer;
  try {
    tokenizer = Tokenizer::from_json(read_file(dir, kTokenizerFile));
  } catch (const TokenizerError& e) {
    fail(kTokenizerFile, e.what());
  }
  check_tokenizer(tokenizer, config.info.config);
  config.info.card = read_file(dir, kCardFile);
  return {std::move(config.info), std::move(model), std::move(tokenizer), sha};
}

}  // namespace slv
