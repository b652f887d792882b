// The evaluation's run: with a stand-in policy, a failing episode is recorded as an error and the
// rest run on, a server gone stops it, and --resume keeps what fits; then `slv-sim eval` end to
// end against the real slv-server with a random model of the default architecture (one episode
// per cell, a short step limit), and against no server at all.
#include <gtest/gtest.h>
#include <unistd.h>

#include <algorithm>
#include <filesystem>
#include <set>
#include <sstream>

#include "evaluation.h"
#include "exit_status.h"
#include "http_policy.h"
#include "sim/result_files.h"
#include "sim/served_sim_model.h"
// Last: httplib.h pulls in <resolv.h>, whose `_res` macro breaks Eigen headers parsed after it.
#include "server/server_process.h"

namespace slv::sim {
namespace {

namespace fs = std::filesystem;
using json = nlohmann::json;

// Holds the arm still; fails the episode named `failing` with `status` when it starts.
class StandIn : public Policy {
 public:
  StandIn(std::string failing, int status, int* begun)
      : failing_(std::move(failing)), status_(status), begun_(begun) {}
  void begin(const EpisodeSpec& spec, const Observation&) override {
    ++*begun_;
    if (spec.id == failing_)
      throw HttpPolicyError("/v1/sessions: " + std::to_string(status_) + " invalid_field: no",
                            status_);
  }
  Joints act(const Observation& now) override { return now.joints; }

 private:
  std::string failing_;
  int status_;
  int* begun_;
};

class EvaluationRun : public testing::Test {
 protected:
  void SetUp() override {
    dir_ = testing::TempDir() + "/slv_evaluation_run_" + std::to_string(getpid());
    fs::remove_all(dir_);
    episodes_ = table_ii_episodes({0, 1, 3});
    episodes_.resize(3);  // lift-case1-00, lift-case2-00, roll-case1-00
    options_.out = dir_;
  }
  void TearDown() override { fs::remove_all(dir_); }
  EvalReport run(const std::string& failing, int status) {
    std::ostringstream progress;
    const EvalReport r = run_evaluation(
        episodes_, options_, scene_, renderer_,
        [&](const Condition&) { return std::make_unique<StandIn>(failing, status, &begun_); },
        progress);
    progress_ = progress.str();
    return r;
  }

  std::string dir_;
  std::vector<EpisodeSpec> episodes_;
  EvalOptions options_;
  Scene scene_;
  Renderer renderer_{scene_.model()};
  int begun_ = 0;
  std::string progress_;
};

TEST_F(EvaluationRun, AFailingEpisodeIsAnErrorAndTheRestRunOn) {
  const EvalReport r = run("lift-case2-00", 400);
  EXPECT_EQ(r.ran, 6);
  EXPECT_EQ(begun_, 6);
  ASSERT_EQ(r.outcomes.size(), 6u);
  for (const EpisodeOutcome& o : r.outcomes) {
    EXPECT_FALSE(o.success);  // a still arm does nothing
    const char* cause = o.id == "lift-case2-00" ? "error"
                        : o.task == Task::Lift  ? "not_grasped"
                                                : "not_tipped";
    EXPECT_EQ(o.cause, cause) << o.id;
  }
  const json error = read_json(fs::path(dir_) / "episodes/er/lift-case2-00.json");
  EXPECT_EQ(error["error"], "/v1/sessions: 400 invalid_field: no");
  EXPECT_EQ(error["success"], false);
  EXPECT_EQ(read_json(fs::path(dir_) / "spec.json")["episodes"].size(), 3u);
  EXPECT_EQ(read_json(fs::path(dir_) / "summary.json")["episodes"], 6);
  EXPECT_EQ(read_text(fs::path(dir_) / "table.md"), r.table);
  EXPECT_NE(progress_.find("[4/6] er lift-case2-00: error (/v1/sessions: 400"), std::string::npos)
      << progress_;
  EXPECT_NE(progress_.find("[6/6] er roll-case1-00: failure (not_tipped) after 3 steps ("),
            std::string::npos)
      << progress_;
  EXPECT_NE(progress_.find(", ETA 0:00)"), std::string::npos) << progress_;
}

TEST_F(EvaluationRun, AServerGoneStopsTheEvaluation) {
  EXPECT_THROW(run("lift-case2-00", 0), HttpPolicyError);
  EXPECT_EQ(begun_, 3);  // lift-case1-00 under no-er and er, then lift-case2-00 stops it
  EXPECT_THROW(run("lift-case1-00", 503), HttpPolicyError);
}

TEST_F(EvaluationRun, ResumeKeepsTheResultsThatFitTheEpisodeAndCondition) {
  run("lift-case2-00", 400);
  begun_ = 0;
  options_.resume = true;
  episodes_[2].instruction = "Overturn the red cube";  // another episode under the same id
  const EvalReport r = run("", 400);
  EXPECT_EQ(r.kept, 2);  // lift-case1-00 under both; the errors and the changed episode run again
  EXPECT_EQ(r.ran, 4);
  EXPECT_EQ(begun_, 4);
  EXPECT_NE(progress_.find("kept 2 of 6 results from an earlier run"), std::string::npos);
  EXPECT_EQ(r.summary["episodes"], 6);
  for (const EpisodeOutcome& o : r.outcomes) EXPECT_NE(o.cause, "error") << o.id;

  options_.conditions = parse_conditions("er", 5);  // other iterations: nothing fits
  EXPECT_EQ(run("", 400).kept, 0);
}

// `slv-sim eval` against the real server.
class EvaluationCli : public testing::Test {
 protected:
  static void SetUpTestSuite() {
    // CTest runs each test as a process of its own, in parallel: each needs its own folder.
    dir_ = testing::TempDir() + "/slv_evaluation_cli_" + std::to_string(getpid());
    fs::remove_all(dir_);
    write_sim_bundle(dir_ + "/bundle", 3);
    server_ = std::make_unique<server::ServerProcess>(dir_ + "/bundle", dir_ + "/server.log");
    ASSERT_TRUE(server_->wait_ready());
  }
  static void TearDownTestSuite() {
    server_.reset();
    fs::remove_all(dir_);
  }
  // Runs slv-sim with `args`; the exit status, stdout and stderr.
  static int slv_sim(const std::string& args, std::string* out, std::string* err) {
    const std::string command = std::string(SLV_SIM_EXE) + " " + args + " > " + dir_ +
                                "/stdout.txt 2> " + dir_ + "/stderr.txt";
    const int status = test::exit_status(command);
    *out = read_text(dir_ + "/stdout.txt");
    *err = read_text(dir_ + "/stderr.txt");
    return status;
  }
  static std::string url() { return "http://127.0.0.1:" + std::to_string(server_->port()); }

  static inline std::string dir_;
  static inline std::unique_ptr<server::ServerProcess> server_;
};

TEST_F(EvaluationCli, TableIiThroughTheServer) {
  const fs::path out = dir_ + "/eval";
  std::string stdout_text, stderr_text;
  const std::string args = "eval --server " + url() + " --out " + out.string() +
                           " --episodes 1 --step-limit 20 --seed 5";
  ASSERT_EQ(slv_sim(args, &stdout_text, &stderr_text), 0) << stderr_text;

  EXPECT_EQ(read_json(out / "spec.json")["episodes"].size(), 6u);
  std::set<std::string> ids;
  for (const char* condition : {"no-er", "er"}) {
    int files = 0;
    for (const fs::directory_entry& f : fs::directory_iterator(out / "episodes" / condition)) {
      const json r = read_json(f.path());
      ++files;
      ids.insert(r["episode"]["id"].get<std::string>());
      EXPECT_EQ(r["condition"], condition);
      EXPECT_TRUE(r["instruction"]["decoded"].is_string()) << f.path();
      EXPECT_TRUE(r["model_version"].is_string()) << f.path();
      EXPECT_FALSE(r.contains("error")) << r["error"];
      EXPECT_EQ(r["steps"], 20);  // no success to end it early
      EXPECT_EQ(r["episode"]["step_limit"], 20);
      ASSERT_TRUE(r["slv"].is_array());
      if (std::string(condition) == "no-er") {
        for (const json& v : r["slv"]) EXPECT_EQ(v.get<double>(), 0.0) << f.path();
        EXPECT_EQ(r["er_iterations"], 0);
        EXPECT_EQ(r["er_loss"].size(), 1u);
      } else {
        EXPECT_GT(r["slv_norm"].get<double>(), 0.0) << f.path();
        EXPECT_EQ(r["er_iterations"], 3);  // the bundle's default
        EXPECT_EQ(r["er_loss"].size(), 4u);
      }
    }
    EXPECT_EQ(files, 6) << condition;
  }
  EXPECT_EQ(ids, (std::set<std::string>{"lift-case1-00", "lift-case2-00", "roll-case1-00",
                                        "roll-case2-00", "stack-case1-00", "stack-case2-00"}));

  const json summary = read_json(out / "summary.json");
  EXPECT_EQ(summary["cells"].size(), 12u);
  for (const json& cell : summary["cells"]) EXPECT_EQ(cell["episodes"], 1);
  EXPECT_EQ(summary["server"], url());
  EXPECT_EQ(summary["model_versions"].size(), 1u);
  EXPECT_EQ(stdout_text, read_text(out / "table.md"));
  EXPECT_NE(stdout_text.find("| Lift | 0/1 (0 %) | 0/1 (0 %) |"), std::string::npos)
      << stdout_text;  // a random model in 20 steps
  EXPECT_NE(stderr_text.find("[12/12] er stack-case2-00: "), std::string::npos) << stderr_text;

  // Resumed, nothing is left to run.
  ASSERT_EQ(slv_sim(args + " --resume", &stdout_text, &stderr_text), 0) << stderr_text;
  EXPECT_NE(stderr_text.find("kept 12 of 12"), std::string::npos) << stderr_text;
  EXPECT_EQ(stdout_text, read_text(out / "table.md"));
}

TEST_F(EvaluationCli, AServerThatIsNotThereIsAOneLineError) {
  std::string stdout_text, stderr_text;
  EXPECT_EQ(slv_sim("eval --server http://127.0.0.1:1 --out " + dir_ + "/none --episodes 1",
                    &stdout_text, &stderr_text),
            1);
  EXPECT_EQ(std::count(stderr_text.begin(), stderr_text.end(), '\n'), 1) << stderr_text;
  EXPECT_EQ(stderr_text.rfind("slv-sim: /v2/health/ready: ", 0), 0u) << stderr_text;
  EXPECT_NE(stderr_text.find("127.0.0.1:1"), std::string::npos) << stderr_text;
  EXPECT_FALSE(fs::exists(dir_ + "/none"));
}

}  // namespace
}  // namespace slv::sim
