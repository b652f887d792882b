// The evaluation of the paper's Table II (`slv-sim eval`): Lift, Roll and Stack, each in case 1
// (the training positions in arrangements no demonstration used, held_out_arrangements()) and
// case 2 (random positions in the test range), N episodes per cell with held-out (Test split)
// paraphrases of the instruction; every episode runs under each condition:
//
//   no-er   the error regression takes no step (er.iterations 0): the SLV stays zero
//   er      the error regression with the model's iterations, or a chosen number
//
// An episode's case comes from its id: "<task>-case1-..." and "<task>-case2-...", with the
// episode's own task, are cases 1 and 2 (the ids table_ii_episodes() gives, so its spec.json run
// again with --spec fills the same table); any other id is case "spec".
//
// The output folder:
//   spec.json                      the episodes, as a spec file (episode_spec.h)
//   episodes/<condition>/<id>.json  result_json() plus the fields of evaluation_fields()
//   summary.json                   per cell (task, case, condition) successes and episodes, and
//                                  failure causes; the regression's reading; model versions,
//                                  server, wall time
//   table.md                       the counts as in Table II, the paper's figures, the causes,
//                                  how near the hand came to the named cube, and the reading
//
// Failure causes, stable codes (an episode that succeeded has none):
//   error              a request failed (the server's answer is in the result's "error")
//   wrong_task         with ER: the instruction decoded from the SLV names another task
//   wrong_colour       with ER: the right task but other colours (or their order, for Stack)
//   unreadable_instruction  with ER: no meaning can be read from the decoded instruction
//                      (text/instruction_reading.h)
//   otherwise, and always without ER, the task check's last reason (tasks.h):
//   wrong_cube_moved   a cube the task does not name was moved
//   base_moved         Stack: the base cube was moved or lifted off the table
//   not_grasped        Lift: the cube is not held
//   not_raised         Lift: held, but not high enough
//   not_released       still held, or the gripper still touches the cube
//   not_on_base        Stack: released, but not on the base cube
//   off_table          Roll: the cube is not resting on the table
//   pushed_not_rolled  Roll: the cube moved, but did not tip
//   not_tipped         Roll: the cube did not move enough to tip
//   not_resting        the cube is in place but still moving
//   too_late           the check held at the step limit, but not for the hold time
//   other              any reason not above
// The language causes come first with ER because a wrong SLV explains the motion that follows.
#pragma once

#include <cstdint>
#include <functional>
#include <memory>
#include <nlohmann/json.hpp>
#include <optional>
#include <ostream>
#include <string>
#include <vector>

#include "episode_spec.h"
#include "policy.h"
#include "runner.h"
#include "text/instruction_reading.h"

namespace slv::sim {

// ---- The episodes ----------------------------------------------------------------------------

// The tasks in the order of the table's rows.
constexpr Task kTasks[] = {Task::Lift, Task::Roll, Task::Stack};

struct TableSpecOptions {
  uint64_t seed = 0;
  int episodes = 20;  // per task and case
  int step_limit = kDefaultStepLimit;
};

// Lift, Roll, Stack x case 1, case 2 x N, in that order, with ids like "lift-case1-03". Each cell
// draws from its own generator, seeded by the seed, the task and the case, so that a cell's first
// episodes are the same whatever N. Per episode: random colours (random_goal), the layout
// (random_layout "training" or "test"), a Test-split paraphrase of the meaning, a seed.
std::vector<EpisodeSpec> table_ii_episodes(const TableSpecOptions& options);

// "case1", "case2" or "spec", from the id as above.
std::string episode_case(const EpisodeSpec& spec);

// ---- Conditions and causes -------------------------------------------------------------------

struct Condition {
  std::string name;        // "no-er" or "er"
  int er_iterations = -1;  // sent as er.iterations; -1 leaves the model's default
};

// "no-er,er" and the like; `er_iterations` is that of "er". Throws std::invalid_argument for an
// unknown or repeated name or an empty list.
std::vector<Condition> parse_conditions(const std::string& list, int er_iterations = -1);

// The code of a task check's reason, as listed above (never a language cause or "error").
std::string physics_cause(const std::string& reason);

// What the decoded instruction says about the episode's goal.
struct InstructionCheck {
  std::string decoded;
  std::optional<InstructionMeaning> reading;  // interpret_instruction(decoded)
  bool task_right = false, colours_right = false;
};
InstructionCheck check_instruction(const TaskGoal& goal, const std::string& decoded);

// The cause of a failed episode (empty for a success). `check` is absent when the policy reports
// no decoded instruction; the language causes apply only when `er` is true.
std::string failure_cause(const EpisodeResult& result, bool er,
                          const std::optional<InstructionCheck>& check);

// ---- Results ---------------------------------------------------------------------------------

// One episode under one condition, as the summary and the table count it.
struct EpisodeOutcome {
  std::string id;
  Task task = Task::Lift;
  std::string case_name;  // "case1", "case2", "spec"
  std::string condition;  // "no-er", "er"
  bool success = false;
  std::string cause;  // empty on success
  double seconds = 0;
  std::string model_version;  // empty when the policy reported none
  // From the result's reach (none for a file without one): the TCP's closest distance to the
  // named cube's centre (m), and its horizontal distance from it when the policy first told the
  // gripper to close (none if it never did).
  std::optional<double> closest_m, close_miss_m;
  // Whether the regression took a step (and no request failed), and whether the decoded
  // instruction names the episode's task, and its task and colours (instruction.task_right and
  // colours_right; false when nothing was decoded).
  bool regressed = false, task_read_right = false, read_right = false;
};

// The fields an evaluation adds to result_json(): condition, case, er_iterations_requested,
// instruction (given, decoded, reading, task_right, colours_right), slv, slv_norm, er_loss (the
// loss per iteration), er_iterations, timings_ms (the server's regression timings), seconds,
// model_version, cause and physics_cause (null on success), and error (the message) when a
// request failed.
nlohmann::json evaluation_fields(const EpisodeResult& result, const Condition& condition,
                                 double seconds, const std::string& error = "");

// The outcome recorded in a result file written with evaluation_fields(); throws
// std::invalid_argument when the file lacks them.
EpisodeOutcome outcome_of(const nlohmann::json& result_file);

struct RunInfo {
  std::string server;
  double wall_seconds = 0;
  uint64_t seed = 0;
  bool from_spec_file = false;
};

// summary.json: {"cells": [{task, case, condition, successes, episodes, failure_causes}], the
// failure causes per task and condition, "reading" (per task and case with ER: episodes,
// task_right, task_and_colours_right, successes_read_right, successes_read_wrong),
// "model_versions", "server", "wall_seconds", ...}.
nlohmann::json summary_json(const std::vector<EpisodeOutcome>& outcomes, const RunInfo& info);

// table.md: the counts as in Table II (rows Lift, Roll, Stack; columns case 1 and 2, each without
// and with ER, and spec without and with ER when there are such episodes), cells "k/N (p %)" or
// "–" without episodes; then the paper's own figures; then the failure causes per task and
// condition; then how near the hand came to the named cube; then, for the episodes whose
// regression took a step (EpisodeOutcome::regressed), how it read the instruction by task and
// case, and how many succeeded either way.
std::string table_markdown(const std::vector<EpisodeOutcome>& outcomes);

// ---- The run ---------------------------------------------------------------------------------

struct EvalOptions {
  std::string out;  // the output folder
  std::vector<Condition> conditions = parse_conditions("no-er,er");
  // Keep the result files that match the episode and the condition and record no error; run the
  // rest. Without it every episode runs and its file is overwritten.
  bool resume = false;
  RunInfo info;
  RunOptions run;
};

// A policy for each condition, made once and used for all its episodes.
using PolicyFactory = std::function<std::unique_ptr<Policy>(const Condition&)>;

// Decides whether a failed episode stops the evaluation (rethrown) rather than being recorded as
// an error; by default an HttpPolicyError without an answer (the server gone), 401 or 503.
using FatalError = std::function<bool(const std::exception&)>;
bool server_unusable(const std::exception& e);

struct EvalReport {
  std::vector<EpisodeOutcome> outcomes;
  int ran = 0, kept = 0;  // episodes run, and kept from an earlier run (resume)
  nlohmann::json summary;
  std::string table;
};

// Runs every episode under every condition (episode by episode, the conditions in turn), writes
// the output folder and reports each episode on `progress` as
//   [17/240] er lift-case1-03: success after 83 steps (12.4 s, ETA 31:20)
EvalReport run_evaluation(const std::vector<EpisodeSpec>& episodes, const EvalOptions& options,
                          Scene& scene, Renderer& renderer, const PolicyFactory& make_policy,
                          std::ostream& progress, const FatalError& fatal = server_unusable);

}  // namespace slv::sim
