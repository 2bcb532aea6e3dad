#include "common/file_util.h"

#include <gtest/gtest.h>

#include <signal.h>
#include <sys/wait.h>
#include <unistd.h>

#include "tests/support/test_support.h"

#include <signal.h>

#include <cerrno>
#include <chrono>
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

// What kill -9 leaves (a temporary file, a staging folder, an old output moved aside) is
// cleaned up by the next write into the same place; what a live writer holds is not touched.
// A leftover is stale exactly when nobody holds its lock: the PID in its name says nothing (a
// killed writer can linger as a zombie, and PIDs are reused), so the names here carry live
// PIDs (1 and this process's) and only the locks differ.
TEST(Leftovers, UnheldOnesAreRemovedOrRestoredWhateverThePidInTheirName) {
  const std::string folder = Fresh("leftovers");
  CreateDirectories(folder);
  const std::string me = std::to_string(::getpid());
  const std::string stale = folder + "/.a.txt.tmp-1-0";       // pid 1 runs, but holds nothing
  const std::string mine = folder + "/.a.txt.tmp-" + me + "-77";  // ours, not held either
  const std::string live = folder + "/.a.txt.tmp-1-1";
  std::ofstream(stale) << "half";
  std::ofstream(mine) << "half";
  HeldPath writer(live, /*folder=*/false);  // a live writer's file
  ASSERT_TRUE(writer.held());
  EXPECT_FALSE(HeldPath::Existing(live).held()) << "a second hold of a held path must fail";
  WriteFileAtomic(folder + "/a.txt", "whole");
  EXPECT_FALSE(fs::exists(stale));
  EXPECT_FALSE(fs::exists(mine));
  EXPECT_TRUE(fs::exists(live));
  EXPECT_EQ(ReadFile(folder + "/a.txt"), "whole");
  // The writer lets go (it died): the next write removes it.
  writer.Release();
  WriteFileAtomic(folder + "/a.txt", "again");
  EXPECT_FALSE(fs::exists(live));

  // A staging folder of a dead run goes; an old output moved aside just before the crash
  // comes back when the output is missing; a live run's staging folder stays.
  const std::string out = folder + "/run";
  CreateDirectories(out + ".partial-1-3");
  CreateDirectories(out + ".old-1-4");
  std::ofstream(out + ".old-1-4/result.txt") << "days of work";
  std::ofstream(out + ".old-1-4/" + kOutputMarker) << "";  // it was an output of ours
  {
    StagingDir other(out, /*replace=*/true);  // a live run into the same place
    // A second run into it is refused while the first lives (OutputLock).
    EXPECT_TRUE(testing_support::ThrowsErrorWith([&] { StagingDir staging(out, /*replace=*/true); },
                                                 "another bbc run is writing this output now"));
    EXPECT_FALSE(fs::exists(out + ".partial-1-3"));
    EXPECT_FALSE(fs::exists(out + ".old-1-4"));
    EXPECT_TRUE(fs::is_directory(other.path())) << "a live staging folder was taken for a leftover";
    EXPECT_EQ(ReadFile(out + "/result.txt"), "days of work");
  }
  // Not committed: the restored output stays.
  EXPECT_EQ(ReadFile(out + "/result.txt"), "days of work");
  // Without replace the restored output is "exists", as any other.
  EXPECT_TRUE(
      ThrowsErrorWith([&] { StagingDir(out, false); }, "run: output folder exists (use --overwrite to replace it)"));
  EXPECT_EQ(RemoveStaleLeftovers(folder, ".a.txt.tmp-"), 0);
  // Names that are not ours are never touched.
  std::ofstream(folder + "/.a.txt.tmp-notes") << "mine";
  EXPECT_EQ(RemoveStaleLeftovers(folder, ".a.txt.tmp-"), 0);
  EXPECT_TRUE(fs::exists(folder + "/.a.txt.tmp-notes"));
}

// A writer killed between creating its path and locking it (HeldPath's "<pid>-<n>.new" name,
// the named way a folder or a file without O_TMPFILE takes) left it unheld: it goes once it is
// a minute old; a younger one may be a live writer's, about to be locked, and stays. A file
// HeldPath makes appears at its name already held and leaves no ".new" behind.
TEST(Leftovers, ACreatingNameGoesOnceItIsOldAndUnheld) {
  const std::string folder = Fresh("creating");
  CreateDirectories(folder);
  const std::string old_file = folder + "/.c.txt.tmp-1-5.new", young_file = folder + "/.c.txt.tmp-1-6.new";
  const std::string old_folder = folder + "/run.partial-1-7.new";
  std::ofstream(old_file) << "half";
  std::ofstream(young_file) << "half";
  CreateDirectories(old_folder);
  const auto two_minutes_ago = fs::file_time_type::clock::now() - std::chrono::minutes(2);
  fs::last_write_time(old_file, two_minutes_ago);
  fs::last_write_time(old_folder, two_minutes_ago);
  EXPECT_EQ(RemoveStaleLeftovers(folder, ".c.txt.tmp-"), 1);
  EXPECT_FALSE(fs::exists(old_file));
  EXPECT_TRUE(fs::exists(young_file));
  EXPECT_EQ(RemoveStaleLeftovers(folder, "run.partial-"), 1);
  EXPECT_FALSE(fs::exists(old_folder));
  // Held and old: kept.
  const std::string held_name = folder + "/.c.txt.tmp-1-8.new";
  std::ofstream(held_name) << "half";
  fs::last_write_time(held_name, two_minutes_ago);
  HeldPath holder = HeldPath::Existing(held_name);
  ASSERT_TRUE(holder.held());
  EXPECT_EQ(RemoveStaleLeftovers(folder, ".c.txt.tmp-"), 0);
  EXPECT_TRUE(fs::exists(held_name));
  // A new held file: at its name, locked, and nothing else appeared beside it.
  const std::string made = folder + "/.d.txt.tmp-1-9";
  HeldPath writer(made, /*folder=*/false);
  EXPECT_TRUE(fs::is_regular_file(made));
  EXPECT_FALSE(HeldPath::Existing(made).held());
  EXPECT_FALSE(fs::exists(made + ".new"));
}

// A killed writer's lock is gone even while the killed process is a zombie (kill -9 of a child
// that is not reaped yet): its leftovers are stale although its PID still answers kill(pid, 0).
TEST(Leftovers, AZombiesLeftoversAreStale) {
  const std::string folder = Fresh("zombie");
  CreateDirectories(folder);
  const pid_t child = ::fork();
  ASSERT_GE(child, 0);
  if (child == 0) {
    HeldPath held(folder + "/.b.txt.tmp-" + std::to_string(::getpid()) + "-0", false);
    ::pause();
    ::_exit(0);
  }
  const std::string leftover = folder + "/.b.txt.tmp-" + std::to_string(child) + "-0";
  // The file appears under its name only once the child holds it (HeldPath renames it then).
  for (int i = 0; i < 5000 && !fs::exists(leftover); ++i) ::usleep(1000);
  ASSERT_TRUE(fs::exists(leftover));
  EXPECT_EQ(RemoveStaleLeftovers(folder, ".b.txt.tmp-"), 0) << "the live child's file was taken";
  ::kill(child, SIGKILL);
  // Not reaped yet: a zombie, and kill(pid, 0) still succeeds.
  for (int i = 0; i < 2000 && !HeldPath::Existing(leftover).held(); ++i) ::usleep(1000);
  EXPECT_EQ(::kill(child, 0), 0) << "the child should be a zombie now";
  EXPECT_EQ(RemoveStaleLeftovers(folder, ".b.txt.tmp-"), 1);
  EXPECT_FALSE(fs::exists(leftover));
  ::waitpid(child, nullptr, 0);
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
  WriteFileAtomic(out + "/" + kOutputMarker, "");  // an earlier output of ours
  {
    StagingDir staging(out, /*replace=*/true);
    WriteFileAtomic(staging.path() + "/new.txt", "new");
    // No Commit(): as if an error happened half-way.
  }
  EXPECT_EQ(ReadFile(out + "/old.txt"), "old");
  EXPECT_FALSE(fs::exists(out + "/new.txt"));
  EXPECT_EQ(testing_support::CountEntries(parent), 1u) << "the partial folder must be removed";
}

// --overwrite replaces an output of ours (it holds the marker Commit wrote), an empty folder,
// and nothing else: a folder of the user's is refused, naming what it holds, and stays whole.
TEST(StagingDir, OverwriteReplacesOnlyOurOwnOutput) {
  const std::string parent = Fresh("ours");
  const std::string out = parent + "/out";
  {
    StagingDir staging(out, false);
    WriteFileAtomic(staging.path() + "/a.txt", "a");
    staging.Commit();
  }
  EXPECT_TRUE(fs::exists(out + "/" + kOutputMarker));
  {
    StagingDir again(out, true);
    WriteFileAtomic(again.path() + "/b.txt", "b");
    again.Commit();
  }
  EXPECT_TRUE(fs::exists(out + "/b.txt"));
  EXPECT_FALSE(fs::exists(out + "/a.txt"));
  const std::string theirs = parent + "/theirs";
  CreateDirectories(theirs + "/rgb");
  WriteFileAtomic(theirs + "/rgb.txt", "1.0 rgb/1.png\n");
  EXPECT_TRUE(ThrowsErrorWith([&] { StagingDir(theirs, true); },
                              "theirs: --overwrite replaces only an output of bbc, and this folder holds what bbc did "
                              "not write ('rgb.txt', no .bbc-output); remove it yourself or choose another output folder"));
  EXPECT_EQ(ReadFile(theirs + "/rgb.txt"), "1.0 rgb/1.png\n");
  EXPECT_EQ(testing_support::CountEntries(parent), 2u) << "nothing staged beside them";
  const std::string empty = parent + "/empty";
  CreateDirectories(empty);
  {
    StagingDir staging(empty, true);
    staging.Commit();
  }
  EXPECT_TRUE(fs::exists(empty + "/" + kOutputMarker));
}

// An output is never an input, never holds one and never lies inside one, however the paths
// are spelled (symlinks, "..", a trailing separator).
TEST(OutputApartFromInputs, EqualInsideAndAboveAreRefused) {
  const std::string root = Fresh("apart");
  CreateDirectories(root + "/seqs/room/rgb");
  WriteFileAtomic(root + "/model.onnx", "m");
  fs::create_symlink(root + "/seqs", root + "/link");
  const std::vector<NamedPath> inputs = {{"--sequence", root + "/seqs/room"}, {"--model", root + "/model.onnx"}};
  const auto error = [&](const std::string& out) {
    return testing_support::ErrorOf([&] { CheckOutputApartFromInputs("--out", out, inputs); });
  };
  EXPECT_NE(error(root + "/seqs/room").find(": is the input --sequence"), std::string::npos);
  EXPECT_NE(error(root + "/seqs/room/").find(": is the input --sequence"), std::string::npos);
  EXPECT_NE(error(root + "/link/room").find(": is the input --sequence"), std::string::npos) << "through a symlink";
  EXPECT_NE(error(root + "/seqs/x/../room").find(": is the input --sequence"), std::string::npos);
  EXPECT_NE(error(root + "/seqs").find(": holds the input --sequence"), std::string::npos);
  EXPECT_NE(error(root).find(": holds the input --sequence"), std::string::npos);
  EXPECT_NE(error(root + "/seqs/room/out").find(": lies inside the input --sequence"), std::string::npos);
  EXPECT_NE(error(root + "/link/room/new/deeper").find(": lies inside the input --sequence"), std::string::npos);
  EXPECT_NE(error(root + "/model.onnx").find(": is the input --model"), std::string::npos);
  EXPECT_EQ(error(root + "/seqs/room2"), "") << "a sibling with a common prefix is apart";
  EXPECT_EQ(error(root + "/out"), "");
  EXPECT_EQ(error(root + "/seqs/room") .rfind("--out " + root + "/seqs/room: is the input --sequence " + root +
                                             "/seqs/room (an output never replaces, holds or writes into an input; "
                                             "choose another --out)", 0),
            0u);
  EXPECT_EQ(testing_support::ErrorOf([&] { CheckOutputApartFromInputs("--out", root, {{"--camera", ""}}); }), "");
}

// The overwrite rule holds at the moment of the move: a folder the user made at the output's
// place, or wrote into, while the run ran is left as it is (the new output is not written).
TEST(StagingDir, TheOverwriteRuleHoldsAtTheMomentOfTheMove) {
  const std::string parent = Fresh("moment");
  CreateDirectories(parent);
  // A new output: the user makes the folder and a note in it meanwhile.
  {
    StagingDir staging(parent + "/new", /*replace=*/true);
    WriteFileAtomic(staging.path() + "/result.txt", "ours");
    CreateDirectories(parent + "/new");
    std::ofstream(parent + "/new/notes.txt") << "mine";
    EXPECT_TRUE(ThrowsErrorWith([&] { staging.Commit(); }, "new: the output folder appeared while this run was running"));
  }
  EXPECT_EQ(ReadFile(parent + "/new/notes.txt"), "mine");
  EXPECT_FALSE(fs::exists(parent + "/new/result.txt"));
  // An output of ours that the user writes into meanwhile.
  {
    StagingDir first(parent + "/old", false);
    WriteFileAtomic(first.path() + "/result.txt", "first");
    first.Commit();
  }
  {
    StagingDir staging(parent + "/old", /*replace=*/true);
    WriteFileAtomic(staging.path() + "/result.txt", "second");
    std::ofstream(parent + "/old/notes.txt") << "mine";
    EXPECT_TRUE(ThrowsErrorWith([&] { staging.Commit(); }, "the output folder changed while this run was running ('notes.txt' appeared)"));
  }
  EXPECT_EQ(ReadFile(parent + "/old/result.txt"), "first");
  EXPECT_EQ(ReadFile(parent + "/old/notes.txt"), "mine");
  // Untouched, it is replaced as before; nothing is left beside the outputs.
  fs::remove(parent + "/old/notes.txt");
  {
    StagingDir staging(parent + "/old", /*replace=*/true);
    WriteFileAtomic(staging.path() + "/result.txt", "third");
    staging.Commit();
  }
  EXPECT_EQ(ReadFile(parent + "/old/result.txt"), "third");
  EXPECT_EQ(testing_support::CountEntries(parent), 2u);
}

// One run at a time per output, whichever way its path is spelled; the lock goes with the run.
TEST(OutputLock, OneRunAtATimePerOutput) {
  const std::string parent = Fresh("locks");
  CreateDirectories(parent);
  {
    const OutputLock run(parent + "/out");
    EXPECT_TRUE(ThrowsErrorWith([&] { OutputLock again(parent + "/out"); }, "another bbc run is writing this output now"));
    EXPECT_TRUE(ThrowsErrorWith([&] { OutputLock again(parent + "/./out/"); }, "another bbc run is writing this output now"));
    EXPECT_NO_THROW(OutputLock other(parent + "/other"));
  }
  EXPECT_NO_THROW(OutputLock again(parent + "/out"));
  EXPECT_EQ(testing_support::CountEntries(parent), 0u) << "nothing beside the outputs";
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
