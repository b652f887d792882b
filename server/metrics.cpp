#include "server/metrics.h"

#include <cstdio>

namespace slv::server {
namespace {

std::string number(double v) {
  char buffer[32];
  std::snprintf(buffer, sizeof buffer, "%.9g", v);
  return buffer;
}

}  // namespace

void Metrics::Histogram::observe(double seconds) {
  for (size_t i = 0; i < kBounds.size(); ++i) {
    if (seconds <= kBounds[i]) {
      ++buckets[i];
      break;
    }
  }
  ++count;
  sum += seconds;
}

void Metrics::count_request(const std::string& route, int status) {
  std::lock_guard<std::mutex> lock(mutex_);
  ++requests_[{route, status}];
}

void Metrics::observe_regression(double seconds) {
  std::lock_guard<std::mutex> lock(mutex_);
  regression_.observe(seconds);
}

void Metrics::observe_step(double seconds) {
  std::lock_guard<std::mutex> lock(mutex_);
  step_.observe(seconds);
}

void Metrics::write(std::string& out, const char* name, const char* help, const Histogram& h) {
  out += std::string("# HELP ") + name + " " + help + "\n# TYPE " + name + " histogram\n";
  uint64_t cumulative = 0;
  for (size_t i = 0; i < Histogram::kBounds.size(); ++i) {
    cumulative += h.buckets[i];
    out += std::string(name) + "_bucket{le=\"" + number(Histogram::kBounds[i]) + "\"} " +
           std::to_string(cumulative) + "\n";
  }
  out += std::string(name) + "_bucket{le=\"+Inf\"} " + std::to_string(h.count) + "\n";
  out += std::string(name) + "_sum " + number(h.sum) + "\n";
  out += std::string(name) + "_count " + std::to_string(h.count) + "\n";
}

std::string Metrics::text(size_t live_sessions, size_t evicted_sessions, size_t queue_waiting,
                          bool ready) const {
  std::lock_guard<std::mutex> lock(mutex_);
  std::string out =
      "# HELP slv_http_requests_total HTTP requests by route template and status.\n"
      "# TYPE slv_http_requests_total counter\n";
  for (const auto& [key, n] : requests_)
    out += "slv_http_requests_total{route=\"" + key.first + "\",code=\"" +
           std::to_string(key.second) + "\"} " + std::to_string(n) + "\n";
  write(out, "slv_regression_duration_seconds",
        "Time of the error regression of a request, on the inference queue.", regression_);
  write(out, "slv_step_duration_seconds", "Time of one control step, on the inference queue.",
        step_);
  out += "# HELP slv_sessions_live Server-held sessions.\n# TYPE slv_sessions_live gauge\n";
  out += "slv_sessions_live " + std::to_string(live_sessions) + "\n";
  out +=
      "# HELP slv_sessions_evicted_total Sessions that expired or were pushed out.\n"
      "# TYPE slv_sessions_evicted_total counter\n";
  out += "slv_sessions_evicted_total " + std::to_string(evicted_sessions) + "\n";
  out +=
      "# HELP slv_queue_waiting Jobs waiting for the inference queue.\n"
      "# TYPE slv_queue_waiting gauge\n";
  out += "slv_queue_waiting " + std::to_string(queue_waiting) + "\n";
  out +=
      "# HELP slv_ready 1 when the model is loaded and the server is not draining.\n"
      "# TYPE slv_ready gauge\n";
  out += std::string("slv_ready ") + (ready ? "1" : "0") + "\n";
  return out;
}

}  // namespace slv::server
