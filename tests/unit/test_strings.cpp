#include <gtest/gtest.h>

#include "core/strings.hpp"

using namespace motionlab;

TEST(EditDistance, KnownValues) {
  EXPECT_EQ(edit_distance("", ""), 0u);
  EXPECT_EQ(edit_distance("abc", ""), 3u);
  EXPECT_EQ(edit_distance("kitten", "sitting"), 3u);
  EXPECT_EQ(edit_distance("epochs", "epoch"), 1u);
}

TEST(ClosestMatch, SuggestsTyposOnly) {
  const std::vector<std::string> keys = {"epochs", "batch_size", "lr", "milestones"};
  EXPECT_EQ(closest_match("epoch", keys).value_or(""), "epochs");
  EXPECT_EQ(closest_match("batchsize", keys).value_or(""), "batch_size");
  EXPECT_FALSE(closest_match("completely_unrelated", keys).has_value());
}

TEST(Utf8, DetectsInvalidSequences) {
  EXPECT_FALSE(find_invalid_utf8("plain ascii").has_value());
  EXPECT_FALSE(find_invalid_utf8("gr\xC3\xBC\xC3\x9F" "e \xE2\x82\xAC").has_value());
  EXPECT_EQ(find_invalid_utf8("ab\xFF").value(), 2u);
  EXPECT_EQ(find_invalid_utf8("a\xC3").value(), 1u);          // truncated
  EXPECT_EQ(find_invalid_utf8("\xC0\xAF").value(), 0u);       // overlong '/'
  EXPECT_EQ(find_invalid_utf8("x\xED\xA0\x80").value(), 1u);  // surrogate
}

TEST(Split, KeepsEmptyParts) {
  EXPECT_EQ(split("a..b", '.'), (std::vector<std::string>{"a", "", "b"}));
  EXPECT_EQ(split("", '.'), (std::vector<std::string>{""}));
  EXPECT_EQ(trim("  x y \n"), "x y");
}
