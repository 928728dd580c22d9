// Thruster command validation and the watchdog (thruster_command_t.lcm): a message is applied
// entirely or not at all; unknown names, NaN / Inf and inconsistent sizes make it invalid;
// values outside [-1, 1] are clamped and counted; the watchdog trips and releases in simulated
// time.
#include <gtest/gtest.h>

#include <cmath>
#include <limits>
#include <string>
#include <vector>

#include "node/command_gate.hpp"

namespace auvsim {
namespace {

using Names = std::vector<std::string>;
using Values = std::vector<double>;

const Names kThrusters = {"prop", "bow", "stern"};
constexpr double kTimeoutS = 0.5;

// Offers names / values with a consistent num_thrusters.
bool offer(CommandGate& g, const Names& names, const Values& values, std::int64_t seq, double t_s) {
  return g.offer(static_cast<std::int32_t>(names.size()), names, values, seq, t_s);
}

TEST(CommandGate, StartsAtZeroWithNothingCounted) {
  CommandGate g(kThrusters, kTimeoutS);
  EXPECT_EQ(g.applied(), Values({0.0, 0.0, 0.0}));
  EXPECT_EQ(g.acceptedCount() + g.invalidCount() + g.clampedCount() + g.foreignCount(), 0);
  EXPECT_LT(g.lastCommandTimeS(), 0.0);
  EXPECT_EQ(g.lastAcceptedSeq(), -1);
  EXPECT_FALSE(g.watchdogTripped());
}

TEST(CommandGate, ValidCommandAppliedInVehicleOrderOthersKeepTheirs) {
  CommandGate g(kThrusters, kTimeoutS);
  EXPECT_TRUE(offer(g, {"stern", "prop"}, {-0.25, 0.5}, 3, 0.3));
  EXPECT_EQ(g.applied(), Values({0.5, 0.0, -0.25}));
  EXPECT_TRUE(offer(g, {"bow"}, {0.75}, 4, 0.4));  // prop and stern keep their commands
  EXPECT_EQ(g.applied(), Values({0.5, 0.75, -0.25}));
  EXPECT_EQ(g.acceptedCount(), 2);
  EXPECT_EQ(g.invalidCount(), 0);
  EXPECT_DOUBLE_EQ(g.lastCommandTimeS(), 0.4);
  EXPECT_EQ(g.lastAcceptedSeq(), 4);
  EXPECT_TRUE(offer(g, {"bow"}, {0.1}, 2, 0.5));  // a late one (real time): the newest seq stays
  EXPECT_EQ(g.lastAcceptedSeq(), 4);
  EXPECT_TRUE(offer(g, {}, {}, 5, 0.6));  // no thruster named: valid, changes no command
  EXPECT_EQ(g.applied(), Values({0.5, 0.1, -0.25}));
  EXPECT_DOUBLE_EQ(g.lastCommandTimeS(), 0.6);  // but it feeds the watchdog
}

// An unknown name, a NaN or an infinity anywhere makes the whole message invalid: not even its
// valid entries are applied (then or with a later message), and neither the watchdog's time nor
// the seq move.
TEST(CommandGate, UnknownNameOrNonFiniteValueRejectsTheWholeMessage) {
  const double nan = std::numeric_limits<double>::quiet_NaN();
  const double inf = std::numeric_limits<double>::infinity();
  struct Case {
    Names names;
    Values values;
  };
  const std::vector<Case> cases = {
      {{"prop", "rudder"}, {0.5, 0.5}},  // rudder is not a thruster of this vehicle
      {{"prop", "bow"}, {0.5, nan}},
      {{"prop", "bow"}, {inf, 0.5}},
      {{"bow", "prop"}, {0.5, -inf}},
      {{"Prop"}, {0.5}},  // names are case-sensitive
  };
  for (const Case& c : cases) {
    CommandGate g(kThrusters, kTimeoutS);
    ASSERT_TRUE(offer(g, {"prop", "bow", "stern"}, {0.2, 0.3, 0.4}, 1, 0.1));
    EXPECT_FALSE(offer(g, c.names, c.values, 2, 0.2)) << c.names[0];
    EXPECT_EQ(g.applied(), Values({0.2, 0.3, 0.4}));
    EXPECT_EQ(g.invalidCount(), 1);
    EXPECT_EQ(g.acceptedCount(), 1);
    EXPECT_EQ(g.clampedCount(), 0);
    EXPECT_DOUBLE_EQ(g.lastCommandTimeS(), 0.1);
    EXPECT_EQ(g.lastAcceptedSeq(), 1);
    // Nothing of the rejected message lingers: the next valid one changes only what it names.
    ASSERT_TRUE(offer(g, {"stern"}, {-0.4}, 3, 0.3));
    EXPECT_EQ(g.applied(), Values({0.2, 0.3, -0.4}));
  }
}

TEST(CommandGate, SizesMustAgree) {
  CommandGate g(kThrusters, kTimeoutS);
  EXPECT_FALSE(g.offer(2, {"prop"}, {0.5}, 0, 0.0));                // num_thrusters beyond the arrays
  EXPECT_FALSE(g.offer(1, {"prop", "bow"}, {0.5, 0.5}, 0, 0.0));    // num_thrusters short of them
  EXPECT_FALSE(g.offer(2, {"prop", "bow"}, {0.5}, 0, 0.0));         // fewer values than names
  EXPECT_FALSE(g.offer(1, {"prop"}, {0.5, 0.5}, 0, 0.0));           // more values than names
  EXPECT_FALSE(g.offer(-1, {}, {}, 0, 0.0));                        // negative count
  EXPECT_EQ(g.invalidCount(), 5);
  EXPECT_EQ(g.acceptedCount(), 0);
  EXPECT_EQ(g.applied(), Values({0.0, 0.0, 0.0}));
  EXPECT_LT(g.lastCommandTimeS(), 0.0);
  g.countUndecodable();  // a message that did not decode counts as invalid too
  EXPECT_EQ(g.invalidCount(), 6);
}

// Values beyond [-1, 1] are clamped; a message counts once in clampedCount however many of its
// values were clamped, and is accepted. Exactly +-1 is not a clamp.
TEST(CommandGate, OutOfRangeValuesClampedAndCountedOncePerMessage) {
  CommandGate g(kThrusters, kTimeoutS);
  EXPECT_TRUE(offer(g, {"prop", "bow", "stern"}, {1.0, -1.0, 0.0}, 0, 0.0));
  EXPECT_EQ(g.clampedCount(), 0);
  EXPECT_TRUE(offer(g, {"prop", "bow", "stern"}, {1.5, -7.0, 0.25}, 1, 0.1));
  EXPECT_EQ(g.applied(), Values({1.0, -1.0, 0.25}));
  EXPECT_EQ(g.clampedCount(), 1);
  EXPECT_TRUE(offer(g, {"stern"}, {std::numeric_limits<double>::max()}, 2, 0.2));
  EXPECT_EQ(g.applied(), Values({1.0, -1.0, 1.0}));
  EXPECT_EQ(g.clampedCount(), 2);
  EXPECT_TRUE(offer(g, {"prop"}, {1.0 + 1e-15}, 3, 0.3));  // just beyond: clamped all the same
  EXPECT_EQ(g.clampedCount(), 3);
  EXPECT_EQ(g.acceptedCount(), 4);
  EXPECT_EQ(g.invalidCount(), 0);
}

TEST(CommandGate, ForeignCommandsCountedApartAndChangeNothing) {
  CommandGate g(kThrusters, kTimeoutS);
  g.countForeign();
  g.countForeign();
  EXPECT_EQ(g.foreignCount(), 2);
  EXPECT_EQ(g.acceptedCount() + g.invalidCount(), 0);
  EXPECT_EQ(g.applied(), Values({0.0, 0.0, 0.0}));
}

// Ticks of 0.1 s with a 0.5 s timeout: the watchdog counts from t = 0 until the first command,
// so it trips at the first tick more than 0.5 s into a run without commands.
TEST(CommandGate, WatchdogTripsWithoutAnyCommandFromTheStart) {
  CommandGate g(kThrusters, kTimeoutS);
  for (int k = 0; k <= 5; ++k) {
    const CommandGate::Watchdog w = g.updateWatchdog(0.1 * k);
    EXPECT_FALSE(w.tripped) << "tick " << k;
    EXPECT_FALSE(w.just_tripped);
  }
  const CommandGate::Watchdog w = g.updateWatchdog(0.6);
  EXPECT_TRUE(w.tripped);
  EXPECT_TRUE(w.just_tripped);
  EXPECT_TRUE(g.watchdogTripped());
  EXPECT_EQ(g.applied(), Values({0.0, 0.0, 0.0}));
}

// A command holds for the timeout (a command exactly one timeout old, even with the rounding of
// a sum of ticks, is not stale); after that the thrusters are held at zero, the trip reported
// once; a new valid command releases them at the next tick, the thrusters it does not name back
// at their last commands.
TEST(CommandGate, WatchdogTripsOnAStaleCommandAndReleasesOnANewOne) {
  CommandGate g(kThrusters, kTimeoutS);
  double t = 0.0;
  const double dt = 0.1;
  ASSERT_TRUE(offer(g, {"prop", "bow", "stern"}, {0.8, -0.3, 0.1}, 0, t));
  int trips = 0;
  int k = 0;
  for (; k < 20 && !g.watchdogTripped(); ++k) {
    t += dt;  // the sum of ticks: 0.1 + 0.1 + ... is not exactly k / 10
    const CommandGate::Watchdog w = g.updateWatchdog(t);
    trips += w.just_tripped ? 1 : 0;
    if (!w.tripped) {
      EXPECT_EQ(g.applied(), Values({0.8, -0.3, 0.1}));
    }
  }
  EXPECT_EQ(k, 6);  // stale only once more than 0.5 s old: at t = 0.6
  EXPECT_NEAR(t, 0.6, 1e-12);
  EXPECT_EQ(g.applied(), Values({0.0, 0.0, 0.0}));
  for (int i = 0; i < 5; ++i) trips += g.updateWatchdog(t += dt).just_tripped ? 1 : 0;  // stays tripped
  EXPECT_TRUE(g.watchdogTripped());
  EXPECT_EQ(trips, 1);

  ASSERT_TRUE(offer(g, {"prop"}, {0.4}, 11, t));
  EXPECT_TRUE(g.watchdogTripped());  // until the next tick's update
  const CommandGate::Watchdog w = g.updateWatchdog(t + dt);
  EXPECT_FALSE(w.tripped);
  EXPECT_FALSE(w.just_tripped);
  EXPECT_EQ(g.applied(), Values({0.4, -0.3, 0.1}));
}

// An invalid or a foreign command does not feed the watchdog: only valid ones do.
TEST(CommandGate, InvalidCommandsDoNotHoldOffTheWatchdog) {
  CommandGate g(kThrusters, kTimeoutS);
  ASSERT_TRUE(offer(g, {"prop"}, {0.5}, 0, 0.0));
  EXPECT_FALSE(offer(g, {"prop"}, {std::nan("")}, 4, 0.4));
  EXPECT_FALSE(offer(g, {"rudder"}, {0.5}, 5, 0.5));
  g.countForeign();
  EXPECT_TRUE(g.updateWatchdog(0.55).tripped);
  EXPECT_EQ(g.applied(), Values({0.0, 0.0, 0.0}));
}

}  // namespace
}  // namespace auvsim
