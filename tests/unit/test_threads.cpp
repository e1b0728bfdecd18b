#include <gtest/gtest.h>

#include <atomic>
#include <cstdlib>
#include <stdexcept>

#include "core/error.hpp"
#include "core/threads.hpp"

using namespace motionlab;

TEST(ThreadBudget, ResolvesExplicitEnvAndDefault) {
  EXPECT_EQ(ThreadBudget::resolve(3).total, 3);
  ::setenv("MOTIONLAB_THREADS", "5", 1);
  EXPECT_EQ(ThreadBudget::resolve(0).total, 5);
  ::setenv("MOTIONLAB_THREADS", "zero", 1);
  EXPECT_THROW(ThreadBudget::resolve(0), InputError);
  ::unsetenv("MOTIONLAB_THREADS");
  EXPECT_EQ(ThreadBudget::resolve(0).total, hardware_cores());
  EXPECT_THROW(ThreadBudget::resolve(-1), InputError);
}

TEST(ThreadBudget, TheCommandLineWinsOverConfigValues) {
  // `motionlab --threads 1 train X.yaml` must train on one thread even when the config asks for 0 (all
  // cores) or for 3.
  ThreadBudget::set_command_line(1);
  EXPECT_EQ(ThreadBudget::resolve(0).total, 1);
  EXPECT_EQ(ThreadBudget::resolve(3).total, 1);
  ThreadBudget::set_command_line(0);
  EXPECT_EQ(ThreadBudget::resolve(3).total, 3);
}

TEST(ParallelFor, VisitsEveryIndexOnceAndRethrows) {
  std::vector<std::atomic<int>> hits(1000);
  parallel_for(hits.size(), 4, [&](std::size_t i) { hits[i]++; });
  for (auto& h : hits) EXPECT_EQ(h.load(), 1);
  EXPECT_THROW(parallel_for(100, 3,
                            [](std::size_t i) {
                              if (i == 42) throw std::runtime_error("boom");
                            }),
               std::runtime_error);
}
