// bus_logger: records every message on the bus into an LCM event log (lcm-logger format,
// replayable with lcm-logplayer), as a lockstep participant. It answers SIM_CLOCK tick k only
// after writing everything it received before that tick, and it answers every N-th tick and the
// final one (sim_ack_t.next_seq), so in lockstep the plant is never more than N ticks ahead of
// it, and what it has not written yet stays queued: no message is dropped (lcm-logger, which
// cannot answer, drops under load). A tick sent again (the plant's ack was lost) is acked again.
// It publishes heartbeat_t on AUV_HEARTBEAT as NAME: STARTING once it records, RUNNING about once
// a wall-clock second (checked where the loop already looks at the clock after each wake-up or
// 100 ms timeout: no cost per message beyond a comparison), STOPPING on the stop signal and DONE
// (or FAULT) at the end. It logs its own heartbeats like everyone else's. A plant's heartbeat in
// state STARTING (the plant waiting for its participants before tick 0) is answered at once with
// one of its own. It answers only SIM_CLOCK of its run id (--run-id, AUVSIM_RUN_ID, else the first
// nonzero one of AUVSIM_RUN or SIM_CLOCK it hears) and acks with it; a SIM_CLOCK of another run
// id is counted as invalid in its heartbeat (it is logged all the same: the log keeps the bus).
// On SIGINT/SIGTERM it drains its socket, then closes the file.
//
// On a udpm:// bus it wakes only when there is something to answer (group_receiver.hpp): the
// messages queue in a socket it does not wait on, and a second socket, filtered in the kernel,
// rings for the clocks it acks (and every 4th tick, so its queue stays short), heartbeats and
// AUVSIM_RUN; it then writes everything queued, in arrival order. It publishes through LCM, which
// never subscribes and so starts no receive thread. On another provider it subscribes to
// everything through LCM.
#include <chrono>
#include <csignal>
#include <cstdio>
#include <cstdlib>
#include <iostream>
#include <string>

#include <unistd.h>

#include <lcm/lcm-cpp.hpp>
#include <poll.h>

#include "auv/heartbeat_t.hpp"
#include "auv/run_info_t.hpp"
#include "auv/sim_ack_t.hpp"
#include "auv/sim_clock_t.hpp"
#include "node/group_receiver.hpp"
#include "node/run_id.hpp"

namespace {

using auvsim::ClockGate;
using auvsim::GroupReceiver;
using auvsim::plainChannel;
using auvsim::udpmPort;

volatile std::sig_atomic_t g_stop = 0;
void onSignal(int) { g_stop = 1; }

const char* kUsage = R"(bus_logger: lockstep LCM event logger.

usage: bus_logger --output FILE [--lcm-url URL] [--channel-prefix P] [--name NAME] [--ack-every N]
                  [--run-id N]

--lcm-url defaults to LCM_DEFAULT_URL, else )" AUVSIM_DEFAULT_LCM_URL R"(.

Writes every message on the LCM network to FILE (lcm-logger format). Acks every N-th lockstep
SIM_CLOCK tick (default 20; 1 = every tick) and the final one on SIM_ACK as participant NAME
(default: logger), after writing what came before it; the plant waits for it only on those
(when its clock honours next_seq; otherwise every tick is acked); a tick sent again is acked again.
Publishes AUV_HEARTBEAT as NAME about once a second (STARTING, RUNNING, STOPPING, DONE; utime =
newest SIM_CLOCK utime or -1; messages received, dropped = SIM_CLOCK that did not decode and, on a
udpm bus, datagrams the kernel could not queue for it: its receive buffer, recv_buf_size, was full;
those are also named on stderr and in the heartbeat's text).
Answers a plant's STARTING heartbeat at once with its own (the plant waits for every participant's
heartbeat before tick 0).
--run-id N (1 ... 2^63-1; default: the environment variable AUVSIM_RUN_ID, else the first nonzero run
id of an AUVSIM_RUN or SIM_CLOCK it hears): it answers only SIM_CLOCK of that run id and acks with it;
a SIM_CLOCK of another run id (0, untagged, included), or past the tick its last ack named as the next
it answers, counts in messages_invalid and is not answered.
Stops on SIGINT or SIGTERM, after draining the socket. Exit 0 ok, 2 bad arguments, 4 I/O error.
)";

class BusLogger {
 public:
  BusLogger(const std::string& url, std::string prefix, std::string name, int ack_every, int64_t run_id,
            lcm::LogFile* log)
      : lcm_(url), prefix_(std::move(prefix)), name_(std::move(name)), ack_every_(ack_every), run_id_(run_id),
        log_(log), heartbeat_channel_(prefix_ + "AUV_HEARTBEAT"), run_channel_(prefix_ + "AUVSIM_RUN"),
        clock_channel_(prefix_ + "SIM_CLOCK"), ack_channel_(prefix_ + "SIM_ACK") {
    std::string why;
    if (plainChannel(heartbeat_channel_) && group_.open(url, &why) && ringBell()) {
      return;  // the udpm path: LCM only publishes
    }
    if (udpmPort(url) >= 0) std::cerr << "bus_logger: receiving through LCM (" << why << ")\n";
    via_lcm_ = true;
    // LCM discards what a subscription has not handled beyond its capacity: 30 messages by
    // default, which a logger a few ticks behind exceeded (it lost whole ticks). In lockstep the
    // lag is at most ack_every ticks of about ten messages each.
    lcm_.subscribe(".*", &BusLogger::onMessage, this)->setQueueCapacity(100000);
  }
  bool good() { return lcm_.good(); }

  int run() {
    using clock = std::chrono::steady_clock;
    heartbeat(auv::heartbeat_t::STATE_STARTING, "recording");
    auto next_flush = clock::now() + std::chrono::milliseconds(100);  // a crash loses at most 0.1 s
    auto next_beat = clock::now() + std::chrono::seconds(1);
    while (!g_stop) {
      // A stop signal interrupts the wait (-1): that is the normal way out, then drain.
      if (!wait(100) && !g_stop) return fault("receive failed");
      if (write_failed_) return fault("log write failed");
      // One clock read per wake-up or timeout, shared by the flush and the heartbeat.
      const auto now = clock::now();
      if (now >= next_flush) {
        std::fflush(log_->getFilePtr());
        next_flush = now + std::chrono::milliseconds(100);
      }
      if (now >= next_beat) {
        heartbeat(auv::heartbeat_t::STATE_RUNNING, lost_ ? "recording; " + lostText() : "recording");
        next_beat = now + std::chrono::seconds(1);
      }
    }
    heartbeat(auv::heartbeat_t::STATE_STOPPING, "draining");
    if (via_lcm_) {
      while (lcm_.handleTimeout(0) > 0) {  // drain what is already queued
      }
    } else if (group_.drain(sink_) < 0) {
      return fault("receive failed");
    }
    if (write_failed_) return fault("log write failed");
    std::fflush(log_->getFilePtr());
    checkLost();
    heartbeat(auv::heartbeat_t::STATE_DONE, lost_ ? "log complete but for " + lostText() : "log complete");
    return 0;
  }

 private:
  // Waits up to timeout_ms for something to answer, then records everything received; false on
  // a receive error (or a signal: g_stop then says so).
  bool wait(int timeout_ms) {
    if (via_lcm_) return lcm_.handleTimeout(timeout_ms) >= 0;
    pollfd bell{group_.bellFd(), POLLIN, 0};
    if (poll(&bell, 1, timeout_ms) < 0) return false;
    if (bell.revents & POLLIN) group_.silenceBell();
    if (group_.drain(sink_) < 0) return false;
    checkLost();
    if (bell_next_ != next_answer_ || bell_ack_ != last_ack_.seq || bell_run_id_ != run_id_) ringBell();
    return true;
  }

  // The bell rings for heartbeats (a plant waiting for us before tick 0), AUVSIM_RUN (the run id)
  // and the clocks we answer: the next one acked, the last one again, the final one; and every
  // 4th tick (at most every ack_every-th), so that the queue never holds more than a few ticks.
  bool ringBell() {
    uint32_t every = 1;
    while (every * 2 <= static_cast<uint32_t>(std::min(ack_every_, 4))) every *= 2;
    const ClockGate gate{clock_channel_, run_id_, last_ack_.seq, next_answer_, every - 1};
    bell_next_ = next_answer_;
    bell_ack_ = last_ack_.seq;
    bell_run_id_ = run_id_;
    return group_.setBell({heartbeat_channel_, run_channel_}, gate);
  }

  void checkLost() {
    if (group_.overflows() != lost_) {
      lost_ = group_.overflows();
      std::cerr << "bus_logger: " << lostText() << "\n";
    }
  }
  std::string lostText() const {
    return std::to_string(lost_) + " datagrams lost (the receive buffer was full: raise recv_buf_size)";
  }

  void heartbeat(int8_t state, const std::string& text) {
    auv::heartbeat_t hb{};
    hb.utime = last_utime_;
    hb.name = name_;
    hb.pid = static_cast<int32_t>(getpid());
    hb.state = state;
    hb.status_text = text;
    hb.messages_received = received_;
    hb.messages_dropped = dropped_ + lost_;  // lost: datagrams the kernel could not queue for us
    hb.messages_invalid = invalid_;
    lcm_.publish(heartbeat_channel_, &hb);
  }

  int fault(const std::string& text) {
    heartbeat(auv::heartbeat_t::STATE_FAULT, text);
    return 4;
  }

  void onMessage(const lcm::ReceiveBuffer* rbuf, const std::string& channel) {
    record(channel, static_cast<const uint8_t*>(rbuf->data), static_cast<int>(rbuf->data_size), rbuf->recv_utime);
  }

  // Writes one message to the log, then does what it asks of the logger (an ack, a heartbeat).
  void record(const std::string& channel, const uint8_t* data, int size, int64_t recv_utime) {
    ++received_;
    lcm::LogEvent ev;
    ev.eventnum = 0;  // assigned by the log
    ev.timestamp = recv_utime;
    ev.channel = channel;
    ev.datalen = static_cast<int32_t>(size);
    ev.data = const_cast<uint8_t*>(data);
    if (log_->writeEvent(&ev) != 0) write_failed_ = true;
    if (channel == heartbeat_channel_) {
      auv::heartbeat_t hb;
      if (hb.decode(data, 0, size) >= 0 && hb.name == "plant" && hb.state == auv::heartbeat_t::STATE_STARTING) {
        heartbeat(auv::heartbeat_t::STATE_RUNNING, "recording");  // the plant waits for us before tick 0
      }
      return;
    }
    if (channel == run_channel_) {
      auv::run_info_t info;
      if (run_id_ == 0 && info.decode(data, 0, size) >= 0 && info.run_id != 0) run_id_ = info.run_id;
      return;
    }
    if (channel == clock_channel_) {
      auv::sim_clock_t clock;
      if (clock.decode(data, 0, size) < 0) {
        ++dropped_;
        return;
      }
      if (run_id_ == 0 && clock.run_id != 0) run_id_ = clock.run_id;  // the first run heard
      if (!auvsim::runIdAccepted(clock.run_id, run_id_)) {
        ++invalid_;  // another run's clock: not ours to answer
        return;
      }
      if (clock.utime > last_utime_) last_utime_ = clock.utime;
      if (clock.mode != auv::sim_clock_t::MODE_LOCKSTEP) return;
      if (clock.seq == last_ack_.seq && clock.run_id == last_ack_.run_id) {  // sent again: our ack was lost
        lcm_.publish(ack_channel_, &last_ack_);
        return;
      }
      if (last_ack_.seq >= 0) {
        // Ticks only go forward, and never past the one our last ack named (next_seq, or seq + 1 when
        // the plant waits for every tick): the plant cannot have gone further without our ack, so
        // such a clock is forged or of a broken plant (docs/bus.md, *Seq policy*). Before our
        // first ack any seq is taken, as the Python participants do.
        if (clock.seq < last_ack_.seq) return;  // an old tick, sent again for someone else
        const int64_t bound = clock.honours_next_seq ? next_answer_ : last_ack_.seq + 1;
        if (clock.seq > bound) {
          ++invalid_;
          return;
        }
      }
      if (clock.honours_next_seq && clock.seq < next_answer_ && !clock.final_tick) return;  // not awaited
      auv::sim_ack_t ack{};
      ack.utime = clock.utime;
      ack.seq = clock.seq;
      ack.participant = name_;
      ack.run_id = clock.run_id;
      ack.next_seq = clock.seq + ack_every_;
      ack.end_run = false;
      lcm_.publish(ack_channel_, &ack);
      next_answer_ = ack.next_seq;
      last_ack_ = ack;
    }
  }

  lcm::LCM lcm_;
  std::string prefix_;
  std::string name_;
  int ack_every_;
  int64_t next_answer_ = 0;  // the next tick to answer
  auv::sim_ack_t last_ack_ = [] {  // seq -1: no tick acked yet (ticks count from 0)
    auv::sim_ack_t a{};
    a.seq = -1;
    return a;
  }();
  int64_t last_utime_ = -1;   // newest SIM_CLOCK utime (heartbeat)
  int64_t received_ = 0;      // every message, its own heartbeats included
  int64_t dropped_ = 0;       // SIM_CLOCK that did not decode
  int64_t invalid_ = 0;       // SIM_CLOCK of another run id, or past the tick we answer next
  int64_t run_id_ = 0;        // 0: none yet
  lcm::LogFile* log_;
  bool write_failed_ = false;
  const std::string heartbeat_channel_, run_channel_, clock_channel_, ack_channel_;
  GroupReceiver group_;   // the udpm path
  bool via_lcm_ = false;  // another provider: LCM receives
  GroupReceiver::Sink sink_ = [this](const std::string& c, const uint8_t* d, int n, int64_t t) { record(c, d, n, t); };
  int64_t bell_next_ = -1, bell_ack_ = -2, bell_run_id_ = -1;  // what the bell's filter was made for
  uint32_t lost_ = 0;     // datagrams the kernel could not queue for us
};

}  // namespace

int main(int argc, char** argv) {
  std::string output, url, prefix, name = "logger";
  int ack_every = 20;
  std::string run_id_text, run_id_source = "--run-id";
  if (const char* env = std::getenv("AUVSIM_RUN_ID"); env != nullptr && *env != '\0') {
    run_id_text = env;
    run_id_source = "AUVSIM_RUN_ID";
  }
  for (int i = 1; i < argc; ++i) {
    const std::string a = argv[i];
    if (a == "--help" || a == "-h") {
      std::cout << kUsage;
      return 0;
    }
    if (i + 1 >= argc) {
      std::cerr << "bus_logger: " << a << " needs a value\n" << kUsage;
      return 2;
    }
    if (a == "--output") output = argv[++i];
    else if (a == "--lcm-url") url = argv[++i];
    else if (a == "--channel-prefix") prefix = argv[++i];
    else if (a == "--name") name = argv[++i];
    else if (a == "--run-id") {
      run_id_text = argv[++i];
      run_id_source = "--run-id";
    }
    else if (a == "--ack-every") {
      try {
        ack_every = std::stoi(argv[++i]);
      } catch (const std::exception&) {
        ack_every = 0;
      }
      if (ack_every < 1) {
        std::cerr << "bus_logger: --ack-every needs a whole number >= 1, got '" << argv[i] << "'\n";
        return 2;
      }
    }
    else {
      std::cerr << "bus_logger: unknown argument '" << a << "'\n" << kUsage;
      return 2;
    }
  }
  int64_t run_id = 0;
  if (!run_id_text.empty()) {
    const auto id = auvsim::parseRunId(run_id_text);
    if (!id || run_id_text == "random") {
      std::cerr << "bus_logger: " << run_id_source << " '" << run_id_text
                << "': expected a whole number from 1 to 9223372036854775807\n";
      return 2;
    }
    run_id = *id;
  }
  if (output.empty()) {
    std::cerr << "bus_logger: --output is required\n" << kUsage;
    return 2;
  }
  std::signal(SIGINT, onSignal);
  std::signal(SIGTERM, onSignal);
  lcm::LogFile log(output, "w");
  if (!log.good()) {
    std::cerr << "bus_logger: cannot write " << output << "\n";
    return 4;
  }
  if (url.empty()) {
    const char* env = std::getenv("LCM_DEFAULT_URL");
    url = env != nullptr && *env != '\0' ? env : AUVSIM_DEFAULT_LCM_URL;
  }
  BusLogger logger(url, prefix, name, ack_every, run_id, &log);
  if (!logger.good()) {
    std::cerr << "bus_logger: LCM could not start on '" << url << "'\n";
    return 4;
  }
  return logger.run();  // the log file is closed by its destructor
}
