// The run id's pure rules (docs/bus.md, "Run id"): parsing, and which commands the plant applies.
#include <gtest/gtest.h>

#include <set>

#include "node/run_id.hpp"

namespace auvsim {
namespace {

TEST(RunId, ParsesWholeNumbersAndRandom) {
  EXPECT_EQ(parseRunId("1"), 1);
  EXPECT_EQ(parseRunId("9223372036854775807"), INT64_MAX);
  for (const char* bad : {"", "0", "-5", "+5", " 5", "5 ", "12x", "abc", "9223372036854775808", "0x10"}) {
    EXPECT_FALSE(parseRunId(bad).has_value()) << "'" << bad << "'";
  }
  std::set<std::int64_t> seen;
  for (int i = 0; i < 100; ++i) {
    const auto id = parseRunId("random");
    ASSERT_TRUE(id.has_value());
    EXPECT_GT(*id, 0);
    seen.insert(*id);
  }
  EXPECT_EQ(seen.size(), 100u);  // 100 draws of 63 bits: a repeat would be a broken generator
}

TEST(RunId, OnlyOwnRunId) {
  EXPECT_TRUE(runIdAccepted(42, 42));
  EXPECT_FALSE(runIdAccepted(43, 42));
  EXPECT_FALSE(runIdAccepted(0, 42));  // untagged is another run
}

TEST(RunId, LockstepCommandMustAnswerTheCurrentTick) {
  EXPECT_TRUE(commandAdmitted(42, 7, 42, true, 7, 6));
  EXPECT_FALSE(commandAdmitted(42, 8, 42, true, 7, 6));  // a future tick (forged)
  EXPECT_FALSE(commandAdmitted(42, 6, 42, true, 7, 6));  // an old tick
  EXPECT_FALSE(commandAdmitted(42, -1, 42, true, 7, 6));
  EXPECT_FALSE(commandAdmitted(41, 7, 42, true, 7, 6));  // another run
  EXPECT_FALSE(commandAdmitted(0, 7, 42, true, 7, 6));   // untagged
}

TEST(RunId, RealTimeCommandNeitherNewerThanTheTickNorOlderThanTheLastAccepted) {
  EXPECT_TRUE(commandAdmitted(42, 7, 42, false, 7, 5));
  EXPECT_TRUE(commandAdmitted(42, 5, 42, false, 7, 5));   // late, but not older than the last one
  EXPECT_TRUE(commandAdmitted(42, 0, 42, false, 0, -1));  // the first
  EXPECT_FALSE(commandAdmitted(42, 8, 42, false, 7, 5));  // newer than the current tick
  EXPECT_FALSE(commandAdmitted(42, 4, 42, false, 7, 5));  // older than the last accepted
  EXPECT_FALSE(commandAdmitted(41, 7, 42, false, 7, 5));
}

}  // namespace
}  // namespace auvsim
