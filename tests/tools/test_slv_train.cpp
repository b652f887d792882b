// slv-train end to end: the built binary runs tokenizer -> lm -> joint -> info on a tiny generated
// dataset, a resumed joint run ends exactly where a straight one does, and failures are one line
// with exit code 1.
#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include <array>
#include <cmath>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <iterator>
#include <map>
#include <nlohmann/json.hpp>
#include <sstream>

#include "exit_status.h"
#include "text/paraphrase.h"
#include "train/dataset.h"
#include "train/demonstrations.h"

namespace slv {
namespace {

namespace fs = std::filesystem;
using json = nlohmann::json;
using testing::HasSubstr;
using testing::Not;

std::string read(const fs::path& path) {
  std::ifstream in(path, std::ios::binary);
  return std::string(std::istreambuf_iterator<char>(in), std::istreambuf_iterator<char>());
}

std::vector<json> log_lines(const fs::path& path) {
  std::vector<json> lines;
  std::ifstream in(path);
  for (std::string line; std::getline(in, line);) lines.push_back(json::parse(line));
  return lines;
}

class SlvTrain : public testing::Test {
 protected:
  void SetUp() override {
    dir_ =
        fs::path(testing::TempDir()) /
        ("slv_train_" + std::string(testing::UnitTest::GetInstance()->current_test_info()->name()));
    fs::remove_all(dir_);
    fs::create_directories(dir_);
  }
  void TearDown() override {
    if (!HasFailure()) fs::remove_all(dir_);
  }

  // Runs slv-train in the test's folder; keeps stdout and stderr in out_ and err_.
  int run(const std::string& args) {
    const std::string command =
        "cd '" + dir_.string() + "' && '" SLV_TRAIN_EXE "' " + args + " >stdout.txt 2>stderr.txt";
    const int status = test::exit_status(command);
    out_ = read(dir_ / "stdout.txt");
    err_ = read(dir_ / "stderr.txt");
    return status;
  }

  // The text corpus, three sequences of four random 64x64 frames with two instructions each, a
  // tokenizer and a tiny pretrained RWKV.
  void prepare() {
    const std::vector<std::vector<std::string>> instructions = {
        {"Lift the red cube", "Raise the red block"},
        {"Roll the green cube", "Tip over the green block"},
        {"Stack the blue cube to the red", "Put the blue block on the red one"}};
    std::ofstream corpus(dir_ / "corpus.txt");
    std::vector<DatasetSequence> data;
    Rng rng(7);
    for (const auto& texts : instructions) {
      const Shape image{4, 3, 64, 64};
      data.push_back({uniform(image, 0.1f, 0.9f, rng), uniform(image, 0.1f, 0.9f, rng),
                      uniform(image, 0.1f, 0.9f, rng), uniform({4, 8}, 0.1f, 0.9f, rng), texts,
                      texts[0]});
      for (const std::string& text : texts) corpus << text << "\n";
    }
    corpus.close();
    std::ofstream(dir_ / "test.txt") << "Raise the green cube\nTip over the blue block\n";
    write_dataset((dir_ / "data").string(), data);
    // As `prepare` leaves it, with mask options that are not the defaults.
    std::ofstream(dir_ / "data/prepared_from.json") << R"({"demonstrations_content_sha256": "x",
               "mask_options": {"grow": 2, "own_cube_only": true},
               "normalisation": {"joint_min": [-3, -2, -3, -3, -3, 0, -3, 0],
                                 "joint_max": [3, 2, 3, 0, 3, 3.5, 3, 0.04]}})";
    ASSERT_EQ(run("--threads 1 tokenizer --corpus corpus.txt --vocab 300"), 0) << err_;
    ASSERT_EQ(run("--threads 1 lm --corpus corpus.txt --test test.txt --layers 1 --width 16 "
                  "--epochs 2 --batch 4"),
              0)
        << err_;
  }

  std::string joint(const std::string& out, int epochs, const std::string& extra = "") {
    return "--threads 1 --seed 3 joint --data data --epochs " + std::to_string(epochs) +
           " --batch 2 --out " + out + " " + extra;
  }

  fs::path dir_;
  std::string out_, err_;
};

TEST_F(SlvTrain, PipelineWritesEveryFileAndLogsEveryLossTerm) {
  prepare();
  EXPECT_TRUE(fs::is_regular_file(dir_ / "tokenizer.json"));
  EXPECT_TRUE(fs::is_regular_file(dir_ / "lm/rwkv.safetensors"));
  EXPECT_TRUE(fs::is_regular_file(dir_ / "lm/checkpoint.safetensors"));
  const std::vector<json> lm = log_lines(dir_ / "lm/log.jsonl");
  ASSERT_EQ(lm.size(), 2u);
  for (const char* key : {"epoch", "epochs", "loss", "test_perplexity", "seconds", "wall_clock"})
    EXPECT_TRUE(lm[1].contains(key)) << key;
  EXPECT_EQ(lm[1]["epoch"], 2);

  ASSERT_EQ(run(joint("joint", 2, "--er-iterations 7 --er-lr 0.2")), 0) << err_;
  // Not a terminal: one progress line per epoch with every term and the ETA.
  EXPECT_THAT(err_, HasSubstr("epoch 2/2  total "));
  EXPECT_THAT(err_, HasSubstr(" language "));
  EXPECT_THAT(err_, HasSubstr("ETA 0:00"));
  for (const char* file : {"model.safetensors", "config.json", "tokenizer.json", "card.md"})
    EXPECT_TRUE(fs::is_regular_file(dir_ / "joint/bundle" / file)) << file;
  EXPECT_THAT(read(dir_ / "joint/bundle/card.md"), HasSubstr("3 sequences, 12 frames"));
  // Each demonstration's learned SLV, with the meaning of its canonical instruction.
  const json slvs = json::parse(read(dir_ / "joint/bundle/training_slvs.json"));
  EXPECT_EQ(slvs["format"], "slv-training-slvs");
  ASSERT_EQ(slvs["sequences"].size(), 3u);
  const std::vector<std::array<std::string, 4>> meanings = {{"seq_000", "lift", "red", ""},
                                                            {"seq_001", "roll", "green", ""},
                                                            {"seq_002", "stack", "blue", "red"}};
  for (size_t i = 0; i < 3; ++i) {
    const json& e = slvs["sequences"][i];
    EXPECT_EQ(e["id"], meanings[i][0]);
    EXPECT_EQ(e["task"], meanings[i][1]);
    EXPECT_EQ(e["cube"], meanings[i][2]);
    EXPECT_EQ(e["base"], meanings[i][3]);
    ASSERT_EQ(e["slv"].size(), 5u);
    double size = 0;
    for (const json& v : e["slv"]) size += std::abs(v.get<double>());
    EXPECT_GT(size, 0.0);  // trained away from the zero start
  }
  // The data's mask options travel in the bundle, every field written.
  const json masks = json::parse(read(dir_ / "joint/bundle/config.json"))["mask_predictor"];
  EXPECT_EQ(masks["grow"], 2);
  EXPECT_EQ(masks["image_size"], 64);
  EXPECT_EQ(masks["own_cube_only"], true);
  // The joints are normalised in serving as the data was.
  const json n = json::parse(read(dir_ / "joint/bundle/config.json"))["normalisation"];
  EXPECT_EQ(n["joint_min"], json::parse("[-3, -2, -3, -3, -3, 0, -3, 0]"));
  EXPECT_EQ(n["joint_max"][5], 3.5);
  // The error regression's serving defaults, as given.
  const json er = json::parse(read(dir_ / "joint/bundle/config.json"))["er"];
  EXPECT_EQ(er["iterations"], 7);
  EXPECT_DOUBLE_EQ(er["learning_rate"].get<double>(), 0.2);
  const std::vector<json> log = log_lines(dir_ / "joint/log.jsonl");
  ASSERT_EQ(log.size(), 2u);
  for (size_t i = 0; i < log.size(); ++i) {
    EXPECT_EQ(log[i]["epoch"], i + 1);
    for (const char* key : {"epochs", "total", "joint", "image", "point", "language",
                            "grad_norm_median", "grad_norm_max", "seconds", "wall_clock"})
      EXPECT_TRUE(log[i].contains(key)) << key;
  }

  ASSERT_EQ(run("info --bundle joint/bundle"), 0) << err_;
  EXPECT_THAT(out_, HasSubstr("satrrnn.image_encoder "));
  EXPECT_THAT(out_, HasSubstr("rwkv.blocks.0.att.key.weight"));
  EXPECT_THAT(out_, HasSubstr("[16, 16]"));  // the tiny RWKV from the lm step
  EXPECT_THAT(out_, HasSubstr("slv total"));
  ASSERT_EQ(run("info"), 0) << err_;
  EXPECT_THAT(out_, HasSubstr("default JointConfig"));
  EXPECT_THAT(out_, HasSubstr("[1024, 128]"));  // the default RWKV's embedding
}

TEST_F(SlvTrain, ResumedJointRunEndsWithTheSameCheckpointAsAStraightRun) {
  prepare();
  ASSERT_EQ(run(joint("straight", 2)), 0) << err_;
  ASSERT_EQ(run(joint("resumed", 1, "--checkpoint-every 1")), 0) << err_;  // the interrupted run
  ASSERT_EQ(run(joint("resumed", 2, "--checkpoint-every 1 --resume")), 0) << err_;
  const std::string straight = read(dir_ / "straight/checkpoint.safetensors");
  EXPECT_FALSE(straight.empty());
  EXPECT_TRUE(straight == read(dir_ / "resumed/checkpoint.safetensors"));
  EXPECT_TRUE(read(dir_ / "straight/bundle/model.safetensors") ==
              read(dir_ / "resumed/bundle/model.safetensors"));
  EXPECT_EQ(log_lines(dir_ / "resumed/log.jsonl").size(), 2u);

  // Resumed at its last epoch it trains nothing and writes the bundle again, with new serving
  // defaults and the card's last losses taken from the log.
  ASSERT_EQ(run(joint("resumed", 2, "--resume --er-iterations 4 --er-lr 0.015")), 0) << err_;
  EXPECT_TRUE(read(dir_ / "straight/bundle/model.safetensors") ==
              read(dir_ / "resumed/bundle/model.safetensors"));
  EXPECT_EQ(json::parse(read(dir_ / "resumed/bundle/config.json"))["er"]["iterations"], 4);
  const std::vector<json> log = log_lines(dir_ / "resumed/log.jsonl");
  ASSERT_EQ(log.size(), 2u);
  std::ostringstream joint_loss;
  joint_loss << log[1]["joint"].get<double>();
  EXPECT_THAT(
      read(dir_ / "resumed/bundle/card.md"),
      HasSubstr("error regression defaults: 4 iterations, learning rate 0.015, from zero\n"));
  EXPECT_THAT(read(dir_ / "resumed/bundle/card.md"), HasSubstr("## Last epoch"));
  EXPECT_THAT(read(dir_ / "resumed/bundle/card.md"), HasSubstr("| " + joint_loss.str() + " "));
  const json paper = json::parse(read(dir_ / "resumed/bundle/config.json"))["er"];
  EXPECT_EQ(paper["starts"], json::array());
  EXPECT_EQ(paper["token_loss_cap"], 0);

  // The regression's further starts: each task's mean training SLV, here each task's one
  // sequence, in the order Lift, Roll, Stack.
  ASSERT_EQ(run(joint("resumed", 2, "--resume --er-starts tasks --er-token-loss-cap 6")), 0)
      << err_;
  const json er = json::parse(read(dir_ / "resumed/bundle/config.json"))["er"];
  const json slvs = json::parse(read(dir_ / "resumed/bundle/training_slvs.json"))["sequences"];
  ASSERT_EQ(er["starts"].size(), 3u);
  for (size_t i = 0; i < 3; ++i) {
    for (size_t k = 0; k < 5; ++k) {
      EXPECT_FLOAT_EQ(er["starts"][i][k].get<float>(), slvs[i]["slv"][k].get<float>()) << i;
    }
  }
  EXPECT_EQ(er["token_loss_cap"], 6);
  EXPECT_THAT(read(dir_ / "resumed/bundle/card.md"),
              HasSubstr("from zero and each task's mean training SLV, the lowest loss kept, each "
                        "token's loss counted at most 6\n"));
}

// The card's wall time is the sum of the logged epochs' times, with their median and the longest
// beside it, so that an epoch which includes time the run did not train shows. Given times stand
// in for measured ones, as if the first epoch had been held up.
TEST_F(SlvTrain, TheCardGivesTheEpochsWallTimeWithTheirMedianAndTheLongest) {
  prepare();
  ASSERT_EQ(run(joint("timed", 3)), 0) << err_;
  std::vector<json> log = log_lines(dir_ / "timed/log.jsonl");
  ASSERT_EQ(log.size(), 3u);
  const std::array<double, 3> seconds = {50.0, 4.0, 5.0};
  std::ofstream out(dir_ / "timed/log.jsonl");
  for (size_t i = 0; i < log.size(); ++i) {
    log[i]["seconds"] = seconds[i];
    out << log[i].dump() << '\n';
  }
  out.close();
  ASSERT_EQ(run(joint("timed", 3, "--resume")), 0) << err_;
  EXPECT_THAT(
      read(dir_ / "timed/bundle/card.md"),
      HasSubstr("- wall time of the epochs: 59.0 s (median epoch 5.0 s, longest 50.0 s)\n"));
}

TEST_F(SlvTrain, JointBoundsComeFromThePreparedDatasetOrElseFromTheCommandLine) {
  prepare();
  const std::string flags = "--joint-min -1 -1 -1 -1 -1 -1 -1 0 --joint-max 1 1 1 1 1 1 1 0.04";
  EXPECT_EQ(run(joint("joint", 0, flags)), 1);
  EXPECT_THAT(err_, HasSubstr("records the joint bounds it was prepared with"));
  // A dataset prepared elsewhere, with no record of its bounds.
  std::ofstream(dir_ / "data/prepared_from.json")
      << R"({"demonstrations_content_sha256": "x", "mask_options": {}})";
  EXPECT_EQ(run(joint("joint", 0)), 1);
  EXPECT_THAT(err_, HasSubstr("give --joint-min and --joint-max"));
  ASSERT_EQ(run(joint("joint", 0, flags)), 0) << err_;
  const json n = json::parse(read(dir_ / "joint/bundle/config.json"))["normalisation"];
  EXPECT_EQ(n["joint_min"], json::parse("[-1, -1, -1, -1, -1, -1, -1, 0]"));
  EXPECT_THAT(read(dir_ / "joint/bundle/card.md"),
              HasSubstr("joints normalised from [-1, -1, -1, -1, -1, -1, -1, 0] .. ["));
}

TEST_F(SlvTrain, LanguageWeightIsTheGammaOfTheTrainingLossAndTravelsInTheBundle) {
  prepare();
  ASSERT_EQ(run(joint("joint", 1, "--language-weight 0.5")), 0) << err_;
  const std::vector<json> log = log_lines(dir_ / "joint/log.jsonl");
  ASSERT_EQ(log.size(), 1u);
  const json& e = log[0];
  // The logged terms are means over the epoch's batches, so the weighted sum holds for them too.
  const double expected = e["joint"].get<double>() +
                          0.1 * (e["image"].get<double>() + e["point"].get<double>()) +
                          0.5 * e["language"].get<double>();
  EXPECT_NEAR(e["total"].get<double>(), expected, 1e-5 * expected);
  const json weights = json::parse(read(dir_ / "joint/bundle/config.json"))["loss_weights"];
  EXPECT_EQ(weights["language"], 0.5);
  EXPECT_THAT(read(dir_ / "joint/bundle/card.md"),
              HasSubstr("loss weights: joint 1, image and points 0.1, language 0.5\n"));
}

TEST_F(SlvTrain, GradientClippingLogsTheNormChangesTheTrainingAndIsOnTheCard) {
  prepare();
  ASSERT_EQ(run(joint("free", 1)), 0) << err_;
  const json free = log_lines(dir_ / "free/log.jsonl")[0];
  const double norm = free["grad_norm_max"].get<double>();
  ASSERT_GT(norm, 0.0);
  EXPECT_LE(free["grad_norm_median"].get<double>(), norm);
  // A bound far below any step's norm clips every step, so the epoch's later batches differ.
  ASSERT_EQ(run(joint("clipped", 1, "--max-gradient-norm 1e-6")), 0) << err_;
  EXPECT_NE(log_lines(dir_ / "clipped/log.jsonl")[0]["joint"].get<double>(),
            free["joint"].get<double>());
  EXPECT_THAT(read(dir_ / "clipped/bundle/card.md"), HasSubstr("\n- each step's gradient clipped"));
  EXPECT_THAT(read(dir_ / "free/bundle/card.md"), Not(HasSubstr("clipped")));
  EXPECT_EQ(run(joint("bad", 0, "--max-gradient-norm -1")), 1);
}

TEST_F(SlvTrain, JointFeedbackChangesTheTrainingAndIsOnTheCard) {
  prepare();
  ASSERT_EQ(run(joint("forced", 1)), 0) << err_;
  ASSERT_EQ(run(joint("closed", 1, "--joint-feedback 1")), 0) << err_;
  const double forced = log_lines(dir_ / "forced/log.jsonl")[0]["joint"].get<double>();
  const double closed = log_lines(dir_ / "closed/log.jsonl")[0]["joint"].get<double>();
  EXPECT_NE(forced, closed);
  EXPECT_THAT(read(dir_ / "closed/bundle/card.md"), HasSubstr("\n- joint feedback 1: "));
  EXPECT_THAT(read(dir_ / "forced/bundle/card.md"), Not(HasSubstr("joint feedback")));
  EXPECT_EQ(run(joint("bad", 0, "--joint-feedback 1.5")), 1);
  ASSERT_EQ(run(joint("windows", 1, "--joint-feedback 1 --joint-feedback-reset 2")), 0) << err_;
  EXPECT_NE(log_lines(dir_ / "windows/log.jsonl")[0]["joint"].get<double>(), closed);
  EXPECT_THAT(read(dir_ / "windows/bundle/card.md"),
              HasSubstr("prediction, and every 2 steps the recorded joints alone\n"));
  EXPECT_EQ(run(joint("alone", 0, "--joint-feedback-reset 2")), 1);
  EXPECT_THAT(err_, HasSubstr("--joint-feedback-reset needs --joint-feedback above 0"));
}

TEST_F(SlvTrain, SequencesOfOneInstructionShareAnSlvWithSlvPerInstruction) {
  prepare();
  std::vector<DatasetSequence> data = read_dataset((dir_ / "data").string());
  data[2].task = data[0].task;  // the first and the last now show the same instruction
  write_dataset((dir_ / "data").string(), data);
  for (const std::string per : {"sequence", "instruction"}) {
    SCOPED_TRACE(per);
    ASSERT_EQ(run(joint(per, 2, "--slv-per " + per)), 0) << err_;
    const json slvs = json::parse(read(dir_ / per / "bundle/training_slvs.json"))["sequences"];
    ASSERT_EQ(slvs.size(), 3u);
    EXPECT_EQ(slvs[0]["slv"] == slvs[2]["slv"], per == "instruction");
    EXPECT_NE(slvs[0]["slv"], slvs[1]["slv"]);
    EXPECT_THAT(
        read(dir_ / per / "bundle/card.md"),
        HasSubstr(per == "instruction" ? "- SLVs: one per instruction, shared by its sequences\n"
                                       : "- SLVs: one per sequence\n"));
  }
  EXPECT_EQ(run(joint("bad", 0, "--slv-per demonstration")), 1);
}

// Pseudo-word copies change what both trainings see, and the joint card says so.
TEST_F(SlvTrain, NoiseWordsChangeTheLanguageTrainingAndAreOnTheCard) {
  prepare();
  const double clean_lm = log_lines(dir_ / "lm/log.jsonl")[0]["loss"].get<double>();
  ASSERT_EQ(run("--threads 1 lm --corpus corpus.txt --layers 1 --width 16 --epochs 1 --batch 4 "
                "--noise-words 0.5 --out noisy-lm"),
            0)
      << err_;
  EXPECT_NE(log_lines(dir_ / "noisy-lm/log.jsonl")[0]["loss"].get<double>(), clean_lm);
  EXPECT_EQ(run("--threads 1 lm --corpus corpus.txt --epochs 1 --noise-words 0.95 --out bad"), 1);

  ASSERT_EQ(run(joint("clean", 1)), 0) << err_;
  ASSERT_EQ(run(joint("noisy", 1, "--noise-words 0.5")), 0) << err_;
  EXPECT_NE(log_lines(dir_ / "noisy/log.jsonl")[0]["language"].get<double>(),
            log_lines(dir_ / "clean/log.jsonl")[0]["language"].get<double>());
  EXPECT_THAT(read(dir_ / "noisy/bundle/card.md"),
              HasSubstr("\n- pseudo-words: copies of the sentences with made-up words, 0.5 of "));
  EXPECT_THAT(read(dir_ / "clean/bundle/card.md"), Not(HasSubstr("pseudo-words")));
  // The canonical sentence stays the one the bundle records for each sequence.
  const json slvs = json::parse(read(dir_ / "noisy/bundle/training_slvs.json"))["sequences"];
  EXPECT_EQ(slvs[0]["instruction"], "Lift the red cube");
}

// scripts/wordnet-text.sh, the language model's general English, on one synset of each part of
// speech in WordNet's data-file format (a licence header of lines that start with spaces first).
TEST_F(SlvTrain, WordnetTextHasEverySynonymSetGlossAndExampleOnALine) {
  const std::map<std::string, std::string> synsets = {
      {"noun",
       "00002137 03 n 02 abstraction 0 abstract_entity 0 000 | a general concept formed by "
       "extracting common features from specific examples  "},
      {"verb",
       "01974062 38 v 03 lift 0 raise 1 elevate 0 002 @ 01850315 v 0000 + 00330003 n 0301 01 + "
       "08 00 | raise from a lower to a higher position; \"Raise your hands\"; \"Lift a load\"  "},
      {"adj", "01229020 00 a 02 upright(a) 0 vertical 0 000 | at right angles to the horizon  "},
      {"adv", "00001740 02 r 01 barely 0 000 | by a small margin; \"they barely won\"  "}};
  fs::create_directories(dir_ / "wn");
  for (const auto& [pos, line] : synsets) {
    std::ofstream(dir_ / "wn" / ("data." + pos))
        << "  1 This software and database is being provided to you, the LICENSEE, by\n"
        << line << "\n";
  }
  const std::string script = "'" SLV_WORDNET_TEXT_SH "' '" + (dir_ / "general.txt").string() + "' ";
  ASSERT_EQ(test::exit_status(script + "'" + (dir_ / "wn").string() + "' >/dev/null"), 0);
  EXPECT_EQ(read(dir_ / "general.txt"),
            "abstraction, abstract entity\n"
            "a general concept formed by extracting common features from specific examples\n"
            "lift, raise, elevate\n"
            "raise from a lower to a higher position\n"
            "Raise your hands\n"
            "Lift a load\n"
            "upright, vertical\n"
            "at right angles to the horizon\n"
            "by a small margin\n"
            "they barely won\n");
  fs::remove(dir_ / "wn/data.adv");
  EXPECT_EQ(test::exit_status(script + "'" + (dir_ / "wn").string() + "' 2>/dev/null"), 1);
}

TEST_F(SlvTrain, CorpusWritesEveryParaphraseOfEachSplit) {
  ASSERT_EQ(run("corpus --out corpus"), 0) << err_;
  size_t train = 0, test = 0;
  for (const InstructionMeaning& m : all_meanings()) {
    train += generate_paraphrases(m, ParaphraseSplit::Train).size();
    test += generate_paraphrases(m, ParaphraseSplit::Test).size();
  }
  const std::string train_text = read(dir_ / "corpus/train.txt");
  EXPECT_EQ(size_t(std::count(train_text.begin(), train_text.end(), '\n')), train);
  const std::string test_text = read(dir_ / "corpus/test.txt");
  EXPECT_EQ(size_t(std::count(test_text.begin(), test_text.end(), '\n')), test);
  EXPECT_THAT(train_text, HasSubstr("Stack the red cube to the green\n"));
  EXPECT_THAT(out_, HasSubstr("stack"));
}

TEST_F(SlvTrain, PrepareWritesADatasetOnceAndKeepsItWhileItsSourceIsUnchanged) {
  DemonstrationSet set;
  set.image_size = 16;
  set.joint_names = {"a", "gripper"};
  set.joint_lower = {-1, 0};
  set.joint_upper = {1, 0.04};
  for (const char* colour : {"red", "blue"}) {
    Demonstration d;
    d.instruction = std::string("Lift the ") + colour + " cube";
    d.episode = {{"task", "lift"}, {"cube", colour}};
    d.joints = Tensor::of({2, 2}, {0, 0.04f, 0.5f, 0});
    d.images = Tensor(Shape{2, 16, 16, 3});
    d.images.data.setConstant(200);
    set.sequences.push_back(d);
  }
  write_demonstrations((dir_ / "demos").string(), set);
  ASSERT_EQ(run("prepare --demonstrations demos --out prepared"), 0) << err_;
  EXPECT_THAT(out_, HasSubstr("prepared 2 sequences, 4 frames"));
  const std::vector<DatasetSequence> prepared = read_dataset((dir_ / "prepared").string());
  ASSERT_EQ(prepared.size(), 2u);
  EXPECT_EQ(prepared[0].images.shape, (Shape{2, 3, 64, 64})) << "resized to the model's input";
  // The bounds it normalised with, for the bundle: the recorded range of joint a (0 .. 0.5)
  // widened by the margin, and the gripper's recorded range, which is its whole range.
  const json stamp = json::parse(read(dir_ / "prepared/prepared_from.json"));
  EXPECT_NEAR(stamp["normalisation"]["joint_min"][0].get<double>(), -0.1, 1e-6);
  EXPECT_NEAR(stamp["normalisation"]["joint_max"][0].get<double>(), 0.6, 1e-6);
  EXPECT_EQ(stamp["normalisation"]["joint_max"][1].get<float>(), 0.04f);
  EXPECT_NEAR(prepared[0].joints.data[2], 0.1 + 0.8 * 0.6 / 0.7, 1e-6) << "0.5 rad of joint a";
  ASSERT_EQ(run("prepare --demonstrations demos --out prepared"), 0) << err_;
  EXPECT_THAT(out_, HasSubstr("is up to date"));
  ASSERT_EQ(run("prepare --demonstrations demos --out prepared --force"), 0) << err_;
  EXPECT_THAT(out_, HasSubstr("prepared 2 sequences"));
}

TEST_F(SlvTrain, FailuresAreOneLineWithExitCode1) {
  fs::create_directories(dir_ / "empty");
  std::ofstream(dir_ / "tokenizer.json") << "{}";
  std::ofstream(dir_ / "rwkv.safetensors") << "x";
  EXPECT_EQ(run("joint --data empty --tokenizer tokenizer.json --rwkv rwkv.safetensors"), 1);
  EXPECT_THAT(err_, HasSubstr("slv-train: error: empty/manifest.json: missing"));
  EXPECT_EQ(std::count(err_.begin(), err_.end(), '\n'), 1);

  EXPECT_EQ(run("lm --corpus no-such-file.txt"), 1);
  EXPECT_THAT(err_, HasSubstr("no-such-file.txt"));
  EXPECT_EQ(run("tokenizer --corpus tokenizer.json --vocab 10"), 1);
  EXPECT_THAT(err_, HasSubstr("--vocab"));
  EXPECT_EQ(std::count(err_.begin(), err_.end(), '\n'), 1);
  EXPECT_EQ(run(""), 1);
}

TEST_F(SlvTrain, HelpShowsEverySubcommandAndTheDefaults) {
  ASSERT_EQ(run("--help"), 0);
  for (const char* sub :
       {"corpus", "prepare", "tokenizer", "lm", "joint", "info", "--threads", "--seed"})
    EXPECT_THAT(out_, HasSubstr(sub));
  // --threads and --seed also work after the subcommand.
  ASSERT_EQ(run("info --threads 1 --seed 2"), 0) << err_;
  ASSERT_EQ(run("joint --help"), 0);
  EXPECT_THAT(out_, HasSubstr("--image-noise"));
  EXPECT_THAT(out_, HasSubstr("0.02"));
  EXPECT_THAT(out_, HasSubstr("lm/rwkv.safetensors"));
}

}  // namespace
}  // namespace slv
