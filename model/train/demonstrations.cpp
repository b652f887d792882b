#include "train/demonstrations.h"

#include <cmath>
#include <filesystem>
#include <stdexcept>

#include "io/files.h"
#include "io/safetensors.h"
#include "io/sha256.h"

namespace slv {
namespace {

namespace fs = std::filesystem;
using json = nlohmann::json;

constexpr char kManifest[] = "manifest.json";
constexpr char kFormat[] = "slv-demonstrations";
constexpr int kVersion = 1;
constexpr int kMaxImageSize = 1024;

[[noreturn]] void fail(const std::string& where, const std::string& problem) {
  throw std::runtime_error(where + ": " + problem);
}

json sequence_entry(const Demonstration& d) {
  return {{"file", d.file},
          {"sha256", d.sha256},
          {"steps", d.steps},
          {"instruction", d.instruction},
          {"episode", d.episode}};
}

// The tensors of one sequence against the set's joints and image size.
void check_tensors(const std::string& where, const Demonstration& d, const DemonstrationSet& set) {
  const Index frames = d.joints.rank() == 2 ? d.joints.shape[0] : 0;
  const Index joints = Index(set.joint_names.size()), size = set.image_size;
  if (d.joints.shape != Shape{frames, joints})
    fail(where, "joints has shape " + to_string(d.joints.shape) + ", expected [T, " +
                    std::to_string(joints) + "]");
  if (frames < 2) fail(where, "has " + std::to_string(frames) + " frame(s), at least 2 are needed");
  if (d.images.shape != Shape{frames, size, size, 3})
    fail(where, "images has shape " + to_string(d.images.shape) + ", expected " +
                    to_string({frames, size, size, 3}));
  if (!d.joints.data.isFinite().all()) fail(where, "joints holds a value that is not finite");
  if ((d.images.data < 0).any() || (d.images.data > 255).any() ||
      (d.images.data != d.images.data.floor()).any())
    fail(where, "images holds a value that is not an integer 0..255");
}

template <typename T>
T field(const json& object, const char* key, const std::string& where) {
  if (!object.is_object() || !object.contains(key)) fail(where + "." + key, "is missing");
  const json& v = object.at(key);
  const std::string at = where + "." + key;
  if constexpr (std::is_same_v<T, std::string>) {
    if (!v.is_string()) fail(at, "must be a string, is " + std::string(v.type_name()));
  } else if constexpr (std::is_same_v<T, int>) {
    if (!v.is_number_integer() || v.get<int64_t>() < 1 || v.get<int64_t>() > 1'000'000)
      fail(at, "must be an integer from 1 to 1000000");
  } else if constexpr (std::is_same_v<T, json>) {
    if (!v.is_object()) fail(at, "must be an object");
  }
  return v.get<T>();
}

std::vector<double> finite_numbers(const json& v, const std::string& where, size_t count) {
  if (!v.is_array() || v.size() != count)
    fail(where, "must be an array of " + std::to_string(count) + " numbers, one per joint name");
  std::vector<double> out;
  for (const json& x : v) {
    if (!x.is_number() || !std::isfinite(x.get<double>())) fail(where, "holds a non-number");
    out.push_back(x.get<double>());
  }
  return out;
}

}  // namespace

std::string write_demonstrations(const std::string& dir, DemonstrationSet& set) {
  if (set.sequences.empty()) fail(dir, "a demonstration set needs at least one sequence");
  if (set.joint_names.empty() || set.joint_lower.size() != set.joint_names.size() ||
      set.joint_upper.size() != set.joint_names.size())
    fail(dir, "joint names, lower and upper bounds must have the same, non-zero length");
  std::error_code ec;
  fs::create_directories(dir, ec);
  if (ec) fail(dir, "cannot create the folder: " + ec.message());

  json sequences = json::array();
  for (size_t i = 0; i < set.sequences.size(); ++i) {
    Demonstration& d = set.sequences[i];
    d.file = sequence_file_name(i);
    const std::string path = (fs::path(dir) / d.file).string();
    check_tensors(path, d, set);
    if (d.instruction.empty()) fail(path, "has no instruction");
    d.steps = int(d.joints.shape[0] - 1);
    const std::vector<uint8_t> bytes = serialize_safetensors(
        {{"joints", {&d.joints, DType::F32}}, {"images", {&d.images, DType::U8}}}, {});
    write_file_bytes(path, bytes.data(), bytes.size());
    d.sha256 = sha256_hex(bytes.data(), bytes.size());
    sequences.push_back(sequence_entry(d));
  }
  set.content_sha256 = sha256_hex(sequences.dump());
  const json manifest = {
      {"format", kFormat},
      {"version", kVersion},
      {"control_hz", set.control_hz},
      {"camera", set.camera},
      {"image_size", set.image_size},
      {"joints",
       {{"names", set.joint_names}, {"lower", set.joint_lower}, {"upper", set.joint_upper}}},
      {"source", set.source},
      {"content_sha256", set.content_sha256},
      {"sequences", sequences}};
  const std::string text = manifest.dump(2) + "\n";
  write_file_bytes((fs::path(dir) / kManifest).string(), text.data(), text.size());
  return set.content_sha256;
}

DemonstrationSet parse_demonstration_manifest(const std::string& json_text) {
  json m;
  try {
    m = json::parse(json_text);
  } catch (const json::exception& e) {
    // Not e.what(): it may quote input bytes that are not valid UTF-8.
    fail("manifest", "is not valid JSON (error " + std::to_string(e.id) + ")");
  }
  if (!m.is_object()) fail("manifest", "is not a JSON object");
  if (m.value("format", json()) != kFormat)
    fail("manifest.format", std::string("must be \"") + kFormat + "\"");
  if (m.value("version", json()) != kVersion)
    fail("manifest.version",
         "must be " + std::to_string(kVersion) + ", the version this reader knows");

  DemonstrationSet set;
  set.control_hz = field<int>(m, "control_hz", "manifest");
  set.camera = field<std::string>(m, "camera", "manifest");
  set.image_size = field<int>(m, "image_size", "manifest");
  if (set.image_size > kMaxImageSize)
    fail("manifest.image_size", "must be at most " + std::to_string(kMaxImageSize));
  const json joints = field<json>(m, "joints", "manifest");
  const json names = joints.value("names", json());
  if (!names.is_array() || names.empty() ||
      !std::all_of(names.begin(), names.end(), [](const json& n) { return n.is_string(); }))
    fail("manifest.joints.names", "must be a non-empty array of strings");
  set.joint_names = names.get<std::vector<std::string>>();
  set.joint_lower =
      finite_numbers(joints.value("lower", json()), "manifest.joints.lower", names.size());
  set.joint_upper =
      finite_numbers(joints.value("upper", json()), "manifest.joints.upper", names.size());
  for (size_t j = 0; j < names.size(); ++j)
    if (!(set.joint_lower[j] < set.joint_upper[j]))
      fail("manifest.joints", "joint " + set.joint_names[j] + " has lower >= upper");
  set.source = field<json>(m, "source", "manifest");
  set.content_sha256 = field<std::string>(m, "content_sha256", "manifest");

  const json sequences = m.value("sequences", json());
  if (!sequences.is_array() || sequences.empty())
    fail("manifest.sequences", "must be a non-empty array");
  if (sha256_hex(sequences.dump()) != set.content_sha256)
    fail("manifest.content_sha256", "does not match the sequences (edited or damaged manifest)");
  for (size_t i = 0; i < sequences.size(); ++i) {
    const std::string where = "manifest.sequences[" + std::to_string(i) + "]";
    const json& entry = sequences[i];
    Demonstration d;
    d.file = field<std::string>(entry, "file", where);
    if (d.file.empty() || fs::path(d.file).filename() != d.file || d.file == "." || d.file == "..")
      fail(where + ".file", "must name a file in the dataset folder");
    d.sha256 = field<std::string>(entry, "sha256", where);
    d.steps = field<int>(entry, "steps", where);
    d.instruction = field<std::string>(entry, "instruction", where);
    if (d.instruction.empty()) fail(where + ".instruction", "is empty");
    d.episode = field<json>(entry, "episode", where);
    set.sequences.push_back(std::move(d));
  }
  return set;
}

DemonstrationSet read_demonstrations(const std::string& dir) {
  const std::string manifest_path = (fs::path(dir) / kManifest).string();
  DemonstrationSet set;
  try {
    set = parse_demonstration_manifest(read_file_bytes(manifest_path));
  } catch (const std::runtime_error& e) {
    fail(manifest_path, e.what());
  }
  for (size_t i = 0; i < set.sequences.size(); ++i) {
    Demonstration& d = set.sequences[i];
    const std::string path = (fs::path(dir) / d.file).string();
    const std::string bytes = read_file_bytes(path);
    if (sha256_hex(bytes) != d.sha256) fail(path, "does not match its sha256 in the manifest");
    SafetensorsFile file;
    try {
      file = parse_safetensors(reinterpret_cast<const uint8_t*>(bytes.data()), bytes.size());
    } catch (const SafetensorsError& e) {
      fail(path, e.what());
    }
    for (auto [name, into] : {std::pair{"joints", &d.joints}, {"images", &d.images}}) {
      auto it = file.tensors.find(name);
      if (it == file.tensors.end()) fail(path, std::string("lacks the tensor '") + name + "'");
      *into = std::move(it->second);
    }
    check_tensors(path, d, set);
    if (d.joints.shape[0] != d.steps + 1)
      fail(path, "holds " + std::to_string(d.joints.shape[0]) + " frames, the manifest says " +
                     std::to_string(d.steps) + " steps (steps + 1 frames)");
  }
  return set;
}

}  // namespace slv
