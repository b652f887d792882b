// Running a command line from a test: the tests that drive the project's binaries (slv-server,
// slv-sim, slv-train, the README's scripts) through a shell.
#pragma once

#include <sys/wait.h>

#include <cstdlib>
#include <string>

namespace slv::test {

// Runs `command` with /bin/sh; its exit status, or -1 when the shell could not run or a signal
// ended it (so a crash never reads as a success or as a particular exit code).
inline int exit_status(const std::string& command) {
  const int status = std::system(command.c_str());
  return status != -1 && WIFEXITED(status) ? WEXITSTATUS(status) : -1;
}

}  // namespace slv::test
