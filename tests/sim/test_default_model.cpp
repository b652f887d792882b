// End to end with the shipped model: slv-server serves models/default, and `slv-sim eval` runs
// one case-1 episode per task through it with the error regression, on the task's canonical
// instruction. It checks that the run completes, that every result file is well formed and
// names the served model, and that the regression decodes an instruction of the right task.
// Success in the physics is recorded, not required: the README's table reports the rates.
#include <gtest/gtest.h>
#include <unistd.h>

#include <filesystem>
#include <fstream>
#include <set>

#include "bundle/bundle.h"
#include "evaluation.h"
#include "exit_status.h"
#include "io/sha256.h"
#include "sim/result_files.h"
#include "text/instruction_reading.h"
// Last: httplib.h pulls in <resolv.h>, whose `_res` macro breaks Eigen headers parsed after it.
#include "server/server_process.h"

namespace slv::sim {
namespace {

namespace fs = std::filesystem;
using json = nlohmann::json;

const fs::path kBundle = fs::path(SLV_SOURCE_DIR) / "models/default";

TEST(DefaultModel, OneEpisodePerTaskWithTheRegressionThroughTheServer) {
  ASSERT_TRUE(fs::exists(kBundle / "config.json")) << kBundle << " is missing";
  const fs::path dir = testing::TempDir() + "/slv_default_model_" + std::to_string(getpid());
  fs::remove_all(dir);
  fs::create_directories(dir);

  // Table II's first case-1 episode of each task, with the paper's wording of the instruction.
  std::vector<EpisodeSpec> episodes;
  TableSpecOptions table;
  table.episodes = 1;
  for (EpisodeSpec e : table_ii_episodes(table)) {
    if (episode_case(e) != "case1") continue;
    e.instruction = canonical_instruction(e.goal);
    episodes.push_back(e);
  }
  ASSERT_EQ(episodes.size(), 3u);
  std::ofstream(dir / "spec.in.json") << episode_specs_json(episodes);

  server::ServerProcess server(kBundle.string(), (dir / "server.log").string());
  ASSERT_TRUE(server.wait_ready()) << server.log();
  const std::string url = "http://127.0.0.1:" + std::to_string(server.port());
  const std::string command =
      std::string(SLV_SIM_EXE) + " eval --server " + url + " --out " + (dir / "eval").string() +
      " --spec " + (dir / "spec.in.json").string() + " --conditions er > " +
      (dir / "stdout.txt").string() + " 2> " + (dir / "stderr.txt").string();
  ASSERT_EQ(test::exit_status(command), 0) << read_text(dir / "stderr.txt");

  const std::string version = sha256_hex(read_text(kBundle / "model.safetensors"));
  const int er_iterations = config_from_json(read_text(kBundle / "config.json")).info.er.iterations;
  std::set<std::string> ids;
  for (const EpisodeSpec& e : episodes) {
    const fs::path file = dir / "eval/episodes/er" / (e.id + ".json");
    ASSERT_TRUE(fs::exists(file)) << file;
    const json r = read_json(file);
    ids.insert(r["episode"]["id"].get<std::string>());
    EXPECT_FALSE(r.contains("error")) << r["error"];
    EXPECT_EQ(r["model_version"], version);
    EXPECT_EQ(r["instruction"]["given"], e.instruction);
    ASSERT_TRUE(r["success"].is_boolean()) << file;
    // A cause exactly when the episode failed.
    EXPECT_EQ(r["cause"].is_null(), r["success"].get<bool>()) << r["cause"];
    ASSERT_TRUE(r["slv"].is_array());
    EXPECT_EQ(r["slv"].size(), 5u);
    EXPECT_GT(r["slv_norm"].get<double>(), 0.0);
    EXPECT_EQ(r["er_iterations"], er_iterations);
    EXPECT_EQ(r["er_loss"].size(), static_cast<size_t>(er_iterations) + 1);
    EXPECT_GT(r["steps"].get<int>(), 0);
    // The regression's decoded sentence names the episode's task.
    const std::string decoded = r["instruction"]["decoded"].get<std::string>();
    const std::optional<InstructionMeaning> reading = interpret_instruction(decoded);
    ASSERT_TRUE(reading.has_value()) << e.id << ": \"" << decoded << "\" reads as no instruction";
    EXPECT_EQ(reading->task, instruction_meaning(e.goal).task) << e.id << ": \"" << decoded << "\"";
    EXPECT_EQ(r["instruction"]["task_right"], true) << e.id;
  }
  EXPECT_EQ(ids.size(), 3u);

  const json summary = read_json(dir / "eval/summary.json");
  EXPECT_EQ(summary["episodes"], 3);
  EXPECT_EQ(summary["model_versions"], json::array({version}));
  EXPECT_EQ(read_text(dir / "stdout.txt"), read_text(dir / "eval/table.md"));
  fs::remove_all(dir);
}

std::string without_surrounding_blank_lines(std::string text) {
  text.erase(0, text.find_first_not_of('\n'));
  text.erase(text.find_last_not_of('\n') + 1);
  return text;
}

TEST(DefaultModel, TheReadmeShowsTheTableOfTheShippedModelsCard) {
  const std::string card = read_text(kBundle / "card.md");
  // The card's evaluation section: its heading line, then the table as `slv-sim eval` printed it,
  // up to the next section if there is one.
  const size_t heading = card.find("\n## Evaluation");
  ASSERT_NE(heading, std::string::npos) << "card.md has no evaluation";
  const size_t body = card.find('\n', heading + 1);
  const size_t next = card.find("\n## ", body);
  const std::string table = without_surrounding_blank_lines(
      card.substr(body, next == std::string::npos ? std::string::npos : next - body));
  ASSERT_NE(
      table.find("Model version: `" + sha256_hex(read_text(kBundle / "model.safetensors")) + "`"),
      std::string::npos)
      << "the card's table is not of the shipped weights";
  const std::string readme = read_text(fs::path(SLV_SOURCE_DIR) / "README.md");
  const std::string begin = "<!-- default-model-table -->", end = "<!-- /default-model-table -->";
  const size_t from = readme.find(begin), to = readme.find(end);
  ASSERT_TRUE(from != std::string::npos && to != std::string::npos && from < to)
      << "README.md lacks the markers " << begin << " and " << end;
  EXPECT_EQ(
      without_surrounding_blank_lines(readme.substr(from + begin.size(), to - from - begin.size())),
      table);
}

}  // namespace
}  // namespace slv::sim
