// The recorded demonstration format: a round trip keeps every value, and a damaged folder (edited
// manifest, changed file, tensors that do not fit the manifest) is refused naming the problem.
#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include <filesystem>
#include <fstream>

#include "io/safetensors.h"
#include "io/sha256.h"
#include "nn/parameters.h"
#include "train/demonstrations.h"

namespace slv {
namespace {

namespace fs = std::filesystem;
using json = nlohmann::json;
using testing::HasSubstr;

Demonstration random_demonstration(Index frames, Index size, Rng& rng) {
  Demonstration d;
  d.instruction = "Lift the red cube";
  d.episode = {{"id", "lift-0"}, {"task", "lift"}, {"cube", "red"}};
  d.joints = uniform({frames, 3}, -2.0f, 2.0f, rng);
  d.images = uniform({frames, size, size, 3}, 0.0f, 255.0f, rng);
  d.images.data = d.images.data.round();
  return d;
}

class Demonstrations : public testing::Test {
 protected:
  void SetUp() override {
    dir_ = testing::TempDir() + "/demonstrations_" +
           testing::UnitTest::GetInstance()->current_test_info()->name();
    fs::remove_all(dir_);
    Rng rng(5);
    set_.image_size = 8;
    set_.joint_names = {"a", "b", "gripper"};
    set_.joint_lower = {-3, -3, 0};
    set_.joint_upper = {3, 3, 0.04};
    set_.source = {{"seed", 7}};
    set_.sequences = {random_demonstration(4, 8, rng), random_demonstration(2, 8, rng)};
    write_demonstrations(dir_, set_);
  }
  void TearDown() override { fs::remove_all(dir_); }

  std::string manifest_text() const {
    std::ifstream in(dir_ + "/manifest.json");
    return std::string(std::istreambuf_iterator<char>(in), {});
  }
  void set_manifest(const json& m) const { std::ofstream(dir_ + "/manifest.json") << m.dump(2); }
  std::string read_error() const {
    try {
      read_demonstrations(dir_);
    } catch (const std::runtime_error& e) {
      return e.what();
    }
    return "(read without error)";
  }
  // A manifest whose content hash is recomputed after `edit`, so only the edit is wrong.
  void set_sequences(const std::function<void(json&)>& edit) const {
    json m = json::parse(manifest_text());
    edit(m["sequences"]);
    const std::string text = m["sequences"].dump();
    m["content_sha256"] = sha256_hex(text);
    set_manifest(m);
  }

  std::string dir_;
  DemonstrationSet set_;
};

TEST_F(Demonstrations, RoundTripKeepsEveryValue) {
  const DemonstrationSet read = read_demonstrations(dir_);
  EXPECT_EQ(read.content_sha256, set_.content_sha256);
  EXPECT_EQ(read.content_sha256.size(), 64u);
  EXPECT_EQ(read.joint_names, set_.joint_names);
  EXPECT_EQ(read.joint_upper, set_.joint_upper);
  EXPECT_EQ(read.source, set_.source);
  ASSERT_EQ(read.sequences.size(), 2u);
  for (size_t i = 0; i < 2; ++i) {
    const Demonstration &a = read.sequences[i], &b = set_.sequences[i];
    EXPECT_EQ(a.file, i == 0 ? "seq_000.safetensors" : "seq_001.safetensors");
    EXPECT_EQ(a.steps, b.joints.shape[0] - 1);
    EXPECT_EQ(a.instruction, b.instruction);
    EXPECT_EQ(a.episode, b.episode);
    EXPECT_EQ(a.joints.shape, b.joints.shape);
    EXPECT_TRUE((a.joints.data == b.joints.data).all());
    EXPECT_TRUE((a.images.data == b.images.data).all());
  }
}

TEST_F(Demonstrations, ImagesAreStoredAsOneBytePerValue) {
  const SafetensorsFile file = load_safetensors(dir_ + "/seq_000.safetensors");
  EXPECT_EQ(file.tensors.at("images").shape, (Shape{4, 8, 8, 3}));
  // 4 x 8 x 8 x 3 bytes of pixels + 4 x 3 floats of joints + the header.
  EXPECT_LT(fs::file_size(dir_ + "/seq_000.safetensors"), 4 * 8 * 8 * 3 + 4 * 3 * 4 + 300u);
}

TEST_F(Demonstrations, AnEditedManifestBreaksTheContentHash) {
  json m = json::parse(manifest_text());
  m["sequences"][1]["instruction"] = "Lift the blue cube";
  set_manifest(m);
  EXPECT_THAT(read_error(), HasSubstr("content_sha256: does not match the sequences"));
}

TEST_F(Demonstrations, AChangedSequenceFileIsRefused) {
  std::fstream f(dir_ + "/seq_001.safetensors", std::ios::in | std::ios::out | std::ios::binary);
  f.seekp(-1, std::ios::end);
  f.put('\x01');
  f.close();
  EXPECT_THAT(read_error(), HasSubstr("seq_001.safetensors: does not match its sha256"));
}

TEST_F(Demonstrations, StepsMustMatchTheFrames) {
  set_sequences([](json& s) { s[0]["steps"] = 9; });
  EXPECT_THAT(read_error(), HasSubstr("holds 4 frames, the manifest says 9 steps"));
}

TEST_F(Demonstrations, AFileOutsideTheFolderIsRefused) {
  set_sequences([](json& s) { s[0]["file"] = "../seq_000.safetensors"; });
  EXPECT_THAT(read_error(), HasSubstr("sequences[0].file: must name a file in the dataset folder"));
}

TEST(DemonstrationManifest, NamesTheFieldThatIsWrong) {
  const auto error = [](const std::string& text) -> std::string {
    try {
      parse_demonstration_manifest(text);
    } catch (const std::runtime_error& e) {
      return e.what();
    }
    return "(parsed)";
  };
  EXPECT_THAT(error("{"), HasSubstr("not valid JSON"));
  EXPECT_THAT(error("[]"), HasSubstr("not a JSON object"));
  EXPECT_THAT(error(R"({"format": "slv-dataset"})"), HasSubstr("manifest.format"));
  const json good = {{"format", "slv-demonstrations"},
                     {"version", 1},
                     {"control_hz", 10},
                     {"camera", "front"},
                     {"image_size", 64},
                     {"joints", {{"names", {"a"}}, {"lower", {0}}, {"upper", {1}}}},
                     {"source", json::object()},
                     {"content_sha256", "x"},
                     {"sequences", json::array()}};
  json m = good;
  m["version"] = 2;
  EXPECT_THAT(error(m.dump()), HasSubstr("manifest.version: must be 1"));
  m = good;
  m["image_size"] = 0;
  EXPECT_THAT(error(m.dump()), HasSubstr("manifest.image_size: must be an integer"));
  m = good;
  m["joints"]["upper"] = {0, 1};
  EXPECT_THAT(error(m.dump()), HasSubstr("manifest.joints.upper: must be an array of 1 numbers"));
  m = good;
  m["joints"]["upper"] = {0};
  EXPECT_THAT(error(m.dump()), HasSubstr("joint a has lower >= upper"));
  EXPECT_THAT(error(good.dump()), HasSubstr("manifest.sequences: must be a non-empty array"));
}

TEST(DemonstrationWriter, RefusesTensorsThatDoNotFit) {
  Rng rng(1);
  DemonstrationSet set;
  set.image_size = 8;
  set.joint_names = {"a", "b", "c"};
  set.joint_lower = {0, 0, 0};
  set.joint_upper = {1, 1, 1};
  set.sequences = {random_demonstration(3, 4, rng)};  // 4x4 images in an 8x8 set
  const std::string dir = testing::TempDir() + "/demonstrations_misfit";
  EXPECT_THROW(write_demonstrations(dir, set), std::runtime_error);
  set.sequences = {random_demonstration(1, 8, rng)};  // one frame, no step
  EXPECT_THROW(write_demonstrations(dir, set), std::runtime_error);
  set.sequences = {random_demonstration(3, 8, rng)};
  set.sequences[0].images.data[0] = 0.5f;
  EXPECT_THROW(write_demonstrations(dir, set), std::runtime_error);
  fs::remove_all(dir);
}

}  // namespace
}  // namespace slv
