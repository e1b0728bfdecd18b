#include <gtest/gtest.h>

#include "core/error.hpp"
#include "core/profiles.hpp"
#include "core/registry.hpp"

using namespace motionlab;

TEST(Registry, UnknownNameListsValidOnesAndSuggests) {
  Registry<int> r("penalty");
  r.add("l1", "L1", 1);
  r.add("l2", "L2", 2);
  r.add("geman_mcclure", "GM", 3);
  EXPECT_EQ(r.get("l2"), 2);
  try {
    r.get("geman_mclure");
    FAIL();
  } catch (const InputError& e) {
    EXPECT_STREQ(e.what(), "unknown penalty 'geman_mclure' (did you mean 'geman_mcclure'?); valid: geman_mcclure, l1, l2");
  }
  EXPECT_THROW(r.add("l1", "again", 4), std::logic_error);
}

TEST(Registry, ProfilesAreListed) {
  EXPECT_EQ(profiles().names(), (std::vector<std::string>{"cpu", "paper", "tiny", "waymo", "waymo_cpu", "waymo_tiny"}));
  bool found = false;
  for (const auto& l : all_listings()) found |= l.kind == "profile" && l.entries.size() == 6;
  EXPECT_TRUE(found);
}
