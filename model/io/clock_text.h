// A duration as a clock reads it, for the progress lines of slv-train and slv-sim.
#pragma once

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <string>

namespace slv {

// "1:05:09" from an hour on, "5:09" below it; negative durations read 0:00.
inline std::string clock_text(double seconds) {
  const long s = std::lround(std::max(0.0, seconds));
  char text[32];
  if (s >= 3600)
    std::snprintf(text, sizeof text, "%ld:%02ld:%02ld", s / 3600, s / 60 % 60, s % 60);
  else
    std::snprintf(text, sizeof text, "%ld:%02ld", s / 60, s % 60);
  return text;
}

}  // namespace slv
