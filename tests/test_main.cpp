// The main() of every test binary: the process set-up the project's programs
// do (see retain_freed_memory), then GoogleTest. Tests run on one thread:
// CTest runs several test binaries at once, and OpenMP teams competing for
// the same cores wait on each other at every parallel region (measured: 10x
// slower); the multi-threaded paths have their own tests.
#include <gtest/gtest.h>

#include "autodiff/tape.h"

int main(int argc, char** argv) {
  slv::retain_freed_memory();
  slv::set_num_threads(1);
  testing::InitGoogleTest(&argc, argv);
  return RUN_ALL_TESTS();
}
