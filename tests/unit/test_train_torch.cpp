// The method registry of the trainer against what the torch-free config layer assumes of it.
#include <gtest/gtest.h>

#include "core/config/experiment.hpp"
#include "train/trainer.hpp"

using namespace motionlab;

// config::identify() leaves the PreSegNet schedule out of the run id of methods without that stage: the
// registry must agree, or two different experiments would share one run folder.
TEST(MethodRegistry, PreSegNetStageAgreesWithTheRunIdRule) {
  const auto names = train::methods().names();
  ASSERT_GE(names.size(), 5u);
  for (const auto& n : names) {
    EXPECT_EQ(train::methods().get(n).presegnet, config::method_has_presegnet_stage(n)) << n;
  }
  EXPECT_FALSE(config::method_has_presegnet_stage("no_such_method"));
}
