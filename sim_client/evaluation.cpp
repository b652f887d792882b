#include "evaluation.h"

#include <chrono>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <random>
#include <sstream>
#include <stdexcept>

#include "http_policy.h"
#include "io/clock_text.h"
#include "io/files.h"

namespace slv::sim {
namespace {

namespace fs = std::filesystem;
using json = nlohmann::json;
using Clock = std::chrono::steady_clock;

std::string padded(int i, int width) {
  std::string s = std::to_string(i);
  return std::string(size_t(std::max(0, width - int(s.size()))), '0') + s;
}

json meaning_json(const std::optional<InstructionMeaning>& m) {
  if (!m) return nullptr;
  json j = {{"task", slv::task_name(m->task)}, {"cube", m->cube}};
  if (!m->base.empty()) j["base"] = m->base;
  return j;
}

bool contains(const std::string& text, const char* part) {
  return text.find(part) != std::string::npos;
}

void write_file(const fs::path& path, const std::string& text) {
  // Whole or not at all (write_file_bytes), so an interrupted evaluation leaves no half file.
  write_file_bytes(path.string(), text.data(), text.size());
}

// A server's error text can be any bytes (a proxy's page cut at 200 bytes, a decoded
// instruction): invalid UTF-8 is written as U+FFFD rather than ending the evaluation.
std::string json_text(const json& j) {
  return j.dump(2, ' ', false, json::error_handler_t::replace) + "\n";
}

// The result file of a previous run for this episode and condition, if it fits them and
// records no error.
std::optional<EpisodeOutcome> kept_outcome(const fs::path& path, const EpisodeSpec& spec,
                                           const Condition& c) {
  std::ifstream in(path, std::ios::binary);
  if (!in) return std::nullopt;
  const json file = json::parse(in, nullptr, false);
  if (!file.is_object() || file.value("episode", json()) != episode_spec_json(spec) ||
      file.value("condition", json()) != c.name || file.contains("error") ||
      file.value("er_iterations_requested", json()) !=
          (c.er_iterations < 0 ? json("default") : json(c.er_iterations)))
    return std::nullopt;
  try {
    return outcome_of(file);
  } catch (const std::invalid_argument&) {
    return std::nullopt;
  }
}

}  // namespace

std::vector<EpisodeSpec> table_ii_episodes(const TableSpecOptions& o) {
  if (o.episodes < 1) throw std::invalid_argument("at least one episode per cell");
  const int width = std::max(2, int(std::to_string(o.episodes - 1).size()));
  std::vector<EpisodeSpec> out;
  for (Task task : kTasks) {
    for (int c = 1; c <= 2; ++c) {
      std::seed_seq seeds{uint32_t(o.seed), uint32_t(o.seed >> 32), uint32_t(task), uint32_t(c)};
      std::mt19937_64 rng(seeds);
      for (int i = 0; i < o.episodes; ++i) {
        EpisodeSpec s;
        s.goal = random_goal(task, rng);
        s.layout = random_layout(c == 1 ? "training" : "test", rng);
        const std::vector<Paraphrase> held_out =
            generate_paraphrases(instruction_meaning(s.goal), ParaphraseSplit::Test);
        s.instruction =
            held_out[std::uniform_int_distribution<size_t>(0, held_out.size() - 1)(rng)].text;
        s.seed = rng();
        s.step_limit = o.step_limit;
        s.id = std::string(task_name(task)) + "-case" + std::to_string(c) + "-" + padded(i, width);
        out.push_back(s);
      }
    }
  }
  return out;
}

std::string episode_case(const EpisodeSpec& spec) {
  for (const char* c : {"case1", "case2"})
    if (spec.id.rfind(std::string(task_name(spec.goal.task)) + "-" + c + "-", 0) == 0) return c;
  return "spec";
}

std::vector<Condition> parse_conditions(const std::string& list, int er_iterations) {
  std::vector<Condition> out;
  std::stringstream in(list);
  for (std::string name; std::getline(in, name, ',');) {
    if (name != "no-er" && name != "er")
      throw std::invalid_argument("unknown condition \"" + name + "\" (no-er or er)");
    for (const Condition& c : out)
      if (c.name == name) throw std::invalid_argument("condition " + name + " given twice");
    out.push_back({name, name == "no-er" ? 0 : er_iterations});
  }
  if (out.empty()) throw std::invalid_argument("no condition given (no-er, er)");
  return out;
}

std::string physics_cause(const std::string& reason) {
  // The reasons of tasks.cpp, which tests/sim/test_tasks.cpp pins.
  if (contains(reason, " base cube was moved")) return "base_moved";
  if (contains(reason, " cube was moved")) return "wrong_cube_moved";
  if (contains(reason, " is not held")) return "not_grasped";
  if (contains(reason, " is not high enough")) return "not_raised";
  if (contains(reason, " is still held") || contains(reason, "gripper has not let go") ||
      contains(reason, "gripper still touches"))
    return "not_released";
  if (contains(reason, " is not on the table")) return "off_table";
  if (contains(reason, " is not on the ")) return "not_on_base";
  if (contains(reason, " was only pushed, not rolled")) return "pushed_not_rolled";
  if (contains(reason, " was not rolled")) return "not_tipped";
  if (contains(reason, " is not resting")) return "not_resting";
  if (contains(reason, " is held above the table") || contains(reason, " rests on "))
    return "too_late";
  return "other";
}

InstructionCheck check_instruction(const TaskGoal& goal, const std::string& decoded) {
  InstructionCheck c;
  c.decoded = decoded;
  c.reading = interpret_instruction(decoded);
  const InstructionMeaning want = instruction_meaning(goal);
  c.task_right = c.reading && c.reading->task == want.task;
  c.colours_right = c.reading && c.reading->cube == want.cube && c.reading->base == want.base;
  return c;
}

std::string failure_cause(const EpisodeResult& result, bool er,
                          const std::optional<InstructionCheck>& check) {
  if (result.success) return "";
  if (er && check) {
    if (!check->reading) return "unreadable_instruction";
    if (!check->task_right) return "wrong_task";
    if (!check->colours_right) return "wrong_colour";
  }
  return physics_cause(result.reason);
}

namespace {

// Whether the SLV was regressed: as the server reports its iterations, else as requested (-1:
// the model's default, which takes steps).
bool regressed(const json& reported_iterations, double requested_iterations) {
  return reported_iterations.is_number() ? reported_iterations.get<double>() > 0
                                         : requested_iterations != 0;
}

}  // namespace

json evaluation_fields(const EpisodeResult& r, const Condition& condition, double seconds,
                       const std::string& error) {
  const json report = r.policy_report.is_object() ? r.policy_report : json::object();
  const json regression = report.value("regression", json::object());
  const json er = regression.value("er", json::object());
  std::optional<InstructionCheck> check;
  if (regression.contains("decoded_instruction") && regression["decoded_instruction"].is_string())
    check = check_instruction(r.spec.goal, regression["decoded_instruction"]);
  const bool er_ran = regressed(er.value("iterations", json()), condition.er_iterations);

  json f;
  f["condition"] = condition.name;
  f["case"] = episode_case(r.spec);
  f["er_iterations_requested"] =
      condition.er_iterations < 0 ? json("default") : json(condition.er_iterations);
  f["instruction"] = {{"given", r.spec.instruction},
                      {"decoded", check ? json(check->decoded) : json(nullptr)},
                      {"reading", check ? meaning_json(check->reading) : json(nullptr)},
                      {"task_right", check && check->task_right},
                      {"colours_right", check && check->colours_right}};
  f["slv"] = regression.value("slv", json());
  double norm = 0;
  if (f["slv"].is_array())
    for (const json& v : f["slv"]) norm += v.is_number() ? v.get<double>() * v.get<double>() : 0;
  f["slv_norm"] = f["slv"].is_array() ? json(std::sqrt(norm)) : json(nullptr);
  f["er_loss"] = er.value("loss", json());
  f["er_iterations"] = er.value("iterations", json());
  f["timings_ms"] = regression.value("timings_ms", json());
  f["seconds"] = seconds;
  f["model_version"] = regression.value("model_version", json());
  const std::string cause = !error.empty() ? "error" : failure_cause(r, er_ran, check);
  f["cause"] = cause.empty() ? json(nullptr) : json(cause);
  f["physics_cause"] = r.success || !error.empty() ? json(nullptr) : json(physics_cause(r.reason));
  if (!error.empty()) f["error"] = error;
  return f;
}

EpisodeOutcome outcome_of(const json& file) {
  try {
    EpisodeOutcome o;
    const json& episode = file.at("episode");
    o.id = episode.at("id").get<std::string>();
    o.task = parse_task(episode.at("task").get<std::string>());
    o.case_name = file.at("case").get<std::string>();
    o.condition = file.at("condition").get<std::string>();
    o.success = file.at("success").get<bool>();
    o.cause = file.at("cause").is_string() ? file["cause"].get<std::string>() : "";
    o.seconds = file.at("seconds").get<double>();
    const json& version = file.at("model_version");
    o.model_version = version.is_string() ? version.get<std::string>() : "";
    const json& requested = file.at("er_iterations_requested");
    o.regressed =
        o.cause != "error" &&
        regressed(file.at("er_iterations"), requested.is_number() ? requested.get<double>() : -1);
    const json& instruction = file.at("instruction");
    o.task_read_right = instruction.at("task_right").get<bool>();
    o.read_right = o.task_read_right && instruction.at("colours_right").get<bool>();
    if (file.contains("reach")) {
      const json& reach = file["reach"];
      const std::string cube = episode.at("cube").get<std::string>();
      if (const json& closest = reach.at("closest_m").at(cube); closest.is_number())
        o.closest_m = closest.get<double>();
      if (const json& close = reach.at("first_close"); close.is_object()) {
        const json& offset = close.at("tcp_offset_m").at(cube);
        o.close_miss_m = std::hypot(offset.at(0).get<double>(), offset.at(1).get<double>());
      }
    }
    if (!o.success && o.cause.empty()) throw std::invalid_argument("a failure without a cause");
    return o;
  } catch (const json::exception& e) {
    throw std::invalid_argument(std::string("not an evaluation result: ") + e.what());
  }
}

bool server_unusable(const std::exception& e) {
  const auto* http = dynamic_cast<const HttpPolicyError*>(&e);
  return http && (http->status == 0 || http->status == 401 || http->status == 503);
}

EvalReport run_evaluation(const std::vector<EpisodeSpec>& episodes, const EvalOptions& options,
                          Scene& scene, Renderer& renderer, const PolicyFactory& make_policy,
                          std::ostream& progress, const FatalError& fatal) {
  const auto start = Clock::now();
  const fs::path out(options.out);
  std::vector<fs::path> folders;
  for (const Condition& c : options.conditions) {
    folders.push_back(out / "episodes" / c.name);
    fs::create_directories(folders.back());
  }
  write_file(out / "spec.json", episode_specs_json(episodes) + "\n");

  // Every episode under every condition, in the order they run; kept ones are known up front so
  // that the ETA counts only what is left to run.
  const size_t n_conditions = options.conditions.size(), total = episodes.size() * n_conditions;
  std::vector<std::optional<EpisodeOutcome>> outcomes(total);
  EvalReport report;
  if (options.resume) {
    for (size_t i = 0; i < total; ++i) {
      const EpisodeSpec& spec = episodes[i / n_conditions];
      outcomes[i] = kept_outcome(folders[i % n_conditions] / (spec.id + ".json"), spec,
                                 options.conditions[i % n_conditions]);
      report.kept += outcomes[i].has_value();
    }
    progress << "kept " << report.kept << " of " << total << " results from an earlier run\n";
  }
  std::vector<std::unique_ptr<Policy>> policies;
  for (const Condition& c : options.conditions) policies.push_back(make_policy(c));

  double seconds_run = 0;
  const int to_run = int(total) - report.kept;
  for (size_t i = 0; i < total; ++i) {
    if (outcomes[i]) continue;
    const EpisodeSpec& spec = episodes[i / n_conditions];
    const Condition& condition = options.conditions[i % n_conditions];
    Policy& policy = *policies[i % n_conditions];
    const auto t0 = Clock::now();
    EpisodeResult r;
    std::string error;
    try {
      r = run_episode(scene, renderer, policy, spec, options.run);
    } catch (const std::exception& e) {
      if (fatal(e)) throw;
      error = e.what();
      r = EpisodeResult{};
      r.spec = spec;
      r.reason = "error: " + error;
      r.policy_report = policy.report();  // what the server answered before the failure
      // The steps done before it, as far as the policy counts them (HttpPolicy does).
      const json steps = r.policy_report.is_object()
                             ? r.policy_report.value("step_round_trip_ms", json::object())
                             : json::object();
      r.steps = steps.is_object() ? steps.value("steps", 0) : 0;
    }
    const double seconds = std::chrono::duration<double>(Clock::now() - t0).count();
    json file = result_json(r);
    file.update(evaluation_fields(r, condition, seconds, error));
    write_file(folders[i % n_conditions] / (spec.id + ".json"), json_text(file));
    outcomes[i] = outcome_of(file);

    seconds_run += seconds;
    ++report.ran;
    const double eta = seconds_run / report.ran * (to_run - report.ran);
    char timing[64];
    std::snprintf(timing, sizeof timing, "%.1f s, ETA %s", seconds, clock_text(eta).c_str());
    progress << "[" << i + 1 << "/" << total << "] " << condition.name << " " << spec.id << ": "
             << (!error.empty() ? "error (" + error + ")"
                 : r.success    ? std::string("success")
                                : "failure (" + outcomes[i]->cause + ")")
             << " after " << r.steps << " steps (" << timing << ")" << std::endl;
  }

  for (const auto& o : outcomes) report.outcomes.push_back(*o);
  RunInfo info = options.info;
  info.wall_seconds = std::chrono::duration<double>(Clock::now() - start).count();
  report.summary = summary_json(report.outcomes, info);
  report.table = table_markdown(report.outcomes);
  write_file(out / "summary.json", json_text(report.summary));
  write_file(out / "table.md", report.table);
  return report;
}

}  // namespace slv::sim
