// Traces of in-process episodes with a random model of the default architecture: LocalPolicy
// drives episodes with the server's engine (tracing changes no step; with training SLVs an
// episode runs on its sequence's SLV), `slv-sim trace` writes a well-formed trace.json (every
// step with the LSTM's top layer and the attention of every layer and head) and the frames of
// both cameras, and scripts/report.py turns the traces, a small evaluation folder and the
// training SLVs into the report's PNGs and GIFs; scripts/probe.py reads the cube's position from
// what the traces hold where it is there, and not where it is not; scripts/drift.py measures a
// replay's distance from its demonstration in the model's units.
#include <gmock/gmock.h>
#include <gtest/gtest.h>
#include <unistd.h>

#include <filesystem>
#include <fstream>
#include <map>

#include "exit_status.h"
#include "local_policy.h"
#include "runner.h"
#include "script_python.h"
#include "sim/served_sim_model.h"
#include "trace.h"

namespace slv::sim {
namespace {

namespace fs = std::filesystem;
using json = nlohmann::json;

constexpr int kSteps = 8, kErIterations = 2;

EpisodeSpec spec(Task task) {
  EpisodeSpec s;
  s.goal = {task, CubeColour::Red, task == Task::Stack ? CubeColour::Blue : CubeColour::Red};
  s.layout = layout_at_slots(held_out_arrangements()[7]);
  s.instruction = canonical_instruction(s.goal);
  s.step_limit = kSteps;
  s.id = std::string(task_name(task)) + "-0";
  return s;
}

std::string read(const fs::path& path) {
  std::ifstream in(path, std::ios::binary);
  return {std::istreambuf_iterator<char>(in), {}};
}

// Runs a command line, its output into `log`; the exit status.
int run(const std::string& command, const fs::path& log) {
  return test::exit_status(command + " > " + log.string() + " 2>&1");
}

class Traces : public testing::Test {
 protected:
  // CTest runs each test as a process of its own, in parallel: each needs its own folder.
  static void SetUpTestSuite() {
    dir_ = testing::TempDir() + "/slv_trace_" + std::to_string(getpid());
    fs::remove_all(dir_);
    write_sim_bundle(dir_ / "bundle");
    std::ofstream(dir_ / "spec.json") << episode_specs_json({spec(Task::Lift), spec(Task::Stack)});
    status_ =
        run(std::string(SLV_SIM_EXE) + " trace --model " + (dir_ / "bundle").string() + " --spec " +
                (dir_ / "spec.json").string() + " --out " + (dir_ / "traces").string() +
                " --er-iterations " + std::to_string(kErIterations) + " --video-size 160x120",
            dir_ / "trace.log");
  }
  static void TearDownTestSuite() { fs::remove_all(dir_); }
  void SetUp() override { ASSERT_EQ(status_, 0) << read(dir_ / "trace.log"); }

  static inline fs::path dir_;
  static inline int status_ = -1;
};

TEST_F(Traces, TraceJsonHoldsEveryStepWithTheLstmAndTheAttentionOfEveryLayerAndHead) {
  for (const char* id : {"lift-0", "stack-0"}) {
    SCOPED_TRACE(id);
    const json t = json::parse(read(dir_ / "traces" / id / "trace.json"));
    EXPECT_EQ(t["format"], "slv-trace");
    EXPECT_EQ(t["episode"]["id"], id);
    EXPECT_TRUE(t["success"].is_boolean());
    EXPECT_EQ(t["reach"]["closest_m"].size(), 3u);
    EXPECT_TRUE(t["reach"].contains("first_close"));
    EXPECT_EQ(t["regression"]["slv"].size(), 5u);
    EXPECT_EQ(t["regression"]["er"]["loss"].size(), size_t(kErIterations + 1));
    EXPECT_TRUE(t["regression"]["decoded_instruction"].is_string());
    EXPECT_EQ(t["slv_used"]["source"], "regression");
    EXPECT_EQ(t["slv_used"]["slv"], t["regression"]["slv"]);
    EXPECT_EQ(t["model"]["tokens"], json({"ja", "pt1", "pt2", "pt3", "pt4", "pt5", "pt6"}));
    const int steps = int(t["steps"].size());
    ASSERT_EQ(steps, kSteps);  // random weights do not finish a task early
    for (int i = 0; i < steps; ++i) {
      const json& s = t["steps"][size_t(i)];
      EXPECT_EQ(s["step"], i);
      EXPECT_EQ(s["joints"].size(), 8u);
      EXPECT_EQ(s["joint_targets"].size(), 8u);
      EXPECT_EQ(s["encoded_points"].size(), 6u);
      EXPECT_EQ(s["predicted_points"].size(), 6u);
      EXPECT_EQ(s["lstm_top_h"].size(), 100u);  // the LSTM's hidden size
      ASSERT_EQ(s["attention"].size(), 4u);     // layers
      for (const json& layer : s["attention"]) {
        ASSERT_EQ(layer.size(), 4u);  // heads
        for (const json& head : layer) {
          ASSERT_EQ(head.size(), 7u);
          for (const json& row : head) {
            ASSERT_EQ(row.size(), 7u);
            double total = 0;
            for (const json& p : row) total += p.get<double>();
            EXPECT_NEAR(total, 1.0, 1e-5);
          }
        }
      }
    }
    // The measured joints of step 0 are the robot's home, the targets the model's answer.
    EXPECT_NE(t["steps"][0]["joints"], t["steps"][0]["joint_targets"]);
    // Frames: one per step and the one after the last, from both cameras.
    EXPECT_EQ(t["frames"]["count"], steps + 1);
    EXPECT_EQ(t["frames"]["video_size"], json({160, 120}));
    for (int f = 0; f <= steps; ++f) {
      char name[16];
      std::snprintf(name, sizeof name, "%04d.png", f);
      const Image frame = read_image((dir_ / "traces" / id / "frames" / name).string());
      EXPECT_EQ(frame.width, 64);
      EXPECT_EQ(frame.height, 64);
      const Image video = read_image((dir_ / "traces" / id / "video" / name).string());
      EXPECT_EQ(video.width, 160);
      EXPECT_EQ(video.height, 120);
    }
    EXPECT_FALSE(fs::exists(dir_ / "traces" / id / "frames" / "0009.png"));
  }
}

TEST_F(Traces, LocalPolicyStepsTheSameWithAndWithoutTracingAndWithoutRegression) {
  Scene scene;
  Renderer renderer(scene.model());
  LocalPolicyOptions options;
  options.er_iterations = 0;
  LocalPolicy plain((dir_ / "bundle").string(), options);
  options.trace = true;
  LocalPolicy traced((dir_ / "bundle").string(), options);
  const EpisodeResult a = run_episode(scene, renderer, plain, spec(Task::Roll));
  const EpisodeResult b = run_episode(scene, renderer, traced, spec(Task::Roll));
  EXPECT_EQ(a.joints, b.joints);
  EXPECT_TRUE(plain.steps().empty());
  ASSERT_EQ(traced.steps().size(), size_t(kSteps));
  EXPECT_EQ(traced.steps()[3].joints, b.joints[3]);
  // No regression: the SLV stays zero and the loss is reported once, at zero.
  const json report = plain.report();
  EXPECT_EQ(report["regression"]["slv"], json(std::vector<float>(5, 0.0f)));
  EXPECT_EQ(report["regression"]["er"]["loss"].size(), 1u);
  EXPECT_EQ(report["step_ms"]["steps"], kSteps);
}

TEST_F(Traces, TrainingSlvsRunAnEpisodeOnItsSequencesSlv) {
  const fs::path bundle = dir_ / "bundle_with_slvs";
  fs::remove_all(bundle);
  fs::copy(dir_ / "bundle", bundle, fs::copy_options::recursive);
  const std::vector<float> slv = {0.3f, -0.2f, 0.1f, 0.0f, 0.25f};
  std::ofstream(bundle / "training_slvs.json")
      << json({{"format", "slv-training-slvs"},
               {"version", 1},
               {"sequences", {{{"id", "lift-0"}, {"task", "lift"}, {"slv", slv}}}}});
  Scene scene;
  Renderer renderer(scene.model());
  LocalPolicyOptions options;
  options.er_iterations = 0;
  LocalPolicy plain(bundle.string(), options);
  options.training_slvs = true;
  LocalPolicy given(bundle.string(), options);
  const EpisodeResult a = run_episode(scene, renderer, plain, spec(Task::Lift));
  const EpisodeResult b = run_episode(scene, renderer, given, spec(Task::Lift));
  EXPECT_EQ(given.episode_slv(), slv);
  EXPECT_EQ(plain.episode_slv(), std::vector<float>(5, 0.0f));
  EXPECT_NE(a.joints, b.joints) << "the SLV changes the motion";
  EXPECT_THAT([&] { run_episode(scene, renderer, given, spec(Task::Roll)); },
              testing::ThrowsMessage<std::invalid_argument>(
                  testing::HasSubstr("\"roll-0\" names no training sequence")));
}

TEST_F(Traces, ABadVideoSizeOrBundleIsAClearError) {
  const std::string trace = std::string(SLV_SIM_EXE) + " trace --spec " +
                            (dir_ / "spec.json").string() + " --out " + (dir_ / "bad").string();
  EXPECT_EQ(run(trace + " --model " + (dir_ / "bundle").string() + " --video-size 160", dir_ / "a"),
            1);
  EXPECT_NE(read(dir_ / "a").find("--video-size must be WIDTHxHEIGHT"), std::string::npos)
      << read(dir_ / "a");
  EXPECT_EQ(run(trace + " --model " + (dir_ / "missing").string(), dir_ / "b"), 1);
  EXPECT_NE(read(dir_ / "b").find("missing"), std::string::npos) << read(dir_ / "b");
}

// ---- scripts/report.py --------------------------------------------------------------------

using test::has_plotting;
using test::python;

// An evaluation folder as `slv-sim eval` writes it: episodes/er/<id>.json, one with the fields
// of the evaluation (slv, er_loss) and one with only the policy's report, as `slv-sim run` has.
void write_evaluation(const fs::path& dir) {
  fs::create_directories(dir / "episodes" / "er");
  fs::create_directories(dir / "episodes" / "no-er");
  const std::vector<std::pair<Task, std::vector<float>>> found = {
      {Task::Lift, {0.5f, 0.1f, -0.2f, 0.0f, 0.3f}},
      {Task::Roll, {-0.4f, 0.2f, 0.1f, 0.2f, -0.1f}},
      {Task::Stack, {0.1f, -0.5f, 0.3f, -0.2f, 0.0f}}};
  for (size_t i = 0; i < found.size(); ++i) {
    const EpisodeSpec s = spec(found[i].first);
    const std::vector<float> losses = {2.0f, 1.5f, 1.1f, 0.9f};
    json result = {{"episode", episode_spec_json(s)}, {"success", i != 1}, {"steps", 40}};
    if (i == 0) {
      result["slv"] = found[i].second;
      result["er_loss"] = losses;
      result["condition"] = "er";
    } else {
      result["policy"] = {{"regression", {{"slv", found[i].second}, {"er", {{"loss", losses}}}}}};
    }
    std::ofstream(dir / "episodes" / "er" / (s.id + ".json")) << result.dump(1);
  }
}

void write_training_slvs(const fs::path& bundle) {
  json sequences = json::array();
  int n = 0;
  for (const char* task : {"lift", "roll", "stack"}) {
    for (const char* cube : {"red", "green", "blue"}) {
      const float t = float(n++);
      sequences.push_back({{"id", std::string(task) + "-" + std::to_string(n)},
                           {"task", task},
                           {"cube", cube},
                           {"base", std::string(task) == "stack" ? "green" : ""},
                           {"instruction", "a sentence"},
                           {"slv", {0.1f * t, -0.05f * t, 0.3f, 0.02f * t * t, 0.01f}}});
    }
  }
  std::ofstream(bundle / "training_slvs.json")
      << json({{"format", "slv-training-slvs"}, {"version", 1}, {"sequences", sequences}});
}

std::string report_command(const fs::path& dir, const fs::path& eval, const fs::path& out) {
  return python() + " " + SLV_SOURCE_DIR + "/scripts/report.py --model " +
         (dir / "bundle").string() + " --eval " + eval.string() + " --trace " +
         (dir / "traces").string() + " --out " + out.string();
}

TEST_F(Traces, TheReportWritesEveryFigureAsAPngAndAGifPerEpisode) {
  ASSERT_TRUE(has_plotting(dir_ / "py.log"))
      << "python3-matplotlib (with python3-numpy, python3-pil) is not installed for " << python()
      << ": scripts/install-deps.sh installs it";
  write_evaluation(dir_ / "eval");
  write_training_slvs(dir_ / "bundle");
  const fs::path out = dir_ / "report";
  ASSERT_EQ(run(report_command(dir_, dir_ / "eval", out), dir_ / "report.log"), 0)
      << read(dir_ / "report.log");
  for (const char* png :
       {"fig5_frames.png", "fig8_lstm_pca.png", "fig9_slv_pca.png", "fig10_attention.png"}) {
    const std::string bytes = read(out / png);
    EXPECT_GT(bytes.size(), 1000u) << png;
    EXPECT_EQ(bytes.substr(0, 8), "\x89PNG\r\n\x1a\n") << png;
  }
  for (const char* gif : {"episode_lift-0.gif", "episode_stack-0.gif"})
    EXPECT_EQ(read(out / gif).substr(0, 6), "GIF89a") << gif;
  // The same inputs give the same images.
  ASSERT_EQ(run(report_command(dir_, dir_ / "eval", dir_ / "again"), dir_ / "r2.log"), 0)
      << read(dir_ / "r2.log");
  for (const char* png : {"fig9_slv_pca.png", "fig10_attention.png"})
    EXPECT_EQ(read(out / png), read(dir_ / "again" / png)) << png;
}

TEST_F(Traces, TheReportsGifsCanKeepEveryNthFrame) {
  ASSERT_TRUE(has_plotting(dir_ / "py.log"))
      << "python3-matplotlib is not installed for " << python();
  write_evaluation(dir_ / "eval");
  const std::string all = report_command(dir_, dir_ / "eval", dir_ / "all");
  const std::string third = report_command(dir_, dir_ / "eval", dir_ / "third") + " --gif-every 3";
  ASSERT_EQ(run(all, dir_ / "all.log"), 0) << read(dir_ / "all.log");
  ASSERT_EQ(run(third, dir_ / "third.log"), 0) << read(dir_ / "third.log");
  // Frames 0, 3, 6, ...: a third of them, rounded up.
  const std::string frames_check =
      python() +
      " -c 'import sys; from PIL import Image; a, b = (Image.open(p).n_frames for p in "
      "sys.argv[1:]); print(a, b); sys.exit(0 if a > 3 and b == -(-a // 3) else 1)' " +
      (dir_ / "all" / "episode_lift-0.gif").string() + " " +
      (dir_ / "third" / "episode_lift-0.gif").string();
  EXPECT_EQ(run(frames_check, dir_ / "frames.log"), 0) << read(dir_ / "frames.log");
  EXPECT_NE(
      run(report_command(dir_, dir_ / "eval", dir_ / "none") + " --gif-every 0", dir_ / "zero.log"),
      0);
  EXPECT_NE(read(dir_ / "zero.log").find("--gif-every must be at least 1"), std::string::npos)
      << read(dir_ / "zero.log");
}

TEST_F(Traces, TheReportNamesAMissingOrMalformedInput) {
  ASSERT_TRUE(has_plotting(dir_ / "py.log"))
      << "python3-matplotlib is not installed for " << python();
  fs::create_directories(dir_ / "empty_eval");
  EXPECT_NE(run(report_command(dir_, dir_ / "nowhere", dir_ / "r"), dir_ / "m.log"), 0);
  EXPECT_NE(read(dir_ / "m.log").find("nowhere"), std::string::npos) << read(dir_ / "m.log");
  EXPECT_EQ(read(dir_ / "m.log").find("Traceback"), std::string::npos) << read(dir_ / "m.log");
  std::ofstream(dir_ / "bundle" / "training_slvs.json") << "{\"format\": \"something else\"}";
  EXPECT_NE(run(report_command(dir_, dir_ / "empty_eval", dir_ / "r"), dir_ / "n.log"), 0);
  EXPECT_NE(read(dir_ / "n.log").find("training_slvs.json"), std::string::npos)
      << read(dir_ / "n.log");
  EXPECT_EQ(read(dir_ / "n.log").find("Traceback"), std::string::npos) << read(dir_ / "n.log");
}

// ---- scripts/probe.py ---------------------------------------------------------------------

// Copies of the Lift trace with the red cube at 40 depths and sides: the LSTM state after step 0
// is a linear function of the position (and otherwise constant), the state after step 2 and the
// moves are noise.
void write_probe_traces(const fs::path& traces, const fs::path& out) {
  const json lift = json::parse(read(traces / "lift-0" / "trace.json"));
  uint64_t seed = 12345;
  const auto noise = [&] {  // deterministic, in [-1, 1)
    seed = seed * 6364136223846793005ULL + 1442695040888963407ULL;
    return double(seed >> 11) / double(1ULL << 52) - 1.0;
  };
  for (int i = 0; i < 40; ++i) {
    json t = lift;
    const double x = 0.40 + 0.005 * i, y = 0.15 * noise();
    t["episode"]["cube"] = "red";
    t["episode"]["layout"]["red"] = {x, y, 0.02};
    for (int k : {0, 2}) {
      json& step = t["steps"][size_t(k)];
      std::vector<double> h(step["lstm_top_h"].size(), 0.5);
      if (k == 0) h[0] = 3 * x, h[1] = -2 * y;
      if (k == 2)
        for (double& v : h) v = noise();
      step["lstm_top_h"] = h;
      std::vector<double> targets = step["joints"];
      for (int j = 0; j < kArmJoints; ++j) targets[size_t(j)] += 0.1 * noise();
      step["joint_targets"] = targets;
    }
    const fs::path dir = out / ("lift-" + std::to_string(100 + i));
    fs::create_directories(dir);
    std::ofstream(dir / "trace.json") << t.dump();
  }
}

std::string probe_command(const fs::path& traces) {
  return python() + " " + SLV_SOURCE_DIR + "/scripts/probe.py --trace " + traces.string();
}

TEST_F(Traces, TheProbeReadsThePositionFromWhereItIsAndNotFromWhereItIsNot) {
  ASSERT_TRUE(has_plotting(dir_ / "py.log")) << "python3-numpy is not installed for " << python();
  write_probe_traces(dir_ / "traces", dir_ / "probe");
  const fs::path rows = dir_ / "probe.json";
  ASSERT_EQ(run(probe_command(dir_ / "probe") + " --steps 2,0 --json " + rows.string(),
                dir_ / "probe.log"),
            0)
      << read(dir_ / "probe.log");
  EXPECT_NE(read(dir_ / "probe.log").find("| LSTM top state after step 0 | "), std::string::npos)
      << read(dir_ / "probe.log");
  const json found = json::parse(read(rows));
  EXPECT_EQ(found["fitted_on"], 30);
  EXPECT_EQ(found["scored_on"], 10);
  std::map<std::string, json> by_name;
  for (const json& r : found["rows"]) by_name[r["read_from"]] = r;
  ASSERT_EQ(by_name.size(), 5u) << found.dump(1);  // the points, a state and a move per step
  const json& held = by_name["LSTM top state after step 0"];
  EXPECT_GT(held["r2_depth_x"].get<double>(), 0.99);
  EXPECT_GT(held["r2_side_y"].get<double>(), 0.99);
  for (const char* name :
       {"LSTM top state after step 2", "move commanded at step 0", "move commanded at step 2"}) {
    EXPECT_LT(by_name[name]["r2_depth_x"].get<double>(), 0.5) << name;
    EXPECT_LT(by_name[name]["r2_side_y"].get<double>(), 0.5) << name;
  }
  EXPECT_EQ(by_name["move commanded at step 0"]["dimensions"], kArmJoints);
}

TEST_F(Traces, TheProbeNamesStepsTheTracesDoNotHaveAndTooFewTraces) {
  ASSERT_TRUE(has_plotting(dir_ / "py.log")) << "python3-numpy is not installed for " << python();
  EXPECT_NE(run(probe_command(dir_ / "traces") + " --steps 0", dir_ / "few.log"), 0);
  EXPECT_NE(read(dir_ / "few.log").find("too few to fit or to score"), std::string::npos)
      << read(dir_ / "few.log");
  EXPECT_NE(run(probe_command(dir_ / "traces") + " --steps 0," + std::to_string(kSteps),
                dir_ / "late.log"),
            0);
  EXPECT_NE(read(dir_ / "late.log").find("fewer than step " + std::to_string(kSteps) + " needs"),
            std::string::npos)
      << read(dir_ / "late.log");
  EXPECT_NE(run(probe_command(dir_ / "traces") + " --steps 0,x", dir_ / "bad.log"), 0);
  EXPECT_NE(read(dir_ / "bad.log").find("not a comma-separated list"), std::string::npos);
  for (const char* log : {"few.log", "late.log", "bad.log"})
    EXPECT_EQ(read(dir_ / log).find("Traceback"), std::string::npos) << read(dir_ / log);
}

// ---- scripts/drift.py ---------------------------------------------------------------------

// A sequence file of slv-sim collect holding only `joints` ([rows][8] float32, a safetensors file).
void write_demonstration(const fs::path& path, const std::vector<std::vector<float>>& joints) {
  std::vector<float> flat;
  for (const auto& row : joints) flat.insert(flat.end(), row.begin(), row.end());
  const std::string header = json{{"joints",
                                   {{"dtype", "F32"},
                                    {"shape", {joints.size(), joints[0].size()}},
                                    {"data_offsets", {0, flat.size() * sizeof(float)}}}}}
                                 .dump();
  const uint64_t size = header.size();  // little-endian on every machine this builds for
  std::ofstream out(path, std::ios::binary);
  out.write(reinterpret_cast<const char*>(&size), sizeof size).write(header.data(), long(size));
  out.write(reinterpret_cast<const char*>(flat.data()), long(flat.size() * sizeof(float)));
}

std::string drift_command(const fs::path& dir, const fs::path& demonstrations) {
  return python() + " " + SLV_SOURCE_DIR + "/scripts/drift.py --trace " +
         (dir / "traces").string() + " --model " + (dir / "bundle").string() +
         " --demonstrations " + demonstrations.string();
}

// The Lift trace's own measured joints as its demonstration, with the model's first target as
// the posture of step 1 and joint 3 moved by 0.2 rad at step 5: the drift is 0 at step 2, 0 for
// the first target and the normalised 0.2 rad at step 5; the Stack trace has no sequence file.
TEST_F(Traces, DriftIsTheDistanceFromTheDemonstrationInTheModelsUnits) {
  ASSERT_TRUE(has_plotting(dir_ / "py.log")) << "python3-numpy is not installed for " << python();
  const json t = json::parse(read(dir_ / "traces" / "lift-0" / "trace.json"));
  std::vector<std::vector<float>> joints;
  for (const json& s : t["steps"]) joints.push_back(s["joints"].get<std::vector<float>>());
  joints[1] = t["steps"][0]["joint_targets"].get<std::vector<float>>();
  joints[5][3] += 0.2f;
  fs::create_directories(dir_ / "demos");
  write_demonstration(dir_ / "demos" / "lift-0.safetensors", joints);
  const fs::path rows = dir_ / "drift.json";
  ASSERT_EQ(run(drift_command(dir_, dir_ / "demos") + " --steps 2,5,30 --json " + rows.string(),
                dir_ / "drift.log"),
            0)
      << read(dir_ / "drift.log");
  EXPECT_NE(read(dir_ / "drift.log").find("| lift-0 |"), std::string::npos)
      << read(dir_ / "drift.log");
  const json found = json::parse(read(rows))["rows"];
  ASSERT_EQ(found.size(), 1u) << found.dump(1);  // stack-0 replays no sequence
  const json n = json::parse(read(dir_ / "bundle" / "config.json"))["normalisation"];
  const double unit = (n["high"].get<double>() - n["low"].get<double>()) /
                      (n["joint_max"][3].get<double>() - n["joint_min"][3].get<double>());
  EXPECT_NEAR(found[0]["first_target"].get<double>(), 0.0, 1e-6);
  EXPECT_NEAR(found[0]["steps"]["2"].get<double>(), 0.0, 1e-6);
  EXPECT_NEAR(found[0]["steps"]["5"].get<double>(), 0.2 * unit, 1e-5);
  EXPECT_FALSE(found[0]["steps"].contains("30"));  // past the trace's end
}

TEST_F(Traces, DriftNamesAFolderWithoutTheTracedSequencesAndABrokenSequenceFile) {
  ASSERT_TRUE(has_plotting(dir_ / "py.log")) << "python3-numpy is not installed for " << python();
  fs::create_directories(dir_ / "no_demos");
  EXPECT_NE(run(drift_command(dir_, dir_ / "no_demos"), dir_ / "none.log"), 0);
  EXPECT_NE(read(dir_ / "none.log").find("no traced episode's id names"), std::string::npos)
      << read(dir_ / "none.log");
  fs::create_directories(dir_ / "cut_demos");
  write_demonstration(dir_ / "cut_demos" / "lift-0.safetensors",
                      std::vector<std::vector<float>>(kSteps, std::vector<float>(8, 0.f)));
  fs::resize_file(dir_ / "cut_demos" / "lift-0.safetensors",
                  fs::file_size(dir_ / "cut_demos" / "lift-0.safetensors") - 4);
  EXPECT_NE(run(drift_command(dir_, dir_ / "cut_demos"), dir_ / "cut.log"), 0);
  EXPECT_NE(read(dir_ / "cut.log").find("the file ends inside the joints"), std::string::npos)
      << read(dir_ / "cut.log");
  for (const char* log : {"none.log", "cut.log"})
    EXPECT_EQ(read(dir_ / log).find("Traceback"), std::string::npos) << read(dir_ / log);
}

}  // namespace
}  // namespace slv::sim
