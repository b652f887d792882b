// The evaluation's pure parts: Table II's episode list (cells, determinism, held-out layouts and
// paraphrases), the cases from ids, the conditions, the failure causes from the task checks'
// reasons and the decoded instruction, and the summary and table from fixed outcomes.
#include <gtest/gtest.h>

#include <algorithm>
#include <map>
#include <set>

#include "evaluation.h"

namespace slv::sim {
namespace {

using json = nlohmann::json;

bool same_layout(const Layout& a, const Layout& b) {
  for (int c = 0; c < kCubes; ++c)
    if (a[c].x != b[c].x || a[c].y != b[c].y || a[c].yaw != b[c].yaw) return false;
  return true;
}

TEST(TableIiEpisodes, ThreeTasksTimesTwoCasesTimesN) {
  const std::vector<EpisodeSpec> e = table_ii_episodes({0, 4, 50});
  ASSERT_EQ(e.size(), 24u);
  std::map<std::pair<Task, std::string>, int> cells;
  std::set<std::string> ids;
  for (const EpisodeSpec& s : e) {
    ++cells[{s.goal.task, episode_case(s)}];
    ids.insert(s.id);
    EXPECT_EQ(s.step_limit, 50);
  }
  EXPECT_EQ(ids.size(), 24u);
  for (Task t : {Task::Lift, Task::Roll, Task::Stack})
    for (const char* c : {"case1", "case2"}) EXPECT_EQ((cells[{t, c}]), 4) << task_name(t) << c;
  EXPECT_EQ(e[0].id, "lift-case1-00");
  EXPECT_EQ(e[7].id, "lift-case2-03");
  EXPECT_EQ(e[23].id, "stack-case2-03");
  EXPECT_EQ(table_ii_episodes({0, 120, 50})[119].id, "lift-case1-119");
  // The spec file form reads back as the same episodes.
  const std::vector<EpisodeSpec> back = parse_episode_specs(episode_specs_json(e));
  ASSERT_EQ(back.size(), e.size());
  for (size_t i = 0; i < e.size(); ++i) EXPECT_EQ(back[i].id, e[i].id);
}

TEST(TableIiEpisodes, DeterministicForASeedAndDifferentForAnother) {
  const auto a = table_ii_episodes({7, 5, 300}), b = table_ii_episodes({7, 5, 300});
  const auto c = table_ii_episodes({8, 5, 300});
  EXPECT_EQ(episode_specs_json(a), episode_specs_json(b));
  EXPECT_NE(episode_specs_json(a), episode_specs_json(c));
  int differing_layouts = 0;
  for (size_t i = 0; i < a.size(); ++i) differing_layouts += !same_layout(a[i].layout, c[i].layout);
  EXPECT_GT(differing_layouts, 20);
  // A cell's first episodes do not depend on how many there are.
  const auto longer = table_ii_episodes({7, 9, 300});
  for (size_t cell = 0; cell < 6; ++cell)
    for (size_t i = 0; i < 5; ++i)
      EXPECT_EQ(episode_spec_json(a[cell * 5 + i]), episode_spec_json(longer[cell * 9 + i]));
}

TEST(TableIiEpisodes, HeldOutLayoutsParaphrasesAndDistinctStackCubes) {
  const std::vector<Arrangement> demos = demonstration_arrangements(),
                                 held_out = held_out_arrangements();
  const auto matches = [](const Layout& layout, const std::vector<Arrangement>& list) {
    return std::any_of(list.begin(), list.end(), [&](const Arrangement& a) {
      return same_layout(layout_at_slots(a), layout);
    });
  };
  std::set<int> cubes;
  for (const EpisodeSpec& s : table_ii_episodes({3, 20, 300})) {
    if (episode_case(s) == "case1") {
      EXPECT_TRUE(matches(s.layout, held_out)) << s.id;
      EXPECT_FALSE(matches(s.layout, demos)) << s.id;
    } else {
      ASSERT_EQ(episode_case(s), "case2");
      for (int c = 0; c < kCubes; ++c) {
        const CubePlacement& p = s.layout[c];
        EXPECT_TRUE(p.x >= kTestRange.x_min && p.x <= kTestRange.x_max) << s.id;
        EXPECT_TRUE(p.y >= kTestRange.y_min && p.y <= kTestRange.y_max) << s.id;
        EXPECT_LE(std::abs(p.yaw), kTestRange.yaw_max) << s.id;
        for (int d = c + 1; d < kCubes; ++d)
          EXPECT_GE(std::hypot(p.x - s.layout[d].x, p.y - s.layout[d].y), kTestRange.min_distance);
      }
    }
    const InstructionMeaning meaning = instruction_meaning(s.goal);
    const std::vector<Paraphrase> test = generate_paraphrases(meaning, ParaphraseSplit::Test);
    EXPECT_TRUE(std::any_of(test.begin(), test.end(),
                            [&](const Paraphrase& p) { return p.text == s.instruction; }))
        << s.id << ": \"" << s.instruction << "\" is no held-out paraphrase of its meaning";
    if (s.goal.task == Task::Stack) {
      EXPECT_NE(s.goal.cube, s.goal.base) << s.id;
    }
    cubes.insert(int(s.goal.cube));
  }
  EXPECT_EQ(cubes.size(), 3u);  // the colours vary
}

TEST(Evaluation, CaseComesFromTheIdWithTheEpisodesTask) {
  EpisodeSpec s;
  s.goal.task = Task::Roll;
  for (const auto& [id, c] : std::map<std::string, std::string>{{"roll-case1-03", "case1"},
                                                                {"roll-case2-0", "case2"},
                                                                {"lift-case1-03", "spec"},
                                                                {"roll-case3-01", "spec"},
                                                                {"my-roll", "spec"}}) {
    s.id = id;
    EXPECT_EQ(episode_case(s), c) << id;
  }
}

TEST(Evaluation, Conditions) {
  const std::vector<Condition> both = parse_conditions("no-er,er", 12);
  ASSERT_EQ(both.size(), 2u);
  EXPECT_EQ(both[0].name, "no-er");
  EXPECT_EQ(both[0].er_iterations, 0);
  EXPECT_EQ(both[1].er_iterations, 12);
  EXPECT_EQ(parse_conditions("er")[0].er_iterations, -1);
  for (const char* bad : {"", "er,er", "ER", "no-er,,er", "none"})
    EXPECT_THROW(parse_conditions(bad), std::invalid_argument) << bad;
}

TEST(Evaluation, PhysicsCausesOfTheTaskChecksReasons) {
  // The reasons of tasks.cpp, as tests/sim/test_tasks.cpp pins them.
  const std::map<std::string, std::string> expected = {
      {"the green cube was moved", "wrong_cube_moved"},
      {"the green base cube was moved", "base_moved"},
      {"the red cube is not held", "not_grasped"},
      {"the red cube is not high enough", "not_raised"},
      {"the red cube is still held", "not_released"},
      {"the gripper has not let go", "not_released"},
      {"the gripper still touches the blue cube", "not_released"},
      {"the red cube is not on the green cube", "not_on_base"},
      {"the blue cube is not on the table", "off_table"},
      {"the blue cube was only pushed, not rolled", "pushed_not_rolled"},
      {"the blue cube was not rolled", "not_tipped"},
      {"the red cube is not resting", "not_resting"},
      {"the red cube is held above the table", "too_late"},
      {"the red cube rests on the green cube", "too_late"},
      {"the blue cube rests on another face", "too_late"},
      {"the episode ran no step", "other"}};
  for (const auto& [reason, code] : expected) {
    EXPECT_EQ(physics_cause(reason), code) << reason;
    EXPECT_EQ(physics_cause("step limit reached: " + reason), code) << reason;
  }
}

TEST(Evaluation, LanguageCausesComeFirstWithErOnly) {
  EpisodeResult r;
  r.spec.goal = {Task::Stack, CubeColour::Red, CubeColour::Green};
  r.reason = "step limit reached: the red cube is not on the green cube";
  const auto cause = [&](bool er, const std::string& decoded) {
    return failure_cause(r, er, check_instruction(r.spec.goal, decoded));
  };
  EXPECT_EQ(cause(true, "Lift the red cube"), "wrong_task");
  EXPECT_EQ(cause(true, "Stack the green cube on the red"), "wrong_colour");
  EXPECT_EQ(cause(true, "cube cube the"), "unreadable_instruction");
  EXPECT_EQ(cause(true, "Put the crimson block on the lime one"), "not_on_base");
  EXPECT_EQ(cause(false, "Lift the red cube"), "not_on_base");
  EXPECT_EQ(failure_cause(r, true, std::nullopt), "not_on_base");
  r.success = true;
  EXPECT_EQ(cause(true, "Lift the red cube"), "");

  const InstructionCheck c = check_instruction(r.spec.goal, "Stack the red cube on the blue");
  EXPECT_TRUE(c.task_right);
  EXPECT_FALSE(c.colours_right);
}

TEST(Evaluation, FieldsOfAResultReadBackAsItsOutcome) {
  EpisodeResult r;
  r.spec.id = "lift-case2-04";
  r.spec.goal = {Task::Lift, CubeColour::Blue, CubeColour::Blue};
  r.reason = "step limit reached: the blue cube is not held";
  r.steps = 20;
  r.policy_report = {{"regression",
                      {{"slv", {3.0, 4.0}},
                       {"er", {{"iterations", 2}, {"loss", {1.0, 0.5, 0.25}}}},
                       {"decoded_instruction", "Roll the blue cube"},
                       {"model_version", "abc"}}}};
  json file = result_json(r);
  file.update(evaluation_fields(r, {"er", -1}, 1.5));
  EXPECT_EQ(file["condition"], "er");
  EXPECT_EQ(file["case"], "case2");
  EXPECT_EQ(file["er_iterations_requested"], "default");
  EXPECT_EQ(file["slv_norm"], 5.0);
  EXPECT_EQ(file["er_loss"].size(), 3u);
  EXPECT_EQ(file["instruction"]["reading"], (json{{"task", "roll"}, {"cube", "blue"}}));
  EXPECT_FALSE(file["instruction"]["task_right"]);
  EXPECT_EQ(file["cause"], "wrong_task");
  EXPECT_EQ(file["physics_cause"], "not_grasped");
  const EpisodeOutcome o = outcome_of(json::parse(file.dump()));
  EXPECT_EQ(o.id, "lift-case2-04");
  EXPECT_EQ(o.task, Task::Lift);
  EXPECT_EQ(o.case_name, "case2");
  EXPECT_EQ(o.cause, "wrong_task");
  EXPECT_EQ(o.model_version, "abc");
  EXPECT_DOUBLE_EQ(o.seconds, 1.5);
  EXPECT_TRUE(o.regressed) << "the server took 2 steps";
  EXPECT_FALSE(o.task_read_right);
  EXPECT_FALSE(o.read_right);
  EXPECT_FALSE(o.close_miss_m) << "never told to close";
  EXPECT_FALSE(o.closest_m) << "no step";
  r.reach.closest_m[size_t(CubeColour::Blue)] = 0.02;
  r.reach.first_close_step = 12;
  r.reach.offset_at_first_close[size_t(CubeColour::Blue)] = {0.03, -0.04, 0.01};
  json closed = result_json(r);
  closed.update(evaluation_fields(r, {"er", -1}, 1.5));
  EXPECT_DOUBLE_EQ(outcome_of(closed).close_miss_m.value(), 0.05);
  EXPECT_DOUBLE_EQ(outcome_of(closed).closest_m.value(), 0.02);
  closed.erase("reach");  // a file written before results had it
  EXPECT_FALSE(outcome_of(closed).close_miss_m);
  EXPECT_FALSE(outcome_of(closed).closest_m);

  r.policy_report["regression"]["decoded_instruction"] = "Lift the blue cube";
  json read = result_json(r);
  read.update(evaluation_fields(r, {"er", -1}, 1.5));
  EXPECT_TRUE(outcome_of(read).task_read_right);
  EXPECT_TRUE(outcome_of(read).read_right);
  r.policy_report["regression"]["decoded_instruction"] = "Lift the red cube";
  json wrong_colour = result_json(r);
  wrong_colour.update(evaluation_fields(r, {"er", -1}, 1.5));
  EXPECT_TRUE(outcome_of(wrong_colour).task_read_right);
  EXPECT_FALSE(outcome_of(wrong_colour).read_right);
  r.policy_report["regression"]["er"]["iterations"] = 0;  // as with --er-iterations 0
  json no_step = result_json(r);
  no_step.update(evaluation_fields(r, {"er", 0}, 1.5));
  EXPECT_FALSE(outcome_of(no_step).regressed);
  r.policy_report["regression"].erase("er");  // the server said nothing: as requested
  json unreported = result_json(r);
  unreported.update(evaluation_fields(r, {"er", -1}, 1.5));
  EXPECT_TRUE(outcome_of(unreported).regressed);

  json error = result_json(r);
  error.update(evaluation_fields(r, {"no-er", 0}, 0.1, "/v1/sessions: 400 invalid_field: x"));
  EXPECT_EQ(error["cause"], "error");
  EXPECT_EQ(error["error"], "/v1/sessions: 400 invalid_field: x");
  error["condition"] = "er";
  EXPECT_FALSE(outcome_of(error).regressed) << "a failed request";
  EXPECT_THROW(outcome_of(result_json(r)), std::invalid_argument);
}

// Fixed outcomes: Lift case 1 with 3 of 4 under ER and 1 of 4 without, and so on.
std::vector<EpisodeOutcome> fixed_outcomes() {
  std::vector<EpisodeOutcome> out;
  const auto add = [&](Task task, const char* c, const char* condition, int successes, int episodes,
                       const char* cause) {
    for (int i = 0; i < episodes; ++i)
      out.push_back(
          {std::string(task_name(task)) + "-" + c + "-" + std::to_string(i),
           task,
           c,
           condition,
           i < successes,
           i < successes ? "" : cause,
           2.0,
           "v1",
           {},
           {},
           std::string(condition) == "er" && (i < successes || std::string(cause) != "error"),
           false,
           false});
  };
  add(Task::Lift, "case1", "no-er", 1, 4, "not_grasped");
  add(Task::Lift, "case1", "er", 3, 4, "not_raised");
  add(Task::Lift, "case2", "no-er", 0, 4, "wrong_cube_moved");
  add(Task::Lift, "case2", "er", 4, 4, "");
  add(Task::Roll, "case1", "er", 2, 3, "wrong_task");
  add(Task::Stack, "case2", "er", 1, 2, "error");
  return out;
}

TEST(EvaluationReport, TableCountsInTheRightCells) {
  const std::string md = table_markdown(fixed_outcomes());
  EXPECT_NE(md.find("| Task | Case 1 without ER | Case 1 with ER | Case 2 without ER | "
                    "Case 2 with ER |\n|---|---|---|---|---|\n"),
            std::string::npos)
      << md;
  EXPECT_NE(md.find("| Lift | 1/4 (25 %) | 3/4 (75 %) | 0/4 (0 %) | 4/4 (100 %) |\n"),
            std::string::npos)
      << md;
  EXPECT_NE(md.find("| Roll | – | 2/3 (67 %) | – | – |\n"), std::string::npos) << md;
  EXPECT_NE(md.find("| Stack | – | – | – | 1/2 (50 %) |\n"), std::string::npos) << md;
  // The paper's figures.
  EXPECT_NE(md.find("| Lift | 25 | 100 | 25 | 90 |\n| Roll | 20 | 95 | 15 | 90 |\n"
                    "| Stack | 5 | 85 | 0 | 70 |\n"),
            std::string::npos)
      << md;
  // Causes per task and condition, over both cases.
  EXPECT_NE(md.find("| Lift | without ER | 7/8 | wrong_cube_moved 4, not_grasped 3 |\n"),
            std::string::npos)
      << md;
  EXPECT_NE(md.find("| Lift | with ER | 1/8 | not_raised 1 |\n"), std::string::npos) << md;
  EXPECT_NE(md.find("| Stack | with ER | 1/2 | error 1 |\n"), std::string::npos) << md;
  EXPECT_EQ(md.find("Spec"), std::string::npos) << md;
  EXPECT_NE(md.find("\nModel version: `v1`\n"), std::string::npos) << md;

  std::vector<EpisodeOutcome> with_spec = fixed_outcomes();
  with_spec.push_back(
      {"mine", Task::Roll, "spec", "er", true, "", 1.0, "v1", {}, {}, true, false, false});
  const std::string spec_md = table_markdown(with_spec);
  EXPECT_NE(spec_md.find("| Case 2 with ER | Spec without ER | Spec with ER |"), std::string::npos);
  EXPECT_NE(spec_md.find("| Roll | – | 2/3 (67 %) | – | – | – | 1/1 (100 %) |"), std::string::npos)
      << spec_md;
  // Kept from a run of another model.
  std::vector<EpisodeOutcome> mixed = fixed_outcomes();
  mixed[0].model_version = "v0";
  EXPECT_NE(table_markdown(mixed).find("\n**Results of 2 model versions:** `v0` `v1`\n"),
            std::string::npos)
      << table_markdown(mixed);
}

TEST(EvaluationReport, TableSaysHowNearTheNamedCubeTheHandCame) {
  std::vector<EpisodeOutcome> outcomes = fixed_outcomes();
  // Lift without ER: closed 1, 3 and 5 cm beside the cube in three of its eight episodes, and
  // came within 1 cm of it in all three. Roll with ER: came 4 and 6 cm near, closed beside it.
  int lift = 0, roll = 0;
  for (EpisodeOutcome& o : outcomes) {
    if (o.task == Task::Lift && o.condition == "no-er" && lift < 3) {
      o.close_miss_m = 0.01 + 0.02 * lift++;
      o.closest_m = 0.01;
    }
    if (o.task == Task::Roll && roll < 2) {
      o.closest_m = 0.04 + 0.02 * roll++;
      o.close_miss_m = 0.0;
    }
  }
  const std::string md = table_markdown(outcomes);
  EXPECT_NE(
      md.find("| Task | Condition | Episodes | Median closest | Closed | Closed within 2 cm | "
              "Median miss at the close |\n"),
      std::string::npos)
      << md;
  EXPECT_NE(md.find("| Lift | without ER | 8 | 1.0 cm | 3 | 1 | 3.0 cm |\n"), std::string::npos)
      << md;
  EXPECT_NE(md.find("| Lift | with ER | 8 | – | 0 | 0 | – |\n"), std::string::npos) << md;
  EXPECT_NE(md.find("| Roll | with ER | 3 | 5.0 cm | – | – | – |\n"), std::string::npos) << md;
  EXPECT_EQ(md.find("| Roll | without ER |"), std::string::npos) << md;
}

// The fixed outcomes with ER read so: Lift case 1's first two right (both done), its fourth with
// the right task and wrong colours; Roll case 1's third right (failed); the rest wrong. Not
// counted, though read right: those without ER, Lift case 2's fourth (no step taken) and Stack's
// failure (an error).
std::vector<EpisodeOutcome> read_outcomes() {
  std::vector<EpisodeOutcome> outcomes = fixed_outcomes();
  for (EpisodeOutcome& o : outcomes) {
    const char last = o.id.back();
    if (o.id == "lift-case2-3") o.regressed = false;
    if (!o.regressed) {
      o.task_read_right = o.read_right = true;
      continue;
    }
    if (o.task == Task::Lift && o.case_name == "case1") {
      o.read_right = last == '0' || last == '1';
      o.task_read_right = o.read_right || last == '3';
    }
    if (o.task == Task::Roll && last == '2') o.task_read_right = o.read_right = true;
  }
  return outcomes;
}

TEST(EvaluationReport, TableSaysHowTheRegressionReadTheInstructions) {
  const std::string md = table_markdown(read_outcomes());
  EXPECT_NE(md.find("| Task | Case | Task right | Task and colours right | Done when read right "
                    "| Done otherwise |\n|---|---|---|---|---|---|\n"
                    "| Lift | Case 1 | 3/4 | 2/4 | 2/2 | 1/2 |\n"
                    "| Lift | Case 2 | 0/3 | 0/3 | 0/0 | 3/3 |\n"
                    "| Roll | Case 1 | 1/3 | 1/3 | 0/1 | 2/2 |\n"
                    "| Stack | Case 2 | 0/1 | 0/1 | 0/0 | 1/1 |\n"
                    "| All | all | 4/11 | 3/11 | 2/3 | 7/8 |\n"),
            std::string::npos)
      << md;
  std::vector<EpisodeOutcome> without_er;
  for (const EpisodeOutcome& o : read_outcomes())
    if (o.condition == "no-er") without_er.push_back(o);
  EXPECT_EQ(table_markdown(without_er).find("The regression's reading"), std::string::npos);

  const json s = summary_json(read_outcomes(), {"http://x:1", 12.5, 4, false});
  ASSERT_EQ(s["reading"].size(), 4u);
  EXPECT_EQ(s["reading"][0], (json{{"task", "lift"},
                                   {"case", "case1"},
                                   {"episodes", 4},
                                   {"task_right", 3},
                                   {"task_and_colours_right", 2},
                                   {"successes_read_right", 2},
                                   {"successes_read_wrong", 1}}));
  EXPECT_EQ(s["reading"][3]["task"], "stack");
}

TEST(EvaluationReport, SummaryCells) {
  const json s = summary_json(fixed_outcomes(), {"http://x:1", 12.5, 4, false});
  ASSERT_EQ(s["cells"].size(), 6u);
  EXPECT_EQ(s["cells"][0], (json{{"task", "lift"},
                                 {"case", "case1"},
                                 {"condition", "no-er"},
                                 {"successes", 1},
                                 {"episodes", 4},
                                 {"failure_causes", {{"not_grasped", 3}}}}));
  EXPECT_EQ(s["cells"][3]["failure_causes"], json::object());
  EXPECT_EQ(s["cells"][4]["task"], "roll");
  EXPECT_EQ(s["cells"][5]["failure_causes"], (json{{"error", 1}}));
  EXPECT_EQ(s["episodes"], 21);
  EXPECT_EQ(s["successes"], 11);
  EXPECT_EQ(s["model_versions"], (json{"v1"}));
  EXPECT_EQ(s["server"], "http://x:1");
  EXPECT_EQ(s["wall_seconds"], 12.5);
  EXPECT_EQ(s["episode_seconds"], 42.0);
  EXPECT_EQ(s["failure_causes"][0],
            (json{{"task", "lift"},
                  {"condition", "no-er"},
                  {"episodes", 8},
                  {"failures", 7},
                  {"failure_causes", {{"not_grasped", 3}, {"wrong_cube_moved", 4}}}}));
}

}  // namespace
}  // namespace slv::sim
