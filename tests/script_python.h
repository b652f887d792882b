// The interpreter of the tests that run the project's Python scripts (scripts/report.py and the
// scripts that use its readers): Debian's python3 as CMake found it (SLV_PYTHON3), or the one
// named by SLV_REPORT_PYTHON.
#pragma once

#include <cstdlib>
#include <filesystem>
#include <string>

#include "exit_status.h"

namespace slv::test {

inline std::string python() {
  const char* chosen = std::getenv("SLV_REPORT_PYTHON");
  return chosen && *chosen ? chosen : SLV_PYTHON3;
}

// Whether it has the packages report.py imports (scripts/install-deps.sh installs them); its
// error, if not, goes to `log`.
inline bool has_plotting(const std::filesystem::path& log) {
  return exit_status(python() + " -c 'import matplotlib, numpy, PIL' > " + log.string() +
                     " 2>&1") == 0;
}

}  // namespace slv::test
