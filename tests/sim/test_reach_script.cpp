// scripts/reach.py: where the hand closed against the named cube, from hand-made result files of
// slv-sim eval and slv-sim trace whose hand places are known, so the slope, the correlations and
// the row choice it prints have exact expected values; malformed results, a malformed spec.json
// and a bad --rows are clear errors.
#include <gtest/gtest.h>
#include <unistd.h>

#include <filesystem>
#include <fstream>
#include <nlohmann/json.hpp>
#include <string>

#include "exit_status.h"
#include "script_python.h"

namespace {

namespace fs = std::filesystem;
using json = nlohmann::json;

std::string read(const fs::path& path) {
  std::ifstream in(path, std::ios::binary);
  return {std::istreambuf_iterator<char>(in), {}};
}

// One episode's result with the fields reach.py reads, as slv-sim eval writes them (runner.cpp's
// result_json; a trace.json has the same without `case`): Lift of the red cube at `cube`, the
// other two elsewhere; the hand at `hand` when told to close (no close without one).
json result(const std::string& id, double cube_x, double cube_y, const json& hand, bool success) {
  const json layout = {
      {"red", {cube_x, cube_y, 0.0}}, {"green", {0.45, 0.15, 0.0}}, {"blue", {0.57, -0.15, 0.0}}};
  json close = nullptr;
  if (hand.is_array()) {
    json offsets;
    for (const auto& [colour, place] : layout.items())
      offsets[colour] = {hand[0].get<double>() - place[0].get<double>(),
                         hand[1].get<double>() - place[1].get<double>(), 0.02};
    close = {{"step", 30}, {"tcp_offset_m", offsets}};
  }
  return {{"episode", {{"id", id}, {"task", "lift"}, {"cube", "red"}, {"layout", layout}}},
          {"case", "case1"},
          {"success", success},
          {"reach", {{"closest_m", {{"red", 0.01}}}, {"first_close", close}}}};
}

void write(const fs::path& path, const json& value) {
  fs::create_directories(path.parent_path());
  std::ofstream(path) << value.dump(1);
}

class ReachScript : public testing::Test {
 protected:
  void SetUp() override {
    dir_ = testing::TempDir() + "/slv_reach_" + std::to_string(getpid());
    fs::remove_all(dir_);
    fs::create_directories(dir_);
    ASSERT_TRUE(slv::test::has_plotting(dir_ / "py.log"))
        << "python3-numpy or python3-matplotlib is not installed for " << slv::test::python()
        << " (scripts/install-deps.sh): " << read(dir_ / "py.log");
  }
  void TearDown() override { fs::remove_all(dir_); }

  // reach.py's exit status, its output in out.log.
  int reach(const std::string& arguments) {
    return slv::test::exit_status(slv::test::python() + " " + SLV_SOURCE_DIR +
                                  "/scripts/reach.py " + arguments + " > " +
                                  (dir_ / "out.log").string() + " 2>&1");
  }
  std::string log() const { return read(dir_ / "out.log"); }

  fs::path dir_;
};

// With ER the hand goes half of the way to each cube's depth from 0.51 (slope 0.5, correlation
// 1), one episode never closes and a stale file outside spec.json is not counted; without ER the
// hand closes at x = 0.50 whatever the cube's depth (slope 0), nearer the 0.45 row every time.
TEST_F(ReachScript, TheDepthSlopeAndTheRowChoiceAreTheHandsAgainstTheCubes) {
  const fs::path eval = dir_ / "eval";
  const double depths[] = {0.45, 0.57, 0.40, 0.62};
  const double sides[] = {-0.15, 0.0, 0.1, 0.15};
  json spec = {{"episodes", json::array()}};
  for (int i = 0; i < 4; ++i) {
    const std::string id = "lift-case1-0" + std::to_string(i);
    spec["episodes"].push_back({{"id", id}});
    const double x = depths[i], y = sides[i];
    write(eval / "episodes" / "er" / (id + ".json"),
          result(id, x, y, {0.51 + 0.5 * (x - 0.51), y + 0.01}, i == 0));
    write(eval / "episodes" / "no-er" / (id + ".json"), result(id, x, y, {0.50, y}, false));
  }
  spec["episodes"].push_back({{"id", "lift-case1-04"}});
  write(eval / "episodes" / "er" / "lift-case1-04.json",
        result("lift-case1-04", 0.5, 0.0, nullptr, false));
  write(eval / "episodes" / "er" / "stale.json",
        result("stale", 0.45, 0.0, {0.9, 0.9}, false));  // in --failures if counted
  write(eval / "spec.json", spec);

  ASSERT_EQ(reach(eval.string() + " --failures --json " + (dir_ / "rows.json").string()), 0)
      << log();
  const json rows = json::parse(read(dir_ / "rows.json"))["rows"];
  ASSERT_EQ(rows.size(), 2u) << rows.dump(1);
  const json& er = rows[0]["condition"] == "er" ? rows[0] : rows[1];
  const json& no_er = rows[0]["condition"] == "er" ? rows[1] : rows[0];
  EXPECT_EQ(er["episodes"], 5);
  EXPECT_EQ(er["done"], 1);
  EXPECT_EQ(er["closed"], 4);
  EXPECT_NEAR(er["depth_slope"].get<double>(), 0.5, 1e-9);
  EXPECT_NEAR(er["depth_correlation"].get<double>(), 1.0, 1e-9);
  EXPECT_NEAR(er["side_correlation"].get<double>(), 1.0, 1e-9);
  EXPECT_NEAR(er["hand_x_median"].get<double>(), 0.51, 1e-9);  // of 0.455, 0.48, 0.54, 0.565
  EXPECT_EQ(er["on_a_row"], 2);                                // the cubes at 0.45 and 0.57
  EXPECT_EQ(er["right_row"], 2);
  EXPECT_NEAR(no_er["depth_slope"].get<double>(), 0.0, 1e-9);
  EXPECT_TRUE(no_er["depth_correlation"].is_null());  // the hand's depth does not vary
  EXPECT_EQ(no_er["right_row"], 1);
  EXPECT_NE(log().find("| no-er | lift-case1-01 | (0.570, 0.000) | (0.500, 0.000) |"),
            std::string::npos)
      << log();
  EXPECT_EQ(log().find("stale"), std::string::npos) << log();
  EXPECT_NE(log().find("| er | lift-case1-01 |"), std::string::npos) << log();
}

// A trace folder: one row per task, the closes of its trace.json files.
TEST_F(ReachScript, ATraceFolderGivesOneRowPerTask) {
  json done = result("seq_000", 0.45, 0.0, {0.47, 0.0}, true);
  json failed = result("seq_001", 0.57, 0.15, nullptr, false);
  done.erase("case");
  failed.erase("case");
  write(dir_ / "traces" / "seq_000" / "trace.json", done);
  write(dir_ / "traces" / "seq_001" / "trace.json", failed);
  ASSERT_EQ(reach((dir_ / "traces").string() + " --json " + (dir_ / "rows.json").string()), 0)
      << log();
  const json rows = json::parse(read(dir_ / "rows.json"))["rows"];
  ASSERT_EQ(rows.size(), 1u) << rows.dump(1);
  EXPECT_EQ(rows[0]["condition"], "trace");
  EXPECT_EQ(rows[0]["episodes"], 2);
  EXPECT_EQ(rows[0]["closed"], 1);
  EXPECT_TRUE(rows[0]["depth_slope"].is_null());  // a line needs three closes
  EXPECT_NEAR(rows[0]["hand_x_median"].get<double>(), 0.47, 1e-9);
}

TEST_F(ReachScript, MalformedResultsAndABadRowsListAreClearErrors) {
  json old = result("lift-0", 0.45, 0.0, {0.45, 0.0}, true);
  old.erase("reach");
  write(dir_ / "old" / "episodes" / "er" / "lift-0.json", old);
  EXPECT_NE(reach((dir_ / "old").string()), 0);
  EXPECT_NE(log().find("lift-0.json: no reach.first_close"), std::string::npos) << log();
  EXPECT_EQ(log().find("Traceback"), std::string::npos) << log();

  fs::create_directories(dir_ / "empty");
  EXPECT_NE(reach((dir_ / "empty").string()), 0);
  EXPECT_NE(log().find("holds no episode result"), std::string::npos) << log();
  EXPECT_EQ(log().find("Traceback"), std::string::npos) << log();

  write(dir_ / "list" / "episodes" / "er" / "lift-0.json", json::array({1, 2}));
  EXPECT_NE(reach((dir_ / "list").string()), 0);
  EXPECT_NE(log().find("lift-0.json: not an episode result"), std::string::npos) << log();

  write(dir_ / "spec" / "episodes" / "er" / "lift-0.json",
        result("lift-0", 0.45, 0.0, nullptr, false));
  write(dir_ / "spec" / "spec.json", {{"episodes", nullptr}});
  EXPECT_NE(reach((dir_ / "spec").string()), 0);
  EXPECT_NE(log().find("spec.json: no episodes list"), std::string::npos) << log();
  EXPECT_EQ(log().find("Traceback"), std::string::npos) << log();

  EXPECT_NE(reach((dir_ / "old").string() + " --rows 0.45,x"), 0);
  EXPECT_NE(log().find("not a comma-separated list of depths"), std::string::npos) << log();
  EXPECT_NE(reach((dir_ / "old").string() + " --rows 0.45"), 0);
  EXPECT_NE(log().find("needs two or more distinct positive depths"), std::string::npos) << log();
}

}  // namespace
