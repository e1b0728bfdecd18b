// The folder lock that keeps one process per run folder: exclusive, released with its holder (also when
// the holder is killed), and naming the holder's pid to the one refused.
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
