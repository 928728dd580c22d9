// Real-time pacing on a fake clock: each tick waits for its own deadline (serving the bus until
// about 1 ms before it, then sleeping to it), a late tick does not shift the deadlines after it
// (the loop catches up without waiting), and the statistics count periods, lateness and missed
// ticks as the plant reports them (timing.json).
#include <gtest/gtest.h>

#include <cmath>
#include <stdexcept>
#include <vector>

#include "node/tick_pacer.hpp"

namespace auvsim {
namespace {

// A wall clock that moves only when the pacer waits (or the test says the loop worked). Each
// bus wait lasts its timeout, unless a message arrives earlier (arrive_after_s); every call
// takes at least 1 us, as a real one does. Bounded: a pacer that never returns fails the test.
class FakeHost : public PacingHost {
 public:
  explicit FakeHost(double start_s) : now_s(start_s) {}
  double wallNowS() override { return now_s; }
  void serveBus(int timeout_ms) override {
    count();
    bus_waits_ms.push_back(timeout_ms);
    double wait_s = timeout_ms * 1e-3;
    if (arrive_after_s > 0.0 && arrive_after_s < wait_s) wait_s = arrive_after_s;
    now_s += std::max(wait_s, 1e-6);
  }
  void sleepFor(double duration_s) override {
    count();
    sleeps_s.push_back(duration_s);
    now_s += duration_s + oversleep_s;
  }
  bool stopRequested() override { return stop; }

  double now_s;
  double arrive_after_s = 0.0;  // > 0: a bus wait ends after this long (a message came)
  double oversleep_s = 0.0;     // the sleep's own lateness
  bool stop = false;
  std::vector<int> bus_waits_ms;
  std::vector<double> sleeps_s;

 private:
  void count() {
    if (++calls_ > 100000) throw std::runtime_error("the pacer did not return");
  }
  long calls_ = 0;
};

constexpr double kWallStartS = 1000.0;
constexpr double kPeriodS = 0.1;  // control period [s]

TEST(TickPacer, WaitsForTheDeadlineServingTheBusThenSleeping) {
  TickPacer pacer(kPeriodS, 1.0, 50);
  pacer.start(kWallStartS);
  EXPECT_DOUBLE_EQ(pacer.targetWallS(0.3), kWallStartS + 0.3);
  FakeHost host(kWallStartS + 0.001);  // the tick at t = 0 took 1 ms
  pacer.waitForTick(0.1, host);
  EXPECT_NEAR(host.now_s, kWallStartS + 0.1, 1e-9);
  ASSERT_FALSE(host.bus_waits_ms.empty());
  // Until about 1 ms before the deadline, in whole ms (99 ms away: 98, or 97 with rounding).
  EXPECT_GE(host.bus_waits_ms.front(), 97);
  EXPECT_LE(host.bus_waits_ms.front(), 98);
  ASSERT_EQ(host.sleeps_s.size(), 1u);       // the last stretch asleep, never more than 2 ms
  EXPECT_GT(host.sleeps_s[0], 0.0);
  EXPECT_LE(host.sleeps_s[0], 0.002);
}

// Messages arriving end a bus wait early: the pacer waits again, to the same deadline.
TEST(TickPacer, BusMessagesDoNotMoveTheDeadline) {
  TickPacer pacer(kPeriodS, 1.0, 50);
  pacer.start(kWallStartS);
  FakeHost host(kWallStartS);
  host.arrive_after_s = 0.007;
  pacer.waitForTick(0.1, host);
  EXPECT_NEAR(host.now_s, kWallStartS + 0.1, 1e-9);
  EXPECT_GE(host.bus_waits_ms.size(), 13u);  // 7 ms at a time over 99 ms
  EXPECT_EQ(host.sleeps_s.size(), 1u);
}

// Faster than real time: the deadlines come realtime_factor times closer.
TEST(TickPacer, RealtimeFactorScalesTheDeadlines) {
  TickPacer pacer(kPeriodS, 4.0, 50);
  pacer.start(kWallStartS);
  EXPECT_DOUBLE_EQ(pacer.wallPeriodS(), 0.025);
  FakeHost host(kWallStartS);
  pacer.waitForTick(1.0, host);  // simulated 1 s: 0.25 s of wall time
  EXPECT_NEAR(host.now_s, kWallStartS + 0.25, 1e-9);
}

TEST(TickPacer, PastDeadlineOrStopReturnsAtOnce) {
  TickPacer pacer(kPeriodS, 1.0, 50);
  pacer.start(kWallStartS);
  FakeHost late(kWallStartS + 0.35);
  pacer.waitForTick(0.3, late);
  EXPECT_TRUE(late.bus_waits_ms.empty());
  EXPECT_TRUE(late.sleeps_s.empty());
  EXPECT_DOUBLE_EQ(late.now_s, kWallStartS + 0.35);
  FakeHost stopped(kWallStartS);
  stopped.stop = true;
  pacer.waitForTick(0.3, stopped);
  EXPECT_TRUE(stopped.bus_waits_ms.empty());
  EXPECT_TRUE(stopped.sleeps_s.empty());
}

// The tick loop as the plant runs it (tick start, work, wait for the next deadline) with 2 ms of
// work per tick, and once 250 ms of work (tick 5): ticks 6 and 7 start late, without waiting,
// then the loop is back on its deadlines (tick k at k * 100 ms).
struct LoopRun {
  std::vector<double> starts_s;  // each tick's start since the wall start
  std::vector<TickPacer::LateTick> late;
};

LoopRun runLoop(TickPacer& pacer, FakeHost& host, int ticks, int slow_tick, double slow_work_s) {
  LoopRun run;
  pacer.start(host.now_s);
  for (int k = 0; k < ticks; ++k) {
    const double sim_time_s = kPeriodS * k;
    if (const auto late = pacer.tickStarted(host.now_s, sim_time_s)) run.late.push_back(*late);
    run.starts_s.push_back(host.now_s - pacer.wallStartS());
    host.now_s += k == slow_tick ? slow_work_s : 0.002;
    pacer.tickWorkDone(host.now_s);
    pacer.waitForTick(sim_time_s + kPeriodS, host);
  }
  return run;
}

TEST(TickPacer, CatchesUpAfterALateTickWithoutShiftingLaterDeadlines) {
  TickPacer pacer(kPeriodS, 1.0, 50);
  FakeHost host(kWallStartS);
  const LoopRun run = runLoop(pacer, host, 12, 5, 0.25);
  for (int k = 0; k < 12; ++k) {
    if (k == 6) {
      EXPECT_NEAR(run.starts_s[k], 0.5 + 0.25, 1e-9);  // after the slow work, at once (due at 0.6)
    } else if (k == 7) {
      EXPECT_NEAR(run.starts_s[k], 0.752, 1e-9);  // still behind: no wait (due at 0.7)
    } else {
      EXPECT_NEAR(run.starts_s[k], kPeriodS * k, 1e-9) << "tick " << k;  // on its own deadline
    }
  }
  // Missed: the period before tick 6 (250 ms, more than twice 100 ms); tick 7's (2 ms) and
  // tick 8's (48 ms) are short, not late.
  EXPECT_EQ(pacer.missedTicks(), 1);
  ASSERT_EQ(run.late.size(), 1u);
  EXPECT_NEAR(run.late[0].previous_start_s - kWallStartS, 0.5, 1e-9);
  EXPECT_NEAR(run.late[0].start_s - kWallStartS, 0.75, 1e-9);
  EXPECT_EQ(run.late[0].slot, 0);
  ASSERT_EQ(pacer.missedDetail().size(), 1u);
  const TickPacer::MissedTick& m = pacer.missedDetail()[0];
  EXPECT_NEAR(m.wall_since_start_s, 0.75, 1e-9);
  EXPECT_NEAR(m.period_s, 0.25, 1e-9);
  EXPECT_NEAR(m.previous_tick_work_s, 0.25, 1e-9);  // the slow tick's own work: the loop's fault

  // Statistics: 12 starts, 11 periods; lateness 0 but for ticks 6 (150 ms) and 7 (52 ms); the
  // period deviations |period - 100 ms| 0 but for ticks 6 (150 ms), 7 (98 ms) and 8 (52 ms).
  EXPECT_EQ(pacer.startLateS().count(), 12);
  EXPECT_EQ(pacer.periodDeviationS().count(), 11);
  EXPECT_EQ(pacer.tickWorkS().count(), 12);
  EXPECT_NEAR(pacer.startLateS().max(), 0.15, 1e-9);
  EXPECT_NEAR(pacer.startLateS().quantile(1.0 - 1.5 / 11.0), 0.052, QuantileHistogram::resolution(0.052));
  EXPECT_NEAR(pacer.startLateS().min(), 0.0, 1e-9);
  EXPECT_NEAR(pacer.periodDeviationS().max(), 0.15, 1e-9);
  EXPECT_NEAR(pacer.tickWorkS().max(), 0.25, 1e-9);
  EXPECT_NEAR(pacer.tickWorkS().min(), 0.002, 1e-9);
}

// A period between one and two nominal periods is late but not missed; the first tick has no
// period at all.
TEST(TickPacer, OnlyPeriodsLongerThanTwiceTheNominalOneAreMissed) {
  TickPacer pacer(kPeriodS, 1.0, 50);
  pacer.start(kWallStartS);
  EXPECT_FALSE(pacer.tickStarted(kWallStartS + 0.5, 0.0));  // the first: lateness only
  EXPECT_EQ(pacer.periodDeviationS().count(), 0);
  EXPECT_FALSE(pacer.tickStarted(kWallStartS + 0.5 + 0.199, 0.1));  // 1.99 periods
  EXPECT_TRUE(pacer.tickStarted(kWallStartS + 0.699 + 0.201, 0.2));  // 2.01 periods
  EXPECT_EQ(pacer.missedTicks(), 1);
  EXPECT_LT(pacer.missedDetail()[0].previous_tick_work_s, 0.0);  // no work recorded before it
}

// Every missed tick is counted; only the first detail_slots keep their details (memory reserved
// up front), the others report slot -1.
TEST(TickPacer, MissedTicksCountedBeyondTheDetailSlots) {
  TickPacer pacer(kPeriodS, 1.0, 3);
  pacer.start(kWallStartS);
  double wall_s = kWallStartS;
  std::vector<int> slots;
  for (int k = 0; k < 8; ++k) {
    if (const auto late = pacer.tickStarted(wall_s, kPeriodS * k)) slots.push_back(late->slot);
    wall_s += 0.3;  // every period three nominal ones
  }
  EXPECT_EQ(pacer.missedTicks(), 7);
  EXPECT_EQ(pacer.missedDetail().size(), 3u);
  EXPECT_EQ(slots, std::vector<int>({0, 1, 2, -1, -1, -1, -1}));
  EXPECT_EQ(pacer.missedDetail().capacity(), 3u);  // never grew
}

// The sleep's own lateness (an oversleeping kernel) shows as the next tick's start lateness.
TEST(TickPacer, OversleepShowsAsStartLateness) {
  TickPacer pacer(kPeriodS, 1.0, 50);
  FakeHost host(kWallStartS);
  host.oversleep_s = 0.0004;
  runLoop(pacer, host, 5, -1, 0.0);
  EXPECT_NEAR(pacer.startLateS().max(), 0.0004, QuantileHistogram::resolution(0.0004));
  EXPECT_NEAR(pacer.startLateS().quantile(0.5), 0.0004, QuantileHistogram::resolution(0.0004));
  EXPECT_EQ(pacer.missedTicks(), 0);
}

}  // namespace
}  // namespace auvsim
