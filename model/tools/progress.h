// Training output of slv-train: a one-line progress display on stderr and a JSON-lines log with
// one object per epoch.
#pragma once

#include <chrono>
#include <fstream>
#include <string>
#include <utility>
#include <vector>

namespace slv::tools {

// The loss terms of one epoch, in display order ("total", "joint", ... or "loss", ...).
using Terms = std::vector<std::pair<std::string, double>>;

class Progress {
 public:
  // Appends to the log at `log_path`; epochs first_epoch..total_epochs are still to run.
  Progress(const std::string& log_path, int first_epoch, int total_epochs);
  ~Progress();
  Progress(const Progress&) = delete;
  Progress& operator=(const Progress&) = delete;

  // Reports a finished epoch: redraws the line on a terminal (one line per epoch otherwise) and
  // logs {"epoch", "epochs", every term, "seconds", "wall_clock"}.
  void epoch(int epoch, const Terms& terms, double seconds);

 private:
  std::ofstream log_;
  std::string log_path_;
  int first_epoch_, total_epochs_;
  bool terminal_;
  bool drawn_ = false;  // a line without its newline is on the terminal
  std::chrono::steady_clock::time_point start_ = std::chrono::steady_clock::now();
};

// What the kept lines of a log say: the seconds their epochs took, and the terms of the latest.
struct KeptLog {
  std::vector<double> epoch_seconds;  // of each kept epoch, in the log's order
  Terms last;
};

// Keeps the log's lines of epochs 1..epochs (what a checkpoint has seen) and drops the rest, so a
// resumed run does not log an epoch twice; epochs = 0 empties it.
KeptLog keep_log_until(const std::string& log_path, int epochs);

}  // namespace slv::tools
