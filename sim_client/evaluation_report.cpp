// The summary and the Markdown table of an evaluation (evaluation.h), from the outcomes alone.
#include <algorithm>
#include <cstdio>
#include <map>
#include <optional>
#include <set>
#include <sstream>
#include <tuple>

#include "evaluation.h"

namespace slv::sim {
namespace {

using json = nlohmann::json;

constexpr const char* kCases[] = {"case1", "case2", "spec"};
constexpr const char* kConditions[] = {"no-er", "er"};

// The paper's Table II in percent, by task, then case 1 and 2 without and with ER.
constexpr int kPaperPercent[3][4] = {{25, 100, 25, 90}, {20, 95, 15, 90}, {5, 85, 0, 70}};

struct Cell {
  int successes = 0, episodes = 0;
  std::map<std::string, int> causes;
};

using Key = std::tuple<Task, std::string, std::string>;  // task, case, condition

std::map<Key, Cell> cells_of(const std::vector<EpisodeOutcome>& outcomes) {
  std::map<Key, Cell> cells;
  for (const EpisodeOutcome& o : outcomes) {
    Cell& c = cells[{o.task, o.case_name, o.condition}];
    ++c.episodes;
    c.successes += o.success;
    if (!o.success) ++c.causes[o.cause];
  }
  return cells;
}

// The failures of one task under one condition, over every case.
struct TaskFailures {
  int episodes = 0, failures = 0;
  std::map<std::string, int> causes;
};

// The episodes of one task under one condition, over every case.
std::vector<const EpisodeOutcome*> episodes_of(const std::vector<EpisodeOutcome>& outcomes,
                                               Task task, const std::string& condition) {
  std::vector<const EpisodeOutcome*> out;
  for (const EpisodeOutcome& o : outcomes)
    if (o.task == task && o.condition == condition) out.push_back(&o);
  return out;
}

TaskFailures task_failures(const std::vector<EpisodeOutcome>& outcomes, Task task,
                           const std::string& condition) {
  TaskFailures f;
  for (const EpisodeOutcome* o : episodes_of(outcomes, task, condition)) {
    ++f.episodes;
    if (!o->success) ++f.failures, ++f.causes[o->cause];
  }
  return f;
}

// Causes by count, most frequent first, then by name.
std::vector<std::pair<std::string, int>> ranked(const std::map<std::string, int>& causes) {
  std::vector<std::pair<std::string, int>> out(causes.begin(), causes.end());
  std::stable_sort(out.begin(), out.end(),
                   [](const auto& a, const auto& b) { return a.second > b.second; });
  return out;
}

std::string capitalised(const char* name) {
  std::string s = name;
  s[0] = char(s[0] - 'a' + 'A');
  return s;
}

std::string case_title(const std::string& c) {
  return c == "case1" ? "Case 1" : c == "case2" ? "Case 2" : "Spec";
}

std::string condition_title(const std::string& c) {
  return c == "no-er" ? "without ER" : "with ER";
}

std::string header(const std::vector<std::string>& cases) {
  std::string top = "| Task |", rule = "|---|";
  for (const std::string& c : cases) {
    for (const char* condition : kConditions) {
      top += " " + case_title(c) + " " + condition_title(condition) + " |";
      rule += "---|";
    }
  }
  return top + "\n" + rule + "\n";
}

std::string count_cell(const Cell* c) {
  if (c == nullptr || c->episodes == 0) return "–";
  char buffer[64];
  std::snprintf(buffer, sizeof buffer, "%d/%d (%.0f %%)", c->successes, c->episodes,
                100.0 * c->successes / c->episodes);
  return buffer;
}

// How the regression read the instructions of one task's episodes (every task's when none) in
// one case ("all": every case), and how the episodes ended either way. Only episodes whose
// regression took a step count: with none the decoded instruction is the zero SLV's, and an
// episode whose request failed may have none.
struct Reading {
  int episodes = 0, task_right = 0, both_right = 0;
  int done_read_right = 0, done_read_wrong = 0;  // read right: the task and the colours
};

Reading reading_of(const std::vector<EpisodeOutcome>& outcomes, std::optional<Task> task,
                   const std::string& c) {
  Reading r;
  for (const EpisodeOutcome& o : outcomes) {
    if (!o.regressed || (task && o.task != *task) || (c != "all" && o.case_name != c)) continue;
    ++r.episodes;
    r.task_right += o.task_read_right;
    r.both_right += o.read_right;
    (o.read_right ? r.done_read_right : r.done_read_wrong) += o.success;
  }
  return r;
}

std::string fraction(int k, int n) {
  return std::to_string(k) + "/" + std::to_string(n);
}

std::string centimetres(double metres) {
  char buffer[32];
  std::snprintf(buffer, sizeof buffer, "%.1f cm", 100 * metres);
  return buffer;
}

}  // namespace

json summary_json(const std::vector<EpisodeOutcome>& outcomes, const RunInfo& info) {
  const std::map<Key, Cell> cells = cells_of(outcomes);
  json cell_list = json::array();
  for (Task task : kTasks) {
    for (const char* c : kCases) {
      for (const char* condition : kConditions) {
        const auto it = cells.find({task, c, condition});
        if (it == cells.end()) continue;
        cell_list.push_back({{"task", task_name(task)},
                             {"case", c},
                             {"condition", condition},
                             {"successes", it->second.successes},
                             {"episodes", it->second.episodes},
                             {"failure_causes", it->second.causes}});
      }
    }
  }
  json by_task = json::array();
  for (Task task : kTasks) {
    for (const char* condition : kConditions) {
      const TaskFailures f = task_failures(outcomes, task, condition);
      if (f.episodes == 0) continue;
      by_task.push_back({{"task", task_name(task)},
                         {"condition", condition},
                         {"episodes", f.episodes},
                         {"failures", f.failures},
                         {"failure_causes", f.causes}});
    }
  }
  json reading = json::array();
  for (Task task : kTasks) {
    for (const char* c : kCases) {
      const Reading r = reading_of(outcomes, task, c);
      if (r.episodes == 0) continue;
      reading.push_back({{"task", task_name(task)},
                         {"case", c},
                         {"episodes", r.episodes},
                         {"task_right", r.task_right},
                         {"task_and_colours_right", r.both_right},
                         {"successes_read_right", r.done_read_right},
                         {"successes_read_wrong", r.done_read_wrong}});
    }
  }
  std::set<std::string> versions;
  int successes = 0;
  double episode_seconds = 0;
  for (const EpisodeOutcome& o : outcomes) {
    if (!o.model_version.empty()) versions.insert(o.model_version);
    successes += o.success;
    episode_seconds += o.seconds;
  }
  return {{"cells", cell_list},
          {"failure_causes", by_task},
          {"reading", reading},
          {"episodes", outcomes.size()},
          {"successes", successes},
          {"model_versions", versions},
          {"server", info.server},
          {"episodes_from", info.from_spec_file ? "spec file" : "table_ii"},
          {"seed", info.seed},
          {"wall_seconds", info.wall_seconds},
          {"episode_seconds", episode_seconds}};
}

std::string table_markdown(const std::vector<EpisodeOutcome>& outcomes) {
  const std::map<Key, Cell> cells = cells_of(outcomes);
  std::vector<std::string> cases = {"case1", "case2"};
  for (const EpisodeOutcome& o : outcomes) {
    if (o.case_name == "spec") {
      cases.push_back("spec");
      break;
    }
  }
  std::ostringstream md;
  md << "## Success rates\n\n" << header(cases);
  for (Task task : kTasks) {
    md << "| " << capitalised(task_name(task)) << " |";
    for (const std::string& c : cases) {
      for (const char* condition : kConditions) {
        const auto it = cells.find({task, c, condition});
        md << " " << count_cell(it == cells.end() ? nullptr : &it->second) << " |";
      }
    }
    md << "\n";
  }

  md << "\n## The paper's Table II (success rate, %)\n\n" << header({"case1", "case2"});
  for (size_t t = 0; t < std::size(kTasks); ++t) {
    md << "| " << capitalised(task_name(kTasks[t])) << " |";
    for (int v : kPaperPercent[t]) md << " " << v << " |";
    md << "\n";
  }

  md << "\n## Failure causes\n\n| Task | Condition | Failures | Causes |\n|---|---|---|---|\n";
  for (Task task : kTasks) {
    for (const char* condition : kConditions) {
      const TaskFailures f = task_failures(outcomes, task, condition);
      if (f.episodes == 0) continue;
      std::string list;
      for (const auto& [cause, n] : ranked(f.causes))
        list += (list.empty() ? "" : ", ") + cause + " " + std::to_string(n);
      md << "| " << capitalised(task_name(task)) << " | " << condition_title(condition) << " | "
         << f.failures << "/" << f.episodes << " | " << (list.empty() ? "–" : list) << " |\n";
    }
  }
  // Roll pushes with the hand closed from the start, so where it first closed says nothing there.
  md << "\n## How near the hand came to the named cube\n\nFrom the result files' `reach`: the "
        "TCP's closest distance to the cube's centre, and its horizontal distance from it when "
        "the policy first told the gripper to close (Lift and Stack; Roll pushes with a closed "
        "hand).\n\n| Task | Condition | Episodes | Median closest | Closed | Closed within 2 cm | "
        "Median miss at the close |\n|---|---|---|---|---|---|---|\n";
  for (Task task : kTasks) {
    for (const char* condition : kConditions) {
      const std::vector<const EpisodeOutcome*> episodes = episodes_of(outcomes, task, condition);
      if (episodes.empty()) continue;
      std::vector<double> closest, misses;
      for (const EpisodeOutcome* o : episodes) {
        if (o->closest_m) closest.push_back(*o->closest_m);
        if (o->close_miss_m) misses.push_back(*o->close_miss_m);
      }
      md << "| " << capitalised(task_name(task)) << " | " << condition_title(condition) << " | "
         << episodes.size() << " | " << (closest.empty() ? "–" : centimetres(median(closest)))
         << " | ";
      if (task == Task::Roll) {
        md << "– | – | – |\n";
        continue;
      }
      const auto within =
          std::count_if(misses.begin(), misses.end(), [](double m) { return m <= kCubeHalfSize; });
      md << misses.size() << " | " << within << " | "
         << (misses.empty() ? "–" : centimetres(median(misses))) << " |\n";
    }
  }
  // Read right or not, with ER: whether a case is limited by the reading or by the motion.
  const auto reading_row = [&](const std::string& task, const std::string& c, const Reading& r) {
    md << "| " << task << " | " << c << " | " << fraction(r.task_right, r.episodes) << " | "
       << fraction(r.both_right, r.episodes) << " | " << fraction(r.done_read_right, r.both_right)
       << " | " << fraction(r.done_read_wrong, r.episodes - r.both_right) << " |\n";
  };
  if (const Reading all = reading_of(outcomes, std::nullopt, "all"); all.episodes > 0) {
    md << "\n## The regression's reading\n\nWith ER (the episodes whose regression took a step and "
          "whose requests all succeeded): whether the decoded instruction names the episode's "
          "task, and its task and colours (read right), and the successes of the episodes read "
          "right and of the others.\n\n| Task | Case | Task right | Task and "
          "colours right | Done when read right | Done otherwise |\n|---|---|---|---|---|---|\n";
    for (Task task : kTasks) {
      for (const std::string& c : cases) {
        const Reading r = reading_of(outcomes, task, c);
        if (r.episodes > 0) reading_row(capitalised(task_name(task)), case_title(c), r);
      }
    }
    reading_row("All", "all", all);
  }
  // A resumed run may keep results that another model gave: the table says so.
  std::set<std::string> versions;
  for (const EpisodeOutcome& o : outcomes)
    versions.insert(o.model_version.empty() ? "?" : o.model_version);
  md << "\n"
     << (versions.size() > 1
             ? "**Results of " + std::to_string(versions.size()) + " model versions:**"
             : std::string("Model version:"));
  for (const std::string& v : versions) md << " `" << v << "`";
  md << "\n";
  return md.str();
}

}  // namespace slv::sim
