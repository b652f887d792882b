#include "train/dataset.h"

#include <filesystem>
#include <nlohmann/json.hpp>
#include <stdexcept>

#include "io/files.h"
#include "io/safetensors.h"
#include "io/sha256.h"

namespace slv {
namespace {

namespace fs = std::filesystem;
using json = nlohmann::json;

constexpr char kManifest[] = "manifest.json";
constexpr char kFormat[] = "slv-dataset";
constexpr int kVersion = 1;

[[noreturn]] void fail(const fs::path& file, const std::string& problem) {
  throw std::runtime_error(file.string() + ": " + problem);
}

// The tensors of one sequence against the dataset's image_size and joints.
void check_tensors(const fs::path& file, const DatasetSequence& s, Index image_size, Index joints) {
  const Index frames = s.images.rank() > 0 ? s.images.shape[0] : 0;
  const Shape image{frames, 3, image_size, image_size};
  for (const auto& [name, t] :
       {std::pair{"images", &s.images}, {"masks_b", &s.masks_b}, {"masks_c", &s.masks_c}}) {
    if (t->shape != image) {
      fail(file, std::string(name) + " has shape " + to_string(t->shape) + ", expected " +
                     to_string(image) + " (image_size " + std::to_string(image_size) + ")");
    }
  }
  if (s.joints.shape != Shape{frames, joints}) {
    fail(file, "joints has shape " + to_string(s.joints.shape) + ", expected " +
                   to_string({frames, joints}) + " (joints " + std::to_string(joints) + ")");
  }
  if (frames < 2) {
    fail(file, "has " + std::to_string(frames) + " frame(s); a sequence needs at least 2");
  }
}

std::vector<uint8_t> serialize_sequence(const DatasetSequence& s) {
  return serialize_safetensors({{"joints", {&s.joints, DType::F32}},
                                {"images", {&s.images, DType::F16}},
                                {"masks_b", {&s.masks_b, DType::F16}},
                                {"masks_c", {&s.masks_c, DType::F16}}},
                               {});
}

// Reads one sequence's tensors; `entry` is its manifest entry, already checked.
void read_tensors(const fs::path& file, const json& entry, DatasetSequence& s) {
  const std::string bytes = read_file_bytes(file);
  if (entry.contains("sha256")) {
    const std::string sha = sha256_hex(bytes);
    if (sha != entry["sha256"]) {
      fail(file, "sha256 is " + sha + ", the manifest says " + entry["sha256"].get<std::string>());
    }
  }
  SafetensorsFile st;
  try {
    st = parse_safetensors(reinterpret_cast<const uint8_t*>(bytes.data()), bytes.size());
  } catch (const SafetensorsError& e) {
    fail(file, e.what());
  }
  for (auto [name, into] : {std::pair{"images", &s.images},
                            {"masks_b", &s.masks_b},
                            {"masks_c", &s.masks_c},
                            {"joints", &s.joints}}) {
    auto it = st.tensors.find(name);
    if (it == st.tensors.end()) fail(file, std::string("lacks the tensor '") + name + "'");
    *into = std::move(it->second);
  }
}

}  // namespace

void write_dataset(const std::string& dir, const std::vector<DatasetSequence>& sequences) {
  if (sequences.empty()) fail(dir, "a dataset needs at least one sequence");
  const Index image_size = sequences[0].images.rank() == 4 ? sequences[0].images.shape[3] : 0;
  const Index joints = sequences[0].joints.rank() == 2 ? sequences[0].joints.shape[1] : 0;
  std::error_code ec;
  fs::create_directories(dir, ec);
  if (ec) fail(dir, "cannot create the dataset folder: " + ec.message());

  json entries = json::array();
  for (size_t i = 0; i < sequences.size(); ++i) {
    const DatasetSequence& s = sequences[i];
    const fs::path file = fs::path(dir) / sequence_file_name(i);
    check_tensors(file, s, image_size, joints);
    if (s.instructions.empty()) fail(file, "has no instruction");
    for (const std::string& text : s.instructions) {
      if (text.empty()) fail(file, "has an empty instruction");
    }
    const std::vector<uint8_t> bytes = serialize_sequence(s);
    write_file_bytes(file, bytes.data(), bytes.size());
    entries.push_back({{"file", file.filename().string()},
                       {"instructions", s.instructions},
                       {"task", s.task},
                       {"sha256", sha256_hex(bytes.data(), bytes.size())}});
  }
  const json manifest = {{"format", kFormat},
                         {"version", kVersion},
                         {"image_size", image_size},
                         {"joints", joints},
                         {"sequences", entries}};
  // Last, so that a write cut short leaves a folder that does not read rather than a partial one.
  const std::string text = manifest.dump(2) + "\n";
  write_file_bytes(fs::path(dir) / kManifest, text.data(), text.size());
}

std::vector<DatasetSequence> read_dataset(const std::string& dir) {
  const fs::path path = fs::path(dir) / kManifest;
  const auto require = [&path](bool ok, const std::string& problem) {
    if (!ok) fail(path, problem);
  };
  json m;
  try {
    m = json::parse(read_file_bytes(path));
  } catch (const json::exception& e) {
    fail(path, std::string("is not valid JSON: ") + e.what());
  }
  require(m.is_object(), "is not a JSON object");
  require(m.value("format", json()) == kFormat,
          "format is " + m.value("format", json()).dump() + ", expected \"" + kFormat + "\"");
  require(m.value("version", json()) == kVersion,
          "version is " + m.value("version", json()).dump() + ", this reader knows version " +
              std::to_string(kVersion));
  const auto positive = [&](const char* key) {
    const json v = m.value(key, json());
    require(v.is_number_integer() && v.get<int64_t>() > 0,
            std::string(key) + " must be a positive integer, is " + v.dump());
    return v.get<Index>();
  };
  const Index image_size = positive("image_size"), joints = positive("joints");
  const json list = m.value("sequences", json());
  require(list.is_array() && !list.empty(), "sequences must be a non-empty array");

  std::vector<DatasetSequence> out;
  for (size_t i = 0; i < list.size(); ++i) {
    const json& entry = list[i];
    const std::string where = "sequences[" + std::to_string(i) + "]";
    require(entry.is_object(), where + " is not an object");
    const json file = entry.value("file", json());
    require(file.is_string() && !file.get<std::string>().empty() &&
                fs::path(file.get<std::string>()).filename() == file.get<std::string>(),
            where + ".file must be the name of a file in the dataset folder, is " + file.dump());
    const std::string named = where + " (" + file.get<std::string>() + ")";
    const json instructions = entry.value("instructions", json());
    require(instructions.is_array() && !instructions.empty(), named + " has no instruction");
    DatasetSequence s;
    for (const json& text : instructions) {
      require(text.is_string() && !text.get<std::string>().empty(),
              named + " has an instruction that is not a non-empty string: " + text.dump());
      s.instructions.push_back(text.get<std::string>());
    }
    const json task = entry.value("task", json(""));
    require(task.is_string(), named + ".task must be a string");
    s.task = task.get<std::string>();
    require(!entry.contains("sha256") || entry["sha256"].is_string(),
            named + ".sha256 must be a string");
    const fs::path tensors = fs::path(dir) / file.get<std::string>();
    read_tensors(tensors, entry, s);
    check_tensors(tensors, s, image_size, joints);
    out.push_back(std::move(s));
  }
  return out;
}

std::vector<TrainingSequence> tokenize(const std::vector<DatasetSequence>& sequences,
                                       const Tokenizer& tokenizer) {
  std::vector<TrainingSequence> out;
  for (const DatasetSequence& s : sequences) {
    TrainingSequence t{s.images, s.masks_b, s.masks_c, s.joints, {}};
    for (const std::string& text : s.instructions) t.instructions.push_back(tokenizer.encode(text));
    out.push_back(std::move(t));
  }
  return out;
}

}  // namespace slv
