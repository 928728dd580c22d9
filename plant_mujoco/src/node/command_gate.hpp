// Thruster commands as the plant takes them (thruster_command_t.lcm, docs/bus.md, "Faults"): the
// validation of a command's content, its clamping, the latest command per thruster, the counts
// the plant reports on AUV_THRUSTER_STATE, and the command watchdog. Pure (no LCM, no MuJoCo):
// the node decodes a message, asks run_id.hpp's commandAdmitted whether it belongs to the run
// and the tick, and hands its fields here; times are simulated times [s].
#pragma once

#include <cstdint>
#include <map>
#include <string>
#include <vector>

namespace auvsim {

class CommandGate {
 public:
  // thruster_names in the vehicle's order (the order of applied()); watchdog_timeout_s: the
  // simulated time without a valid command after which the thrusters are held at zero.
  CommandGate(const std::vector<std::string>& thruster_names, double watchdog_timeout_s);

  // The content of an admitted command (its run id and seq passed commandAdmitted), received at
  // simulated time sim_time_s. Valid when num_thrusters, names and values agree in size, every
  // name is one of the vehicle's thrusters and every value is finite; then every value is
  // clamped to [-1, 1] (the message counts once in clampedCount() if any value was outside),
  // applied to the thrusters it names (the others keep their last command), and sim_time_s and
  // seq are recorded. An invalid message changes nothing but invalidCount(): it is applied
  // entirely or not at all. Returns whether it was valid.
  bool offer(std::int32_t num_thrusters, const std::vector<std::string>& names, const std::vector<double>& values,
             std::int64_t seq, double sim_time_s);
  // A message on the command channel that did not decode: counted as invalid.
  void countUndecodable() { ++invalid_; }
  // A command of another run, or not for the tick (commandAdmitted false): counted, not applied.
  void countForeign() { ++foreign_; }

  // The watchdog, once per tick before the physics steps, at simulated time sim_time_s: tripped
  // while the newest valid command (t = 0 before the first one, when the thrusters are at zero
  // anyway, so a commander answering a few ticks late in real time does not trip it at the start)
  // is more than the timeout old; released by the first tick after a new valid command.
  struct Watchdog {
    bool tripped;       // this tick's thrusters are held at zero
    bool just_tripped;  // tripped at this tick, not at the previous one
  };
  Watchdog updateWatchdog(double sim_time_s);
  // What the thrusters get this tick (vehicle order): the latest valid commands, or zeros while
  // the watchdog is tripped.
  const std::vector<double>& applied() const { return tripped_ ? zeros_ : commanded_; }

  bool watchdogTripped() const { return tripped_; }
  // Simulated time of the newest valid command [s]; negative before the first.
  double lastCommandTimeS() const { return last_command_time_s_; }
  // seq of the newest valid command (commandAdmitted's last_accepted_seq); -1 before the first.
  std::int64_t lastAcceptedSeq() const { return last_accepted_seq_; }
  std::int64_t acceptedCount() const { return accepted_; }
  std::int64_t invalidCount() const { return invalid_; }
  std::int64_t clampedCount() const { return clamped_; }
  std::int64_t foreignCount() const { return foreign_; }

 private:
  std::map<std::string, int> index_;  // thruster name -> position in the vehicle's order
  double watchdog_timeout_s_;
  std::vector<double> commanded_;     // the latest valid command per thruster, in [-1, 1]
  std::vector<double> zeros_;
  std::vector<std::pair<int, double>> updates_;  // one message's checked values (kept: no allocation per command)
  double last_command_time_s_ = -1.0;
  std::int64_t last_accepted_seq_ = -1;
  bool tripped_ = false;
  std::int64_t accepted_ = 0, invalid_ = 0, clamped_ = 0, foreign_ = 0;
};

}  // namespace auvsim
