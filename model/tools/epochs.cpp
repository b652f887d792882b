#include "tools/epochs.h"

#include <algorithm>
#include <chrono>
#include <filesystem>
#include <stdexcept>

namespace slv::tools {

Outcome train_epochs(const Schedule& s, const EpochHooks& hooks) {
  namespace fs = std::filesystem;
  const std::string checkpoint = (fs::path(s.out) / kCheckpoint).string();
  const std::string log = (fs::path(s.out) / kLog).string();
  int done = 0;
  if (s.resume) {
    if (!fs::is_regular_file(checkpoint)) {
      throw std::runtime_error(checkpoint + ": no checkpoint to resume from");
    }
    done = hooks.load(checkpoint);
  }
  std::error_code ec;
  fs::create_directories(s.out, ec);
  if (ec) throw std::runtime_error(s.out + ": cannot create the output folder: " + ec.message());
  const KeptLog kept = keep_log_until(log, done);
  Outcome outcome{kept.epoch_seconds, kept.last};
  Progress progress(log, done + 1, s.epochs);
  for (int epoch = done + 1; epoch <= s.epochs; ++epoch) {
    const auto start = std::chrono::steady_clock::now();
    outcome.last = hooks.run();
    const double seconds =
        std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
    outcome.epoch_seconds.push_back(seconds);
    progress.epoch(epoch, outcome.last, seconds);
    if (epoch % s.checkpoint_every == 0 || epoch == s.epochs) {
      // Written aside and renamed (write_file_bytes): an interrupted write keeps the last one.
      hooks.save(checkpoint);
    }
  }
  return outcome;
}

EpochTimes epoch_times(std::vector<double> seconds) {
  EpochTimes t;
  if (seconds.empty()) return t;
  std::sort(seconds.begin(), seconds.end());
  for (double s : seconds) t.total += s;
  t.median = seconds[seconds.size() / 2];
  t.longest = seconds.back();
  return t;
}

}  // namespace slv::tools
