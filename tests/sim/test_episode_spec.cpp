// Episode specs: a full spec round-trips, defaults fill what is optional, and
// every malformed field is refused with a message that names it.
#include <gtest/gtest.h>

#include <nlohmann/json.hpp>

#include "episode_spec.h"

namespace slv::sim {
namespace {

using nlohmann::json;

json valid_episode() {
  return json::parse(R"({
    "id": "stack-red-green-3", "task": "stack", "cube": "red", "base": "green",
    "layout": {"red": [0.45, -0.15, 0.1], "green": [0.57, 0.0, 0.0], "blue": [0.45, 0.15, -0.2]},
    "instruction": "put the red block on the green one", "seed": 7, "step_limit": 200})");
}

std::string spec_with(const json& episode) {
  return json{{"episodes", {episode}}}.dump();
}

TEST(EpisodeSpec, ParsesEveryFieldAndRoundTrips) {
  const std::vector<EpisodeSpec> specs = parse_episode_specs(spec_with(valid_episode()));
  ASSERT_EQ(specs.size(), 1u);
  const EpisodeSpec& s = specs[0];
  EXPECT_EQ(s.id, "stack-red-green-3");
  EXPECT_EQ(s.goal.task, Task::Stack);
  EXPECT_EQ(s.goal.cube, CubeColour::Red);
  EXPECT_EQ(s.goal.base, CubeColour::Green);
  EXPECT_DOUBLE_EQ(s.layout[static_cast<int>(CubeColour::Blue)].yaw, -0.2);
  EXPECT_EQ(s.instruction, "put the red block on the green one");
  EXPECT_EQ(s.seed, 7u);
  EXPECT_EQ(s.step_limit, 200);
  EXPECT_EQ(parse_episode_specs(episode_specs_json(specs))[0].layout[0].x, s.layout[0].x);
  EXPECT_EQ(episode_specs_json(parse_episode_specs(episode_specs_json(specs))),
            episode_specs_json(specs));
}

TEST(EpisodeSpec, FillsDefaults) {
  json e = valid_episode();
  for (const char* key : {"id", "instruction", "seed", "step_limit", "base"}) e.erase(key);
  e["task"] = "lift";
  const EpisodeSpec s = parse_episode_specs(spec_with(e))[0];
  EXPECT_EQ(s.id, "episode-0");
  EXPECT_EQ(s.instruction, "Lift the red cube");
  EXPECT_EQ(s.seed, 0u);
  EXPECT_EQ(s.step_limit, kDefaultStepLimit);
}

struct Bad {
  const char* name;
  void (*edit)(json&);
  const char* message;
};

TEST(EpisodeSpec, RefusesMalformedFieldsByName) {
  const Bad cases[] = {
      {"unknown key", [](json& e) { e["speed"] = 2; }, "episodes[0]: unknown key \"speed\""},
      {"task missing", [](json& e) { e.erase("task"); }, "episodes[0].task: is missing"},
      {"unknown task", [](json& e) { e["task"] = "push"; },
       "episodes[0].task: must be lift, roll or stack, got \"push\""},
      {"colour not a string", [](json& e) { e["cube"] = 3; },
       "episodes[0].cube: must be a string, got 3"},
      {"stack on itself", [](json& e) { e["base"] = "red"; },
       "episodes[0].base: must differ from cube"},
      {"base on lift", [](json& e) { e["task"] = "lift"; }, "episodes[0].base: is only for stack"},
      {"stack without base", [](json& e) { e.erase("base"); },
       "episodes[0].base: is missing (stack needs the cube to stack on)"},
      {"cube missing", [](json& e) { e["layout"].erase("blue"); },
       "episodes[0].layout.blue: is missing"},
      {"off the table", [](json& e) { e["layout"]["green"][0] = 1.5; },
       "episodes[0].layout.green[0]: must lie in [0.25, 0.8], got 1.5"},
      {"not a triple",
       [](json& e) {
         e["layout"]["red"] = {0.5, 0.1};
       },
       "episodes[0].layout.red: must be [x, y, yaw]"},
      {"overlap",
       [](json& e) {
         e["layout"]["blue"] = {0.46, -0.13, 0.0};
       },
       "episodes[0].layout: the red and blue cubes overlap (centres under 6 cm apart)"},
      {"negative seed", [](json& e) { e["seed"] = -1; },
       "episodes[0].seed: must be a non-negative integer"},
      {"step limit", [](json& e) { e["step_limit"] = 0; },
       "episodes[0].step_limit: must be an integer from 1 to 3000"},
      {"empty instruction", [](json& e) { e["instruction"] = ""; },
       "episodes[0].instruction: must have 1 to 500 bytes"},
      {"id with a slash", [](json& e) { e["id"] = "../x"; },
       "episodes[0].id: may hold only letters, digits, '-', '_' and '.' (it names files)"},
  };
  for (const Bad& c : cases) {
    SCOPED_TRACE(c.name);
    json e = valid_episode();
    c.edit(e);
    try {
      parse_episode_specs(spec_with(e));
      ADD_FAILURE() << "accepted";
    } catch (const SpecError& error) {
      EXPECT_EQ(std::string(error.what()), c.message);
    }
  }
}

TEST(EpisodeSpec, RefusesBadDocuments) {
  EXPECT_THROW(parse_episode_specs("{\"episodes\": [}"), SpecError);
  EXPECT_THROW(parse_episode_specs("[]"), SpecError);
  EXPECT_THROW(parse_episode_specs("5555E5555"), SpecError);  // overflows a double
  EXPECT_THROW(parse_episode_specs("{\"episodes\": []}"), SpecError);
  const json e = valid_episode();
  EXPECT_THROW(parse_episode_specs(json{{"episodes", {e, e}}}.dump()), SpecError);  // id twice
  EXPECT_THROW(load_episode_specs("/nonexistent/spec.json"), SpecError);
}

}  // namespace
}  // namespace slv::sim
