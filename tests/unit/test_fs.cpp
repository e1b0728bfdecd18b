// The folder lock that keeps one process per run folder: exclusive, released with its holder (also when
// the holder is killed), and naming the holder's pid to the one refused; the clean-up of the temp files that
// a killed atomic writer leaves.
#include <gtest/gtest.h>
#include <signal.h>
#include <sys/wait.h>
#include <unistd.h>

#include "core/fs.hpp"
#include "support/testing.hpp"

using namespace motionlab;
using motionlab::test::TempDir;

TEST(FolderLock, ExclusiveNamesItsHolderAndDiesWithIt) {
  TempDir d;
  long holder = -1;
  {
    auto a = FolderLock::try_acquire(d.path());
    ASSERT_TRUE(a.has_value());
    EXPECT_FALSE(FolderLock::try_acquire(d.path(), &holder).has_value());
    EXPECT_EQ(holder, long(::getpid()));
    FolderLock moved = std::move(*a);  // the lock travels with the object
    EXPECT_FALSE(FolderLock::try_acquire(d.path()).has_value());
  }
  EXPECT_TRUE(FolderLock::try_acquire(d.path(), &holder).has_value());
  EXPECT_EQ(holder, 0);

  // A child takes the lock and is killed with SIGKILL: the kernel releases it, no stale lock is left.
  int ready[2];
  ASSERT_EQ(::pipe(ready), 0);
  const pid_t pid = ::fork();
  ASSERT_GE(pid, 0);
  if (pid == 0) {
    auto l = FolderLock::try_acquire(d.path());
    const char c = l ? 'y' : 'n';
    (void)!::write(ready[1], &c, 1);
    ::pause();
    _exit(0);
  }
  char c = 0;
  ASSERT_EQ(::read(ready[0], &c, 1), 1);
  EXPECT_EQ(c, 'y');
  EXPECT_FALSE(FolderLock::try_acquire(d.path(), &holder).has_value());
  EXPECT_EQ(holder, long(pid));
  ::kill(pid, SIGKILL);
  int st = 0;
  ::waitpid(pid, &st, 0);
  EXPECT_TRUE(FolderLock::try_acquire(d.path()).has_value());
  ::close(ready[0]);
  ::close(ready[1]);

  EXPECT_NE(test::input_error_of([&] { FolderLock::try_acquire(d / "missing"); }).find("missing"), std::string::npos);
}

TEST(AtomicWrite, TempFilesOfAKilledWriterAreRemovedAndNothingElse) {
  test::TempDir d;
  write_file_atomic(d / "metrics.json", "{}\n");
  d.write(".motion_last.pt.tmp4242_3141592653", "half a checkpoint");  // what a SIGKILL leaves
  d.write(".config.yaml.tmp17_0", "half");
  d.write("notes.tmp1_2", "a user's file: not hidden");
  d.write(".hidden.tmp_1", "no pid");
  d.write(".x.tmp12_ab", "not a number");
  d.write("sub/.y.tmp1_2", "below the folder");
  EXPECT_EQ(remove_stale_temp_files(d.path()), 2);
  EXPECT_FALSE(std::filesystem::exists(d / ".motion_last.pt.tmp4242_3141592653"));
  EXPECT_FALSE(std::filesystem::exists(d / ".config.yaml.tmp17_0"));
  for (const char* kept : {"metrics.json", "notes.tmp1_2", ".hidden.tmp_1", ".x.tmp12_ab", "sub/.y.tmp1_2"})
    EXPECT_TRUE(std::filesystem::exists(d / kept)) << kept;
  EXPECT_EQ(remove_stale_temp_files(d / "missing"), 0);
}
