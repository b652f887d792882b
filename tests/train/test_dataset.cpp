// Prepared datasets: a round trip keeps everything (images to F16 precision), and every malformed
// folder is refused with a message that names the file and the problem.
#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include <filesystem>
#include <fstream>
#include <nlohmann/json.hpp>

#include "io/safetensors.h"
#include "train/dataset.h"

namespace slv {
namespace {

namespace fs = std::filesystem;
using json = nlohmann::json;
using testing::HasSubstr;

DatasetSequence random_sequence(Index frames, Index size, Index joints, Rng& rng) {
  const Shape image{frames, 3, size, size};
  return {uniform(image, 0.1f, 0.9f, rng),
          uniform(image, 0.1f, 0.9f, rng),
          uniform(image, 0.1f, 0.9f, rng),
          uniform({frames, joints}, 0.1f, 0.9f, rng),
          {"Lift the red cube", "Raise the red block"},
          "lift"};
}

// A fresh folder per test, holding a valid two-sequence dataset.
class Dataset : public testing::Test {
 protected:
  void SetUp() override {
    dir_ = testing::TempDir() + "/dataset_" +
           testing::UnitTest::GetInstance()->current_test_info()->name();
    fs::remove_all(dir_);
    Rng rng(3);
    sequences_ = {random_sequence(4, 16, 8, rng), random_sequence(3, 16, 8, rng)};
    write_dataset(dir_, sequences_);
  }
  void TearDown() override { fs::remove_all(dir_); }

  json manifest() const { return json::parse(std::ifstream(dir_ + "/manifest.json")); }
  void set_manifest(const json& m) const { std::ofstream(dir_ + "/manifest.json") << m.dump(); }
  // Rewrites seq_001 with these tensors (and drops its checksum, which no longer matches).
  void replace_second(const std::map<std::string, Tensor>& tensors) const {
    save_safetensors(dir_ + "/seq_001.safetensors", tensors, {}, DType::F32);
    json m = manifest();
    m["sequences"][1].erase("sha256");
    set_manifest(m);
  }
  std::map<std::string, Tensor> second_tensors() const {
    const DatasetSequence& s = sequences_[1];
    return {
        {"images", s.images}, {"masks_b", s.masks_b}, {"masks_c", s.masks_c}, {"joints", s.joints}};
  }
  std::string read_error() const {
    try {
      read_dataset(dir_);
    } catch (const std::runtime_error& e) {
      return e.what();
    }
    ADD_FAILURE() << "read_dataset accepted a malformed dataset";
    return "";
  }

  std::string dir_;
  std::vector<DatasetSequence> sequences_;
};

TEST_F(Dataset, RoundTripKeepsJointsExactlyAndImagesToHalfPrecision) {
  const json m = manifest();
  EXPECT_EQ(m["format"], "slv-dataset");
  EXPECT_EQ(m["image_size"], 16);
  EXPECT_EQ(m["joints"], 8);
  EXPECT_EQ(m["sequences"][1]["file"], "seq_001.safetensors");
  EXPECT_EQ(m["sequences"][0]["sha256"].get<std::string>().size(), 64u);

  const std::vector<DatasetSequence> back = read_dataset(dir_);
  ASSERT_EQ(back.size(), 2u);
  for (size_t i = 0; i < back.size(); ++i) {
    const DatasetSequence &a = sequences_[i], &b = back[i];
    EXPECT_EQ(b.images.shape, a.images.shape);
    // F16 has an 11-bit significand: relative error below 2^-11 on values under 1.
    EXPECT_LT((b.images.data - a.images.data).abs().maxCoeff(), 1.0f / 2048);
    EXPECT_LT((b.masks_b.data - a.masks_b.data).abs().maxCoeff(), 1.0f / 2048);
    EXPECT_LT((b.masks_c.data - a.masks_c.data).abs().maxCoeff(), 1.0f / 2048);
    EXPECT_GT((b.images.data - a.images.data).abs().maxCoeff(), 0.0f);  // really stored as F16
    EXPECT_TRUE((b.joints.data == a.joints.data).all());
    EXPECT_EQ(b.instructions, a.instructions);
    EXPECT_EQ(b.task, "lift");
  }
}

TEST_F(Dataset, TokenizeEncodesEveryInstruction) {
  const Tokenizer tokenizer = Tokenizer::train({"Lift the red cube"}, 300, {"<|endoftext|>"});
  const std::vector<TrainingSequence> t = tokenize(sequences_, tokenizer);
  ASSERT_EQ(t.size(), 2u);
  ASSERT_EQ(t[1].instructions.size(), 2u);
  EXPECT_EQ(t[1].instructions[0], tokenizer.encode("Lift the red cube"));
  EXPECT_EQ(t[1].instructions[1], tokenizer.encode("Raise the red block"));
  EXPECT_TRUE((t[1].joints.data == sequences_[1].joints.data).all());
}

TEST_F(Dataset, MissingManifest) {
  fs::remove(dir_ + "/manifest.json");
  EXPECT_THAT(read_error(), HasSubstr("manifest.json: missing"));
}

TEST_F(Dataset, ManifestThatIsNotJson) {
  std::ofstream(dir_ + "/manifest.json") << "{\"format\": ";
  EXPECT_THAT(read_error(), HasSubstr("manifest.json: is not valid JSON"));
}

TEST_F(Dataset, WrongFormat) {
  json m = manifest();
  m["format"] = "slv-bundle";
  set_manifest(m);
  EXPECT_THAT(read_error(), HasSubstr("manifest.json: format is \"slv-bundle\""));
}

TEST_F(Dataset, WrongVersion) {
  json m = manifest();
  m["version"] = 2;
  set_manifest(m);
  EXPECT_THAT(read_error(), HasSubstr("manifest.json: version is 2"));
}

TEST_F(Dataset, ImagesOfAnotherSizeThanTheManifestSays) {
  json m = manifest();
  m["image_size"] = 64;
  set_manifest(m);
  EXPECT_THAT(read_error(), HasSubstr("seq_000.safetensors: images has shape [4, 3, 16, 16], "
                                      "expected [4, 3, 64, 64] (image_size 64)"));
}

TEST_F(Dataset, JointsOfAnotherWidthThanTheManifestSays) {
  json m = manifest();
  m["joints"] = 7;
  set_manifest(m);
  EXPECT_THAT(read_error(),
              HasSubstr("seq_000.safetensors: joints has shape [4, 8], expected [4, 7]"));
}

TEST_F(Dataset, MasksWithFewerFramesThanTheImages) {
  std::map<std::string, Tensor> t = second_tensors();
  t["masks_c"] = Tensor({2, 3, 16, 16});
  replace_second(t);
  EXPECT_THAT(read_error(), HasSubstr("seq_001.safetensors: masks_c has shape [2, 3, 16, 16]"));
}

TEST_F(Dataset, MissingTensor) {
  std::map<std::string, Tensor> t = second_tensors();
  t.erase("masks_b");
  replace_second(t);
  EXPECT_THAT(read_error(), HasSubstr("seq_001.safetensors: lacks the tensor 'masks_b'"));
}

TEST_F(Dataset, SingleFrame) {
  replace_second({{"images", Tensor({1, 3, 16, 16})},
                  {"masks_b", Tensor({1, 3, 16, 16})},
                  {"masks_c", Tensor({1, 3, 16, 16})},
                  {"joints", Tensor({1, 8})}});
  EXPECT_THAT(read_error(),
              HasSubstr("seq_001.safetensors: has 1 frame(s); a sequence needs at least 2"));
}

TEST_F(Dataset, NoInstruction) {
  json m = manifest();
  m["sequences"][1]["instructions"] = json::array();
  set_manifest(m);
  EXPECT_THAT(read_error(),
              HasSubstr("manifest.json: sequences[1] (seq_001.safetensors) has no instruction"));
}

TEST_F(Dataset, MissingSequenceFile) {
  fs::remove(dir_ + "/seq_001.safetensors");
  EXPECT_THAT(read_error(), HasSubstr("seq_001.safetensors: missing"));
}

TEST_F(Dataset, ChecksumMismatch) {
  std::fstream f(dir_ + "/seq_000.safetensors", std::ios::in | std::ios::out | std::ios::binary);
  f.seekp(-1, std::ios::end);
  f.put('\x7f');
  f.close();
  EXPECT_THAT(read_error(), HasSubstr("seq_000.safetensors: sha256 is "));
}

TEST_F(Dataset, FileOutsideTheFolder) {
  json m = manifest();
  m["sequences"][0]["file"] = "../elsewhere.safetensors";
  set_manifest(m);
  EXPECT_THAT(read_error(), HasSubstr("sequences[0].file must be the name of a file"));
}

TEST(DatasetWrite, RefusesWhatReadingWouldReject) {
  Rng rng(1);
  const std::string dir = testing::TempDir() + "/dataset_refused";
  std::vector<DatasetSequence> bad = {random_sequence(3, 16, 8, rng),
                                      random_sequence(3, 12, 8, rng)};
  EXPECT_THAT([&] { write_dataset(dir, bad); },
              testing::ThrowsMessage<std::runtime_error>(
                  HasSubstr("seq_001.safetensors: images has shape [3, 3, 12, 12]")));
  bad.pop_back();
  bad[0].instructions.clear();
  EXPECT_THAT([&] { write_dataset(dir, bad); },
              testing::ThrowsMessage<std::runtime_error>(HasSubstr("has no instruction")));
  fs::remove_all(dir);
}

}  // namespace
}  // namespace slv
