// Whole-file writes: a file is replaced whole, a link or a pipe is written in place, and a write
// that fails, before or in the middle, leaves the old file and no partial one.
#include <fcntl.h>
#include <gmock/gmock.h>
#include <gtest/gtest.h>
#include <sys/resource.h>
#include <sys/stat.h>
#include <unistd.h>

#include <csignal>
#include <filesystem>
#include <stdexcept>
#include <string>

#include "io/files.h"

namespace slv {
namespace {

namespace fs = std::filesystem;

fs::path fresh_dir(const std::string& name) {
  const fs::path dir = fs::path(testing::TempDir()) / name;
  fs::remove_all(dir);
  fs::create_directories(dir);
  return dir;
}

TEST(WriteFileBytes, ReplacesTheFileWholeAndLeavesNoPartialFile) {
  const fs::path dir = fresh_dir("write_file_replaces");
  const std::string path = (dir / "a.bin").string();
  write_file_bytes(path, "a longer first text", 19);
  write_file_bytes(path, "short", 5);
  EXPECT_EQ(read_file_bytes(path), "short");
  EXPECT_FALSE(fs::exists(path + ".partial"));
  EXPECT_EQ(std::distance(fs::directory_iterator(dir), fs::directory_iterator()), 1);
}

// A link (as /dev/stdout is) is written through, not replaced by a file.
TEST(WriteFileBytes, WritesThroughALink) {
  const fs::path dir = fresh_dir("write_file_link");
  write_file_bytes((dir / "target").string(), "old", 3);
  fs::create_symlink(dir / "target", dir / "link");
  write_file_bytes((dir / "link").string(), "new", 3);
  EXPECT_TRUE(fs::is_symlink(dir / "link"));
  EXPECT_EQ(read_file_bytes((dir / "target").string()), "new");
  EXPECT_FALSE(fs::exists(dir / "link.partial"));
}

// A pipe (as /dev/stdout can be) is written, not replaced by a file.
TEST(WriteFileBytes, WritesAPipeInPlace) {
  const fs::path fifo = fresh_dir("write_file_fifo") / "out";
  ASSERT_EQ(mkfifo(fifo.c_str(), 0600), 0);
  const int reader = open(fifo.c_str(), O_RDONLY | O_NONBLOCK);  // lets the writer open it
  ASSERT_GE(reader, 0);
  write_file_bytes(fifo.string(), "abc", 3);
  char got[8] = {};
  EXPECT_EQ(read(reader, got, sizeof got), 3);
  close(reader);
  EXPECT_EQ(std::string(got), "abc");
  EXPECT_TRUE(fs::is_fifo(fifo));
  EXPECT_FALSE(fs::exists(fifo.string() + ".partial"));
}

TEST(WriteFileBytes, WritingOverAFolderOrIntoAMissingOneThrowsAndChangesNothing) {
  const fs::path dir = fresh_dir("write_file_fails");
  // A folder where the file should go.
  const fs::path target = dir / "checkpoint.safetensors";
  fs::create_directories(target / "inside");
  try {
    write_file_bytes(target.string(), "new", 3);
    FAIL() << "writing over a folder did not throw";
  } catch (const std::runtime_error& e) {
    EXPECT_THAT(e.what(), testing::HasSubstr("checkpoint.safetensors: cannot be written"));
  }
  EXPECT_TRUE(fs::is_directory(target / "inside"));
  EXPECT_FALSE(fs::exists(target.string() + ".partial"));
  // A folder that does not exist: nothing can be written at all.
  EXPECT_THROW(write_file_bytes((dir / "missing" / "a.bin").string(), "x", 1), std::runtime_error);
}

// A write cut off after 16 bytes (the file size limit, as a full disk would) keeps the old file:
// written in place, it would be left as the new file's first 16 bytes.
TEST(WriteFileBytes, AWriteCutOffInTheMiddleKeepsTheOldFile) {
  const fs::path dir = fresh_dir("write_file_cut_off");
  const std::string path = (dir / "checkpoint.safetensors").string();
  write_file_bytes(path, "old content", 11);
  rlimit before{};
  ASSERT_EQ(getrlimit(RLIMIT_FSIZE, &before), 0);
  rlimit small = before;
  small.rlim_cur = 16;
  const auto previous_handler = std::signal(SIGXFSZ, SIG_IGN);  // EFBIG instead of the signal
  ASSERT_EQ(setrlimit(RLIMIT_FSIZE, &small), 0);
  const std::string text(64, 'n');
  EXPECT_THROW(write_file_bytes(path, text.data(), text.size()), std::runtime_error);
  setrlimit(RLIMIT_FSIZE, &before);
  std::signal(SIGXFSZ, previous_handler);
  EXPECT_EQ(read_file_bytes(path), "old content");
  EXPECT_FALSE(fs::exists(path + ".partial"));
}

}  // namespace
}  // namespace slv
