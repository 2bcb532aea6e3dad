#include "common/file_util.h"

#include <gtest/gtest.h>

#include "tests/test_support.h"

#include <signal.h>

#include <cerrno>
#include <filesystem>
#include <fstream>

#include "common/check.h"

namespace fs = std::filesystem;

namespace bbc {
namespace {

using testing_support::ThrowsErrorWith;

std::string Fresh(const std::string& name) { return testing_support::FreshDir("file_util_" + name, false); }

TEST(WriteFileAtomic, WritesAndLeavesNoTemporary) {
  const std::string folder = Fresh("atomic");
  CreateDirectories(folder);
  WriteFileAtomic(folder + "/a.txt", "first");
  WriteFileAtomic(folder + "/a.txt", "second");
  EXPECT_EQ(ReadFile(folder + "/a.txt"), "second");
  EXPECT_EQ(testing_support::CountEntries(folder), 1u);
  EXPECT_TRUE(ThrowsErrorWith([&] { WriteFileAtomic(folder + "/missing/b.txt", "x"); },
                              "missing/b.txt: cannot write: folder '"));
  EXPECT_TRUE(ThrowsErrorWith([&] { ReadFile(folder + "/nothing.txt"); },
                              "nothing.txt: cannot open: No such file or directory"));
}

// A pid no process has on this host (for leftovers of a "killed" run).
long DeadPid() {
  for (long pid = 4000000; pid > 1000; pid -= 7919) {
    if (::kill(static_cast<pid_t>(pid), 0) != 0 && errno == ESRCH) return pid;
  }
  return -1;
}

// What kill -9 leaves (a temporary file, a staging folder, an old output moved aside) is
// cleaned up by the next write into the same place; what a live process has is not touched.
TEST(Leftovers, OfDeadProcessesAreRemovedOrRestored) {
  const long dead = DeadPid();
  ASSERT_GT(dead, 0);
  const std::string folder = Fresh("leftovers");
  CreateDirectories(folder);
  const std::string stale = folder + "/.a.txt.tmp-" + std::to_string(dead) + "-0";
  const std::string live = folder + "/.a.txt.tmp-1-0";  // pid 1 runs
  std::ofstream(stale) << "half";
  std::ofstream(live) << "busy";
  WriteFileAtomic(folder + "/a.txt", "whole");
  EXPECT_FALSE(fs::exists(stale));
  EXPECT_TRUE(fs::exists(live));
  EXPECT_EQ(ReadFile(folder + "/a.txt"), "whole");

  // A staging folder of a dead run goes; an old output moved aside just before the crash
  // comes back when the output is missing.
  const std::string out = folder + "/run";
  CreateDirectories(out + ".partial-" + std::to_string(dead) + "-3");
  CreateDirectories(out + ".old-" + std::to_string(dead) + "-4");
  std::ofstream(out + ".old-" + std::to_string(dead) + "-4/result.txt") << "days of work";
  {
    StagingDir staging(out, /*replace=*/true);
    EXPECT_FALSE(fs::exists(out + ".partial-" + std::to_string(dead) + "-3"));
    EXPECT_FALSE(fs::exists(out + ".old-" + std::to_string(dead) + "-4"));
    EXPECT_EQ(ReadFile(out + "/result.txt"), "days of work");
  }
  // Not committed: the restored output stays.
  EXPECT_EQ(ReadFile(out + "/result.txt"), "days of work");
  // Without replace the restored output is "exists", as any other.
  EXPECT_TRUE(
      ThrowsErrorWith([&] { StagingDir(out, false); }, "run: output folder exists (use --overwrite to replace it)"));
  EXPECT_EQ(RemoveStaleLeftovers(folder, ".a.txt.tmp-"), 0);
}

TEST(CreateDirectories, FailsWhenAFileIsInTheWay) {
  const std::string folder = Fresh("blocked");
  CreateDirectories(folder);
  WriteFileAtomic(folder + "/file", "x");
  try {
    CreateDirectories(folder + "/file/sub");
    FAIL() << "expected an error";
  } catch (const Error& e) {
    EXPECT_NE(std::string(e.what()).find(folder + "/file/sub"), std::string::npos) << e.what();
  }
}

TEST(StagingDir, UncommittedOutputVanishesAndOldOutputSurvives) {
  const std::string parent = Fresh("staging");
  const std::string out = parent + "/out";
  CreateDirectories(out);
  WriteFileAtomic(out + "/old.txt", "old");
  {
    StagingDir staging(out, /*replace=*/true);
    WriteFileAtomic(staging.path() + "/new.txt", "new");
    // No Commit(): as if an error happened half-way.
  }
  EXPECT_EQ(ReadFile(out + "/old.txt"), "old");
  EXPECT_FALSE(fs::exists(out + "/new.txt"));
  EXPECT_EQ(testing_support::CountEntries(parent), 1u) << "the partial folder must be removed";
}

TEST(StagingDir, CommitReplacesOnlyWhenAllowed) {
  const std::string parent = Fresh("commit");
  const std::string out = parent + "/out";
  {
    StagingDir staging(out, false);
    WriteFileAtomic(staging.path() + "/a.txt", "a");
    staging.Commit();
  }
  EXPECT_EQ(ReadFile(out + "/a.txt"), "a");
  EXPECT_TRUE(
      ThrowsErrorWith([&] { StagingDir(out, false); }, "out: output folder exists (use --overwrite to replace it)"));
  {
    StagingDir staging(out, true);
    WriteFileAtomic(staging.path() + "/b.txt", "b");
    staging.Commit();
  }
  EXPECT_FALSE(fs::exists(out + "/a.txt"));
  EXPECT_EQ(ReadFile(out + "/b.txt"), "b");
  EXPECT_EQ(testing_support::CountEntries(parent), 1u);
}

}  // namespace
}  // namespace bbc
