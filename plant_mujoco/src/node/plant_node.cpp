// PlantNode: LCM wiring and the clock around HullSim, CommandGate and TickPacer.
#include "node/plant_node.hpp"

#include <poll.h>
#include <sched.h>
#include <sys/mman.h>
#include <unistd.h>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <csignal>
#include <iostream>
#include <sstream>
#include <thread>

#include "auv/nav_t.hpp"
#include "auv/sim_clock_t.hpp"
#include "auv/thruster_state_t.hpp"
#include "auv/vehicle_state_t.hpp"
#include "node/run_id.hpp"
#include "node/socket_filter.hpp"

namespace auvsim {

volatile std::sig_atomic_t PlantNode::stop_requested_ = 0;

double wallSeconds() {
  using namespace std::chrono;
  return duration<double>(steady_clock::now().time_since_epoch()).count();
}

namespace {
std::vector<std::string> thrusterNames(const PlantConfig& cfg) {
  std::vector<std::string> names;
  for (const auto& t : cfg.vehicle.thrusters) names.push_back(t.name);
  return names;
}

// The kernel drops, at the plant's LCM receive socket, every datagram of a channel it does not
// read (node/socket_filter.hpp): on a multicast bus every process receives every message, and
// LCM would otherwise wake its receive thread for each one of every tick (its own included) only
// to discard it. False when there is not exactly one UDP socket on the bus's port (the plant has
// one LCM instance) or a channel LCM would read as a pattern: nothing is filtered then.
bool filterReceiveSocket(const std::string& url, const std::vector<std::string>& channels) {
  const int port = udpmPort(url);
  if (port < 0 || !std::all_of(channels.begin(), channels.end(), plainChannel)) return false;
  const std::vector<int> fds = socketsOnPort(port);
  return fds.size() == 1 && attachFilter(fds[0], lcmChannelFilter(channels));
}
}  // namespace

PlantNode::PlantNode(const PlantConfig& cfg, NodeOptions options)
    : cfg_(cfg),
      options_(std::move(options)),
      lcm_(options_.lcm_url),
      sim_(cfg),
      commands_(thrusterNames(cfg), cfg.watchdog_timeout_s),
      pacer_(cfg.clock.control_period_s, cfg.clock.realtime_factor, SideThread::kDetailSlots) {
  if (!lcm_.good()) throw std::runtime_error("LCM could not start on '" + options_.lcm_url + "'");
  steps_per_tick_ = static_cast<int>(std::lround(cfg.clock.control_period_s / cfg.timestep_s));
  setParticipants(options_.participants);
  run_id_ = options_.run_id;
  // Commands and acks are handled every tick; the capacity (LCM's default is 30 unhandled
  // messages per subscription) only matters if the plant itself is held up.
  const std::vector<std::string> reads = {ch("AUV_THRUSTER_CMD"), ch("SIM_ACK"), ch("AUV_HEARTBEAT"), ch("AUVSIM_RUN")};
  std::string why;
  if (std::all_of(reads.begin(), reads.end(), plainChannel) && group_.open(options_.lcm_url, &why, false) &&
      group_.setFilter(reads)) {
    via_lcm_ = false;
    sink_ = [this](const std::string& channel, const uint8_t* data, int size, int64_t recv_utime) {
      lcm::ReceiveBuffer rbuf{const_cast<uint8_t*>(data), static_cast<uint32_t>(size), recv_utime};
      if (channel == reads_[0]) onCommandRaw(&rbuf, channel);
      else if (channel == reads_[1]) onAckRaw(&rbuf, channel);
      else if (handshake_ && channel == reads_[2]) onHeartbeatRaw(&rbuf, channel);
      else if (handshake_ && channel == reads_[3]) onRunInfoRaw(&rbuf, channel);
    };
    reads_ = reads;
    return;
  }
  if (udpmPort(options_.lcm_url) >= 0) std::cerr << "plant: receiving through LCM (" << why << ")\n";
  lcm_.subscribe(ch("AUV_THRUSTER_CMD"), &PlantNode::onCommandRaw, this)->setQueueCapacity(kQueueCapacity);
  lcm_.subscribe(ch("SIM_ACK"), &PlantNode::onAckRaw, this)->setQueueCapacity(kQueueCapacity);
  heartbeat_sub_ = lcm_.subscribe(ch("AUV_HEARTBEAT"), &PlantNode::onHeartbeatRaw, this);
  heartbeat_sub_->setQueueCapacity(kQueueCapacity);
  run_info_sub_ = lcm_.subscribe(ch("AUVSIM_RUN"), &PlantNode::onRunInfoRaw, this);
  filterReceiveSocket(options_.lcm_url, reads);
}

int PlantNode::serve(int timeout_ms) {
  if (via_lcm_) return lcm_.handleTimeout(timeout_ms);
  pollfd pfd{group_.dataFd(), POLLIN, 0};
  const int ready = poll(&pfd, 1, timeout_ms);
  if (ready <= 0) return ready;
  return group_.drain(sink_);
}

void PlantNode::setParticipants(const std::vector<std::string>& names) {
  options_.participants = names;
  participant_set_ = std::set<std::string>(names.begin(), names.end());
  next_answer_.clear();
  for (const auto& p : participant_set_) next_answer_[p] = 0;
}

void PlantNode::onHeartbeatRaw(const lcm::ReceiveBuffer* rbuf, const std::string&) {
  auv::heartbeat_t hb;
  if (hb.decode(rbuf->data, 0, static_cast<int>(rbuf->data_size)) >= 0) heartbeats_heard_.insert(hb.name);
}

void PlantNode::onRunInfoRaw(const lcm::ReceiveBuffer* rbuf, const std::string&) {
  auv::run_info_t info;
  if (run_info_received_ || info.decode(rbuf->data, 0, static_cast<int>(rbuf->data_size)) < 0) return;
  if (info.run_id == 0 || info.num_participants != static_cast<int32_t>(info.participants.size())) return;
  run_info_ = info;
  run_info_received_ = true;
}

bool PlantNode::establishRunId() {
  if (run_id_ != 0) return true;
  side_->log("plant: no run id given (--run-id, AUVSIM_RUN_ID): waiting for the first AUVSIM_RUN");
  double last_beat = -1e9;
  while (!run_info_received_) {
    if (stop_requested_) return false;
    if (wallSeconds() - last_beat >= 1.0) {
      publishHeartbeat(auv::heartbeat_t::STATE_STARTING, "waiting for AUVSIM_RUN (the run id)");
      last_beat = wallSeconds();
    }
    if (serve(200) < 0 && !stop_requested_) throw std::runtime_error("LCM receive failed");
  }
  run_id_ = run_info_.run_id;
  std::string text = "plant: run id " + std::to_string(run_id_) + " from AUVSIM_RUN (" + run_info_.scenario + ")";
  if (!options_.participants_given) {
    setParticipants(run_info_.participants);
    text += ", participants from it: ";
    for (std::size_t i = 0; i < run_info_.participants.size(); ++i) text += (i ? "," : "") + run_info_.participants[i];
  }
  side_->log(text);
  return true;
}

bool PlantNode::awaitParticipantHeartbeats() {
  const double deadline = wallSeconds() + cfg_.clock.ack_timeout_s;
  double last_beat = -1e9;
  auto missing = [this] {
    std::string text;
    for (const auto& p : options_.participants) {
      if (!heartbeats_heard_.count(p)) text += (text.empty() ? "" : ", ") + p;
    }
    return text;
  };
  for (std::string who = missing(); !who.empty(); who = missing()) {
    if (stop_requested_) return true;  // the first tick is then the final one
    const double now = wallSeconds();
    if (now >= deadline) {
      missing_text_ = who;
      return false;
    }
    if (now - last_beat >= 0.2) {
      publishHeartbeat(auv::heartbeat_t::STATE_STARTING, "waiting for the heartbeats of " + who);
      last_beat = now;
    }
    const double wait_s = std::min(deadline, last_beat + 0.2) - now;
    if (serve(std::max(1, static_cast<int>(wait_s * 1000.0) + 1)) < 0 && !stop_requested_) {
      throw std::runtime_error("LCM receive failed");
    }
  }
  return true;
}

int64_t PlantNode::utime() const { return static_cast<int64_t>(std::llround(sim_.time() * 1e6)); }

void PlantNode::onCommandRaw(const lcm::ReceiveBuffer* rbuf, const std::string&) {
  ++messages_received_;
  auv::thruster_command_t msg;
  if (msg.decode(rbuf->data, 0, static_cast<int>(rbuf->data_size)) < 0) {
    ++messages_dropped_;
    commands_.countUndecodable();
    return;
  }
  onCommand(msg);
}

void PlantNode::onAckRaw(const lcm::ReceiveBuffer* rbuf, const std::string&) {
  ++messages_received_;
  auv::sim_ack_t msg;
  if (msg.decode(rbuf->data, 0, static_cast<int>(rbuf->data_size)) < 0) {
    ++messages_dropped_;
    return;
  }
  onAck(msg);
}

void PlantNode::onCommand(const auv::thruster_command_t& m) {
  // Another run's, or (lockstep) not an answer to this tick (run_id.hpp): ignored and counted.
  if (!commandAdmitted(m.run_id, m.seq, run_id_, cfg_.clock.lockstep, seq_, commands_.lastAcceptedSeq())) {
    commands_.countForeign();
    return;
  }
  commands_.offer(m.num_thrusters, m.names, m.command, m.seq, sim_.time());
}

void PlantNode::onAck(const auv::sim_ack_t& msg) {
  // Only an ack of this run, from a participant, for the tick being waited on: an end_run from
  // anyone else is ignored.
  if (msg.seq != seq_ || !participant_set_.count(msg.participant) || !runIdAccepted(msg.run_id, run_id_)) return;
  acked_.insert(msg.participant);
  next_answer_[msg.participant] = std::max(msg.next_seq, seq_ + 1);
  if (msg.end_run && !end_requested_) {
    end_requested_ = true;
    side_->log("plant: " + msg.participant + " ended the run at t = " + std::to_string(sim_.time()) + " s");
  }
}

bool PlantNode::awaited(const std::string& participant) const {
  return current_final_tick_ || next_answer_.at(participant) <= seq_;
}

void PlantNode::applyCommandsAndWatchdog() {
  const CommandGate::Watchdog w = commands_.updateWatchdog(sim_.time());
  if (w.just_tripped) {
    std::ostringstream text;
    text << "plant: watchdog: no valid thruster command for " << cfg_.watchdog_timeout_s << " s at t = " << sim_.time()
         << " s" << (commands_.lastCommandTimeS() < 0.0 ? " (none since the start)" : "")
         << "; thrusters held at zero";
    side_->log(text.str());
  }
  sim_.setThrusterCommands(commands_.applied());
}

void PlantNode::publishTick(bool final_tick) {
  const int64_t t_us = utime();
  const Vec3 p = sim_.positionNed();
  const Eigen::Quaterniond q = sim_.quatNedBody();
  const Vec3 a = sim_.rpy();
  const Vec6 nu = sim_.nuBody();
  const Vec6 nudot = sim_.nuDotBody();
  const Vec6 nur = sim_.nuWaterBody();
  const Vec3 current = sim_.currentNed();

  auv::vehicle_state_t s{};
  s.utime = t_us;
  for (int i = 0; i < 3; ++i) {
    s.position_ned[i] = p[i];
    s.rpy[i] = a[i];
    s.velocity_body[i] = nu[i];
    s.angular_velocity_body[i] = nu[3 + i];
    s.acceleration_body[i] = nudot[i];
    s.angular_acceleration_body[i] = nudot[3 + i];
    s.velocity_water_body[i] = nur[i];
    s.current_ned[i] = current[i];
  }
  s.quat_wxyz_ned_body[0] = q.w();
  s.quat_wxyz_ned_body[1] = q.x();
  s.quat_wxyz_ned_body[2] = q.y();
  s.quat_wxyz_ned_body[3] = q.z();
  s.submerged_fraction = sim_.submergedFraction();
  lcm_.publish(ch("AUV_STATE"), &s);

  const NavMeasurement m = sim_.measure();
  auv::nav_t n{};
  n.utime = t_us;
  n.valid = m.valid_mask;
  n.depth = m.depth_m;
  n.altitude = m.altitude_m;
  for (int i = 0; i < 3; ++i) {
    n.position_ned[i] = m.position_ned_m[i];
    n.rpy[i] = m.rpy_rad[i];
    n.velocity_body[i] = m.velocity_body_m_s[i];
    n.angular_velocity_body[i] = m.angular_velocity_body_rad_s[i];
  }
  lcm_.publish(ch("AUV_NAV"), &n);

  auv::thruster_state_t ts{};
  ts.utime = t_us;
  ts.num_thrusters = static_cast<int32_t>(sim_.thrusters().size());
  ts.energy_total = 0.0;
  for (const auto& t : sim_.thrusters()) {
    ts.names.push_back(t.spec().name);
    ts.command_applied.push_back(t.command());
    ts.thrust.push_back(t.thrust());
    ts.shaft_speed.push_back(t.shaftSpeedRpm());
    ts.power.push_back(t.power());
    ts.energy.push_back(t.energy());
    ts.energy_total += t.energy();
  }
  ts.watchdog_tripped = commands_.watchdogTripped();
  const double last_command_s = commands_.lastCommandTimeS();
  ts.last_command_utime = last_command_s < 0 ? -1 : static_cast<int64_t>(std::llround(last_command_s * 1e6));
  ts.commands_accepted = commands_.acceptedCount();
  ts.commands_invalid = commands_.invalidCount();
  ts.commands_clamped = commands_.clampedCount();
  ts.commands_foreign = commands_.foreignCount();
  lcm_.publish(ch("AUV_THRUSTER_STATE"), &ts);

  publishClock(final_tick);
}

void PlantNode::publishClock(bool final_tick) {
  auv::sim_clock_t c{};
  c.utime = utime();
  c.seq = seq_;
  c.run_id = run_id_;
  c.control_period_us = static_cast<int64_t>(std::llround(cfg_.clock.control_period_s * 1e6));
  c.mode = cfg_.clock.lockstep ? auv::sim_clock_t::MODE_LOCKSTEP : auv::sim_clock_t::MODE_REALTIME;
  c.realtime_factor = cfg_.clock.lockstep ? 0.0 : cfg_.clock.realtime_factor;
  c.final_tick = final_tick;
  c.honours_next_seq = true;
  lcm_.publish(ch("SIM_CLOCK"), &c);
}

void PlantNode::publishHeartbeat(int8_t state, const std::string& text) {
  auv::heartbeat_t h{};
  h.utime = utime();
  h.name = "plant";
  h.pid = static_cast<int32_t>(getpid());
  h.state = state;
  h.status_text = text;
  h.messages_received = messages_received_;
  h.messages_dropped = messages_dropped_;
  h.messages_invalid = commands_.invalidCount();
  lcm_.publish(ch("AUV_HEARTBEAT"), &h);
  last_heartbeat_wall_s_ = wallSeconds();
}

void PlantNode::maybeHeartbeat() {
  if (wallSeconds() - last_heartbeat_wall_s_ >= 1.0) {
    publishHeartbeat(auv::heartbeat_t::STATE_RUNNING, commands_.watchdogTripped() ? "watchdog tripped" : "");
    // One progress line per wall second: the launcher shows it without listening to the bus.
    std::ostringstream text;
    text << "plant: progress t = " << sim_.time() << " s";
    side_->log(text.str());
  }
}

bool PlantNode::waitForAcks() {
  const double start = wallSeconds();
  const double deadline = start + cfg_.clock.ack_timeout_s;
  double last_clock = start;
  auto all_answered = [this] {
    for (const auto& p : participant_set_) {
      if (awaited(p) && !acked_.count(p)) return false;
    }
    return true;
  };
  while (!all_answered()) {
    if (stop_requested_) return true;
    const double now = wallSeconds();
    if (now >= deadline) {
      missing_text_.clear();
      for (const auto& p : options_.participants) {
        if (awaited(p) && !acked_.count(p)) missing_text_ += (missing_text_.empty() ? "" : ", ") + p;
      }
      return false;
    }
    // A participant that missed this tick's clock (UDP gives no guarantee) gets it again.
    if (now - last_clock >= 1.0) {
      publishClock(current_final_tick_);
      last_clock = now;
    }
    const int wait_ms = static_cast<int>(std::min(deadline - now, 0.5) * 1000.0) + 1;
    if (serve(wait_ms) < 0) {
      if (stop_requested_) return true;  // the signal interrupted the wait: stop normally
      return false;
    }
    maybeHeartbeat();
  }
  return true;
}

double PlantNode::Host::wallNowS() { return wallSeconds(); }

void PlantNode::Host::serveBus(int timeout_ms) {
  node_.serve(timeout_ms);
  node_.maybeHeartbeat();
}

void PlantNode::Host::sleepFor(double duration_s) {
  std::this_thread::sleep_for(std::chrono::duration<double>(duration_s));
}

void PlantNode::recordTickStart() {
  const std::optional<TickPacer::LateTick> late = pacer_.tickStarted(wallSeconds(), sim_.time());
  if (late) {
    const double window_s = 0.06;  // a steal sample period (50 ms) and a margin on either side
    side_->noteLateTick(late->previous_start_s - window_s, late->start_s + window_s, late->slot);
  }
}

namespace {
// p50 and p99 to within QuantileHistogram::resolution (max(0.5 us, 0.5 %)), max exact.
nlohmann::json msJson(const QuantileHistogram& h) {
  return {{"p50", h.quantile(0.50) * 1e3}, {"p99", h.quantile(0.99) * 1e3}, {"max", h.max() * 1e3}};
}
}  // namespace

nlohmann::json PlantNode::timingJson() const {
  nlohmann::json j;
  j["mode"] = cfg_.clock.lockstep ? "lockstep" : "realtime";
  if (cfg_.clock.lockstep || pacer_.periodDeviationS().count() < 1) return j;
  const double period = pacer_.wallPeriodS();
  j["realtime_factor"] = cfg_.clock.realtime_factor;
  j["keep_cpu_awake"] = kept_awake_;  // asked for (clock.keep_cpu_awake) and running
  j["loop_cpu"] = loop_cpu_ >= 0 ? nlohmann::json(loop_cpu_) : nlohmann::json(nullptr);
  j["sched_fifo"] = options_.granted.sched_fifo;        // what the plant was granted, which the
  j["memory_locked"] = options_.granted.memory_locked;  // figures below depend on
  j["wall_period_ms"] = period * 1e3;
  j["periods"] = pacer_.periodDeviationS().count();
  // Quantiles from fixed histograms (the memory does not grow with the run): within 0.5 us or
  // 0.5 % of the value, whichever is larger; the maxima are exact.
  j["quantile_resolution"] = {{"absolute_ms", 0.5 * QuantileHistogram::kLinearBinS * 1e3}, {"relative", 0.005}};
  j["period_deviation_ms"] = msJson(pacer_.periodDeviationS());
  // How late each tick started against its target instant, and the loop's own work per tick:
  // a late tick after short work was a late wake-up (scheduler, hypervisor), not the loop.
  j["start_late_ms"] = msJson(pacer_.startLateS());
  j["tick_work_ms"] = msJson(pacer_.tickWorkS());
  if (steal_start_s_ >= 0 && steal_end_s_ >= 0) {  // /proc/stat counts in 10 ms ticks
    j["cpu_steal_ms"] = std::round((steal_end_s_ - steal_start_s_) * 1e3);
  }
  nlohmann::json detail = nlohmann::json::array();
  const std::vector<TickPacer::MissedTick>& missed = pacer_.missedDetail();
  for (std::size_t k = 0; k < missed.size(); ++k) {
    const TickPacer::MissedTick& m = missed[k];
    detail.push_back({{"wall_since_start_s", m.wall_since_start_s},
                      {"period_ms", m.period_s * 1e3},
                      {"previous_tick_work_ms", m.previous_tick_work_s >= 0 ? m.previous_tick_work_s * 1e3 : -1.0},
                      {"cpu_steal_nearby_ms", (side_ ? side_->stolenAround(static_cast<int>(k)) : -1.0) * 1e3}});
  }
  j["missed_ticks"] = pacer_.missedTicks();
  j["missed_ticks_with_cpu_steal"] = side_ ? side_->lateTicksWithSteal() : 0;
  j["missed_tick_detail"] = detail;
  return j;
}

// Real-time mode: ask for a real-time scheduling class and locked memory, as a hardware-in-the-
// loop simulator would, so other work on the machine cannot delay a tick. Without the privilege
// the plant says so and runs at normal priority. Called before LCM starts its receive thread,
// which inherits the class.
RealtimeGrants requestRealtimeScheduling() {
  RealtimeGrants granted;
  sched_param param{};
  param.sched_priority = 20;
  granted.sched_fifo = sched_setscheduler(0, SCHED_FIFO, &param) == 0;
  if (!granted.sched_fifo) {
    std::cerr << "plant: real-time mode without SCHED_FIFO (not permitted): ticks may jitter under load\n";
  }
  granted.memory_locked = mlockall(MCL_CURRENT | MCL_FUTURE) == 0;
  if (!granted.memory_locked) std::cerr << "plant: real-time mode without locked memory (not permitted)\n";
  return granted;
}

int PlantNode::run() {
  const int64_t total_ticks = static_cast<int64_t>(std::llround(cfg_.duration_s / cfg_.clock.control_period_s));
  side_ = std::make_unique<SideThread>(cfg_.clock.lockstep ? 0.0 : 0.05);
  if (!establishRunId()) {
    side_->stop();
    std::cerr << "plant: stopped before the run started (no AUVSIM_RUN heard)\n";
    publishHeartbeat(auv::heartbeat_t::STATE_DONE, "stopped");
    return kExitOk;
  }
  // The start-up handshake: tick 0 only once every participant is there to hear it.
  if (!awaitParticipantHeartbeats()) {
    std::ostringstream out;
    out << "lockstep participant(s) " << missing_text_ << " did not answer tick 0 within " << cfg_.clock.ack_timeout_s
        << " s: no heartbeat from them before the start";
    const std::string text = out.str();
    side_->stop();
    std::cerr << "plant: " << text << "\n";
    publishHeartbeat(auv::heartbeat_t::STATE_FAULT, text);
    return kExitParticipantTimeout;
  }
  handshake_ = false;
  if (via_lcm_) {
    lcm_.unsubscribe(heartbeat_sub_);
    lcm_.unsubscribe(run_info_sub_);
    filterReceiveSocket(options_.lcm_url, {ch("AUV_THRUSTER_CMD"), ch("SIM_ACK")});  // what it reads now
  } else {
    group_.setFilter({ch("AUV_THRUSTER_CMD"), ch("SIM_ACK")});
  }
  if (!cfg_.clock.lockstep) {
    // No allocation in the tick loop: the pacer's statistics are fixed histograms and its
    // missed-tick details reserved up front.
    steal_start_s_ = cpuStealSeconds();
    if (cfg_.clock.keep_cpu_awake && options_.loop_cpu != kNoLoopCpu) {
      // After LCM started its receive thread, which stays unpinned.
      loop_cpu_ = pinThreadToCpu(options_.loop_cpu);
      if (loop_cpu_ >= 0) keep_awake_ = std::make_unique<KeepAwake>(loop_cpu_);
      if (loop_cpu_ < 0 || !keep_awake_->started()) {
        side_->log("plant: real time: could not " + std::string(loop_cpu_ < 0 ? "pin the tick loop to a CPU"
                                                                              : "start the thread keeping its CPU awake") +
                   "; ticks may be late on a virtual machine");
        keep_awake_.reset();
      }
      kept_awake_ = keep_awake_ != nullptr;
    }
  }
  wall_start_s_ = wallSeconds();
  pacer_.start(wall_start_s_);
  publishHeartbeat(auv::heartbeat_t::STATE_RUNNING, "starting");
  for (seq_ = 0;; ++seq_) {
    const bool final_tick = seq_ >= total_ticks || stop_requested_ || end_requested_;
    acked_.clear();
    current_final_tick_ = final_tick;
    if (!cfg_.clock.lockstep) recordTickStart();
    publishTick(final_tick);
    if (cfg_.clock.lockstep) {
      if (!waitForAcks()) {
        std::ostringstream out;
        out << "lockstep participant(s) " << missing_text_ << " did not answer tick " << seq_ << " within "
            << cfg_.clock.ack_timeout_s << " s";
        const std::string text = out.str();
        std::cerr << "plant: " << text << "\n";
        publishHeartbeat(auv::heartbeat_t::STATE_FAULT, text);
        return kExitParticipantTimeout;
      }
    } else {
      // Real time: take whatever has arrived, without waiting.
      while (serve(0) > 0) {
      }
    }
    if (final_tick) break;
    applyCommandsAndWatchdog();
    try {
      for (int i = 0; i < steps_per_tick_; ++i) sim_.step();
    } catch (const SimulationDiverged& e) {
      // MuJoCo reset the state: the run ends here, its reason the last line of the log (the
      // progress lines queued before it), the participants told by a fault heartbeat.
      keep_awake_.reset();
      side_->stop();
      std::cerr << "plant: " << e.what() << "\n";
      publishHeartbeat(auv::heartbeat_t::STATE_FAULT, e.what());
      return kExitDiverged;
    }
    if (!cfg_.clock.lockstep) {
      pacer_.tickWorkDone(wallSeconds());
      pacer_.waitForTick(sim_.time(), pacing_host_);
    }
    maybeHeartbeat();
  }
  const double wall = wallSeconds() - wall_start_s_;
  keep_awake_.reset();
  if (!cfg_.clock.lockstep) steal_end_s_ = cpuStealSeconds();
  side_->stop();  // every queued line written before the final ones
  std::cerr << "plant: done at t = " << sim_.time() << " s after " << wall << " s wall ("
            << (wall > 0 ? sim_.time() / wall : 0.0) << "x real time), " << commands_.acceptedCount()
            << " commands accepted, " << commands_.invalidCount() << " invalid, " << commands_.clampedCount()
            << " clamped\n";
  publishHeartbeat(auv::heartbeat_t::STATE_DONE,
                   stop_requested_ ? "stopped" : end_requested_ ? "ended by a participant" : "duration reached");
  return kExitOk;
}

}  // namespace auvsim
