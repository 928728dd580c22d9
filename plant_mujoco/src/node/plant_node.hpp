// The plant on the bus: owns the LCM subscriptions and publications and the clock (lockstep or
// real time). The physics lives in HullSim; the validation of incoming commands and the watchdog
// in CommandGate, the real-time pacing and its statistics in TickPacer (pure units, no LCM);
// this file wires them to the bus and adds no physics.
#pragma once

#include <csignal>
#include <cstdint>
#include <map>
#include <memory>
#include <set>
#include <string>
#include <vector>

#include <lcm/lcm-cpp.hpp>
#include <nlohmann/json.hpp>

#include "auv/heartbeat_t.hpp"
#include "auv/run_info_t.hpp"
#include "auv/sim_ack_t.hpp"
#include "auv/thruster_command_t.hpp"
#include "hull/hull_sim.hpp"
#include "node/command_gate.hpp"
#include "node/group_receiver.hpp"
#include "node/keep_awake.hpp"
#include "node/side_thread.hpp"
#include "node/tick_pacer.hpp"

namespace auvsim {

// What real-time mode asked the kernel for and got (requestRealtimeScheduling).
struct RealtimeGrants {
  bool sched_fifo = false;
  bool memory_locked = false;
};

struct NodeOptions {
  std::string lcm_url;                    // the LCM provider URL (main resolves the default)
  std::string channel_prefix;             // prepended to every channel name
  std::vector<std::string> participants;  // lockstep participants whose SIM_ACK each tick awaits
  bool participants_given = false;        // --participants was given (else AUVSIM_RUN may name them)
  // The run id to stamp on SIM_CLOCK and to accept on acks and commands (run_id.hpp); 0: none
  // given, so the plant takes the first AUVSIM_RUN's.
  std::int64_t run_id = 0;
  // Real time with clock.keep_cpu_awake: the CPU to pin the tick loop to and keep awake; -1 the
  // highest-numbered one allowed, kNoLoopCpu none (every CPU is another run's).
  int loop_cpu = -1;
  RealtimeGrants granted;  // real time: set by main from requestRealtimeScheduling()
};
constexpr int kNoLoopCpu = -2;

// Messages one LCM subscription may hold unhandled before LCM discards more (as auvbus/participant.py).
constexpr int kQueueCapacity = 10000;

// Exit codes of the plant process.
enum ExitCode : int {
  kExitOk = 0, kExitBadConfig = 2, kExitParticipantTimeout = 3, kExitBusError = 4, kExitDiverged = 5
};

class PlantNode {
 public:
  PlantNode(const PlantConfig& cfg, NodeOptions options);
  // Runs until the configured duration, a stop request or a fault; returns an ExitCode.
  int run();
  // Async-signal-safe stop request (SIGINT / SIGTERM).
  static void requestStop() { stop_requested_ = 1; }
  // Real-time mode: deviation of the wall-clock period between ticks (p50, p99, max), ticks
  // later than a whole period, how late each tick started against its target instant, the
  // loop's own work per tick, and the CPU steal time around late ticks; in lockstep only the mode.
  nlohmann::json timingJson() const;

 private:
  // Raw handlers: a message that fails to decode is counted (messages_dropped), never applied.
  void onCommandRaw(const lcm::ReceiveBuffer* rbuf, const std::string& channel);
  void onAckRaw(const lcm::ReceiveBuffer* rbuf, const std::string& channel);
  void onHeartbeatRaw(const lcm::ReceiveBuffer* rbuf, const std::string& channel);
  void onRunInfoRaw(const lcm::ReceiveBuffer* rbuf, const std::string& channel);
  void onCommand(const auv::thruster_command_t& msg);
  void onAck(const auv::sim_ack_t& msg);
  // Before tick 0: the run id (given, made, or the first AUVSIM_RUN's); false when stopped first.
  bool establishRunId();
  void setParticipants(const std::vector<std::string>& names);
  // Before tick 0: a heartbeat from every participant (STARTING heartbeats of our own every
  // 0.2 s meanwhile, which they answer at once); false on clock.ack_timeout_s (missing_text_).
  bool awaitParticipantHeartbeats();
  void publishTick(bool final_tick);
  void publishClock(bool final_tick);
  void publishHeartbeat(int8_t state, const std::string& text);
  void maybeHeartbeat();
  void applyCommandsAndWatchdog();
  bool waitForAcks();  // lockstep: false on timeout (a fault)
  bool awaited(const std::string& participant) const;  // must answer tick seq_
  void recordTickStart();
  std::string ch(const std::string& name) const { return options_.channel_prefix + name; }
  int64_t utime() const;

  PlantConfig cfg_;
  NodeOptions options_;
  lcm::LCM lcm_;
  HullSim sim_;
  int steps_per_tick_;
  int64_t seq_ = 0;
  bool current_final_tick_ = false;
  CommandGate commands_;  // validation, the latest command per thruster, the counts, the watchdog
  int64_t run_id_ = 0;
  std::set<std::string> heartbeats_heard_;  // names on AUV_HEARTBEAT before tick 0
  bool run_info_received_ = false;
  auv::run_info_t run_info_{};              // the first AUVSIM_RUN with a nonzero run id
  lcm::Subscription* heartbeat_sub_ = nullptr;  // both only until tick 0
  lcm::Subscription* run_info_sub_ = nullptr;
  // On a udpm bus the plant reads its own socket (node/group_receiver.hpp), filtered to what it
  // reads, and LCM only publishes; on another provider LCM receives (via_lcm_).
  GroupReceiver group_;
  bool via_lcm_ = true;
  bool handshake_ = true;  // heartbeats and AUVSIM_RUN are read until tick 0
  GroupReceiver::Sink sink_;
  std::vector<std::string> reads_;  // the channels it reads: commands, acks, heartbeats, AUVSIM_RUN
  int serve(int timeout_ms);  // as lcm_.handleTimeout: > 0 handled, 0 timeout, < 0 error or signal
  int64_t messages_received_ = 0;
  int64_t messages_dropped_ = 0;
  std::set<std::string> participant_set_;
  std::map<std::string, int64_t> next_answer_;  // participant -> next tick it answers (sim_ack_t.next_seq)
  std::set<std::string> acked_;           // participants that acked seq_
  bool end_requested_ = false;            // a participant asked to end the run (sim_ack_t.end_run)
  std::string missing_text_;
  double wall_start_s_ = 0.0;
  double last_heartbeat_wall_s_ = -1e9;
  TickPacer pacer_;  // real time: tick deadlines and the clock statistics
  // The pacer's view of the plant: the steady clock, the bus (with heartbeats), the stop request.
  class Host : public PacingHost {
   public:
    explicit Host(PlantNode& node) : node_(node) {}
    double wallNowS() override;
    void serveBus(int timeout_ms) override;
    void sleepFor(double duration_s) override;
    bool stopRequested() override { return stop_requested_ != 0; }

   private:
    PlantNode& node_;
  };
  Host pacing_host_{*this};
  double steal_start_s_ = -1.0, steal_end_s_ = -1.0;
  std::unique_ptr<SideThread> side_;   // stderr and steal sampling, off the tick loop
  std::unique_ptr<KeepAwake> keep_awake_;  // real time (clock.keep_cpu_awake): the loop's CPU never halts
  int loop_cpu_ = -1;                  // the CPU the real-time loop is pinned to, -1: not pinned
  bool kept_awake_ = false;            // keep_awake_ ran during the run
  static volatile std::sig_atomic_t stop_requested_;
};

double wallSeconds();

// Real-time mode: SCHED_FIFO and locked memory when permitted (a note on stderr otherwise).
// Call before the PlantNode is built so that LCM's receive thread inherits the class.
RealtimeGrants requestRealtimeScheduling();

}  // namespace auvsim
