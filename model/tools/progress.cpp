#include "tools/progress.h"

#include <unistd.h>

#include <cstdio>
#include <ctime>
#include <iostream>
#include <nlohmann/json.hpp>
#include <sstream>
#include <stdexcept>

#include "io/clock_text.h"

namespace slv::tools {
namespace {

using json = nlohmann::json;
using ordered_json = nlohmann::ordered_json;  // log lines read epoch first, then the terms

std::string utc_now() {
  const std::time_t now = std::time(nullptr);
  std::tm tm{};
  gmtime_r(&now, &tm);
  char text[32];
  std::strftime(text, sizeof text, "%Y-%m-%dT%H:%M:%SZ", &tm);
  return text;
}

}  // namespace

Progress::Progress(const std::string& log_path, int first_epoch, int total_epochs)
    : log_(log_path, std::ios::app),
      log_path_(log_path),
      first_epoch_(first_epoch),
      total_epochs_(total_epochs),
      terminal_(isatty(fileno(stderr))) {
  if (!log_) throw std::runtime_error(log_path + ": cannot open the log for writing");
}

Progress::~Progress() {
  if (drawn_) std::cerr << '\n';
}

void Progress::epoch(int epoch, const Terms& terms, double seconds) {
  ordered_json line = {{"epoch", epoch}, {"epochs", total_epochs_}};
  for (const auto& [name, value] : terms) line[name] = value;
  line["seconds"] = seconds;
  line["wall_clock"] = utc_now();
  log_ << line.dump() << '\n' << std::flush;
  if (!log_) throw std::runtime_error(log_path_ + ": cannot write the log");

  const double elapsed =
      std::chrono::duration<double>(std::chrono::steady_clock::now() - start_).count();
  const double per_epoch = elapsed / (epoch - first_epoch_ + 1);
  std::ostringstream text;
  text.precision(4);
  text << "epoch " << epoch << "/" << total_epochs_;
  for (const auto& [name, value] : terms) text << "  " << name << " " << value;
  text << "  elapsed " << clock_text(elapsed) << "  ETA "
       << clock_text(per_epoch * (total_epochs_ - epoch));
  if (terminal_) {
    std::cerr << '\r' << text.str() << "\x1b[K" << std::flush;  // erase what the last line left
    drawn_ = true;
  } else {
    std::cerr << text.str() << std::endl;
  }
}

KeptLog keep_log_until(const std::string& log_path, int epochs) {
  std::vector<std::string> kept;
  KeptLog result;
  int latest = 0;
  std::ifstream in(log_path);
  for (std::string text; epochs > 0 && std::getline(in, text);) {
    const ordered_json line = ordered_json::parse(text, nullptr, /*allow_exceptions=*/false);
    if (!line.is_object() || !line.value("epoch", ordered_json()).is_number_integer()) continue;
    const int epoch = line["epoch"].get<int>();
    if (epoch > epochs) continue;
    result.epoch_seconds.push_back(line.value("seconds", 0.0));
    kept.push_back(text);
    if (epoch < latest) continue;
    latest = epoch;
    result.last.clear();
    for (const auto& [key, value] : line.items()) {
      if (key != "epoch" && key != "epochs" && key != "seconds" && value.is_number())
        result.last.emplace_back(key, value.get<double>());
    }
  }
  in.close();
  std::ofstream out(log_path, std::ios::trunc);
  for (const std::string& text : kept) out << text << '\n';
  if (!out) throw std::runtime_error(log_path + ": cannot write the log");
  return result;
}

}  // namespace slv::tools
