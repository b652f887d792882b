// Prometheus metrics in the text exposition format 0.0.4: requests by route template and status,
// latency histograms of the error regression and of steps, and gauges for live sessions, the
// inference queue and readiness. Labels are route templates, never session ids.
#pragma once

#include <array>
#include <map>
#include <mutex>
#include <string>
#include <utility>

namespace slv::server {

class Metrics {
 public:
  void count_request(const std::string& route, int status);
  void observe_regression(double seconds);
  void observe_step(double seconds);

  // The whole exposition; the session, queue and readiness figures are the caller's, read at
  // scrape time.
  std::string text(size_t live_sessions, size_t evicted_sessions, size_t queue_waiting,
                   bool ready) const;

 private:
  struct Histogram {
    static constexpr std::array<double, 12> kBounds = {0.0005, 0.001, 0.0025, 0.005, 0.01, 0.025,
                                                       0.05,   0.1,   0.25,   0.5,   1,    2.5};
    std::array<uint64_t, kBounds.size()> buckets{};  // not cumulative; summed when written
    uint64_t count = 0;
    double sum = 0;
    void observe(double seconds);
  };
  static void write(std::string& out, const char* name, const char* help, const Histogram& h);

  mutable std::mutex mutex_;
  std::map<std::pair<std::string, int>, uint64_t> requests_;
  Histogram regression_, step_;
};

}  // namespace slv::server
