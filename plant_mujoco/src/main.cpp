// plant_mujoco: the hull process. Thin main: arguments -> config -> node (or benchmark).
#include <csignal>
#include <cstdlib>
#include <fstream>
#include <iostream>
#include <sstream>
#include <string>
#include <vector>

#include "hull/hull_sim.hpp"
#include "node/plant_node.hpp"
#include "node/run_id.hpp"

namespace {

const char* kUsage = R"(plant_mujoco: MuJoCo 2.2 AUV hull with added mass, damping, buoyancy and thrusters.

usage: plant_mujoco --config PLANT_CONFIG.json [options]
       plant_mujoco --config PLANT_CONFIG.json --bench [STEPS]

The config is the resolved plant config that `auvsim run` writes into the run folder
(plant_config.json): vehicle, environment, initial state, sensors, clock, duration, seed.

options:
  --lcm-url URL            LCM provider URL (default: LCM_DEFAULT_URL, else )" AUVSIM_DEFAULT_LCM_URL R"()
  --channel-prefix P       prefix for every channel name (default: none)
  --participants A,B,...   lockstep participants whose SIM_ACK each tick awaits, from the tick each one
                           names in its last ack's next_seq on; an ack with end_run makes the next tick
                           the final one. Before tick 0 the plant waits (up to clock.ack_timeout_s) for
                           an AUV_HEARTBEAT from each, sending its own STARTING heartbeat every 0.2 s,
                           which they answer at once (default: none; without a run id, the first
                           AUVSIM_RUN's participants)
  --run-id N|random        the run id (1 ... 2^63-1) to stamp on every SIM_CLOCK and to accept on acks
                           and thruster commands (default: the environment variable AUVSIM_RUN_ID,
                           which auvsim run sets). Without one the plant takes the run id, and with no
                           --participants the participants, of the first AUVSIM_RUN it hears, so a
                           plant started by hand joins a launcher's run; random: make one (runs with
                           no launcher: benchmarks, probes). Messages of another run id (0 included)
                           are ignored
  --write-model FILE       write the generated MJCF to FILE
  --write-coefficients F   write the resolved coefficients (JSON) to F
  --write-timing FILE      at exit, write clock timing (real-time mode: period jitter p50/p99/max, missed ticks)
  --loop-cpu N|none        real time with clock.keep_cpu_awake: the CPU to pin the tick loop to and keep
                           awake (default: the highest-numbered one allowed; none: do not pin)
  --bench [STEPS]          print microseconds per physics step, bare MuJoCo vs with hydrodynamics,
                           on the same model (default 200000 steps); no LCM
  --help                   this text

publishes: AUV_STATE, AUV_NAV, AUV_THRUSTER_STATE, SIM_CLOCK, AUV_HEARTBEAT
subscribes: AUV_THRUSTER_CMD, SIM_ACK; before tick 0 AUV_HEARTBEAT and AUVSIM_RUN
accepted: an ack of its run id from a participant for the tick it waits on (an end_run from anyone
else is ignored); a thruster command of its run id answering the current tick (lockstep), or in
real time not newer than the current tick nor older than the last one accepted; the others are
counted in AUV_THRUSTER_STATE commands_foreign
exit status: 0 done, 2 bad config or arguments, 3 a lockstep participant did not answer, 4 bus error,
  5 the simulation became unstable (MuJoCo found a NaN, Inf or huge value: the last line of the log says which)
)";

std::vector<std::string> splitCommas(const std::string& s) {
  std::vector<std::string> out;
  std::stringstream ss(s);
  std::string item;
  while (std::getline(ss, item, ',')) {
    if (!item.empty()) out.push_back(item);
  }
  return out;
}

double benchMicrosecondsPerStep(const auvsim::PlantConfig& config, bool hydro, long steps) {
  // The seabed out of reach: bare MuJoCo (no buoyancy) would otherwise fall onto it and time the
  // contact solver, not the hydrodynamics. Collision detection still runs in both.
  auvsim::PlantConfig cfg = config;
  cfg.environment.seabed_depth_m = 1e9;
  auvsim::HullSim sim(cfg, hydro);
  std::vector<double> commands(cfg.vehicle.thrusters.size(), 0.3);
  sim.setThrusterCommands(commands);
  for (long i = 0; i < steps / 10; ++i) sim.step();  // warm-up
  const double t0 = auvsim::wallSeconds();
  for (long i = 0; i < steps; ++i) sim.step();
  return (auvsim::wallSeconds() - t0) / steps * 1e6;
}

void onSignal(int) { auvsim::PlantNode::requestStop(); }

}  // namespace

int main(int argc, char** argv) {
  std::string config_path, model_out, coeff_out, timing_out;
  auvsim::NodeOptions options;
  long bench_steps = 0;
  std::string run_id_text, run_id_source = "--run-id";
  if (const char* env = std::getenv("AUVSIM_RUN_ID"); env != nullptr && *env != '\0') {
    run_id_text = env;
    run_id_source = "AUVSIM_RUN_ID";
  }
  for (int i = 1; i < argc; ++i) {
    const std::string a = argv[i];
    auto value = [&](const char* name) -> std::string {
      if (i + 1 >= argc) {
        std::cerr << "plant_mujoco: " << name << " needs a value\n" << kUsage;
        std::exit(auvsim::kExitBadConfig);
      }
      return argv[++i];
    };
    if (a == "--help" || a == "-h") {
      std::cout << kUsage;
      return 0;
    } else if (a == "--config") {
      config_path = value("--config");
    } else if (a == "--lcm-url") {
      options.lcm_url = value("--lcm-url");
    } else if (a == "--channel-prefix") {
      options.channel_prefix = value("--channel-prefix");
    } else if (a == "--participants") {
      options.participants = splitCommas(value("--participants"));
      options.participants_given = true;
    } else if (a == "--run-id") {
      run_id_text = value("--run-id");
      run_id_source = "--run-id";
    } else if (a == "--loop-cpu") {
      const std::string cpu = value("--loop-cpu");
      char* end = nullptr;
      const long n = std::strtol(cpu.c_str(), &end, 10);
      if (cpu == "none") {
        options.loop_cpu = auvsim::kNoLoopCpu;
      } else if (!cpu.empty() && *end == '\0' && n >= 0 && n < 1024) {
        options.loop_cpu = static_cast<int>(n);
      } else {
        std::cerr << "plant_mujoco: --loop-cpu '" << cpu << "': expected a CPU number or none\n" << kUsage;
        return auvsim::kExitBadConfig;
      }
    } else if (a == "--write-model") {
      model_out = value("--write-model");
    } else if (a == "--write-coefficients") {
      coeff_out = value("--write-coefficients");
    } else if (a == "--write-timing") {
      timing_out = value("--write-timing");
    } else if (a == "--bench") {
      bench_steps = 200000;
      if (i + 1 < argc && argv[i + 1][0] != '-') bench_steps = std::stol(argv[++i]);
    } else {
      std::cerr << "plant_mujoco: unknown argument '" << a << "'\n" << kUsage;
      return auvsim::kExitBadConfig;
    }
  }
  if (!run_id_text.empty()) {
    const auto id = auvsim::parseRunId(run_id_text);
    if (!id) {
      std::cerr << "plant_mujoco: " << run_id_source << " '" << run_id_text
                << "': expected a whole number from 1 to 9223372036854775807, or random\n";
      return auvsim::kExitBadConfig;
    }
    options.run_id = *id;
  }
  if (config_path.empty()) {
    std::cerr << "plant_mujoco: --config is required\n" << kUsage;
    return auvsim::kExitBadConfig;
  }
  auvsim::PlantConfig cfg;
  try {
    cfg = auvsim::loadPlantConfig(config_path);
    if (!model_out.empty()) {
      auvsim::HullSim probe(cfg, false);
      std::ofstream(model_out) << probe.mjcf();
    }
    if (!coeff_out.empty()) std::ofstream(coeff_out) << auvsim::coefficientsJson(cfg).dump(2) << "\n";
  } catch (const std::exception& e) {
    std::cerr << "plant_mujoco: " << e.what() << "\n";
    return auvsim::kExitBadConfig;
  }

  if (bench_steps > 0) {
    const double bare = benchMicrosecondsPerStep(cfg, false, bench_steps);
    const double hydro = benchMicrosecondsPerStep(cfg, true, bench_steps);
    std::cout << "integrator " << cfg.integrator << ", timestep " << cfg.timestep_s << " s, " << bench_steps
              << " steps\n"
              << "bare_mujoco_us_per_step " << bare << "\n"
              << "with_hydrodynamics_us_per_step " << hydro << "\n"
              << "ratio " << hydro / bare << "\n";
    return 0;
  }

  std::signal(SIGINT, onSignal);
  std::signal(SIGTERM, onSignal);
  try {
    if (!cfg.clock.lockstep) options.granted = auvsim::requestRealtimeScheduling();
    if (options.lcm_url.empty()) {
      const char* env = std::getenv("LCM_DEFAULT_URL");
      options.lcm_url = env != nullptr && *env != '\0' ? env : AUVSIM_DEFAULT_LCM_URL;
    }
    auvsim::PlantNode node(cfg, options);
    const int rc = node.run();
    if (!timing_out.empty()) std::ofstream(timing_out) << node.timingJson().dump(2) << "\n";
    return rc;
  } catch (const auvsim::SimulationDiverged& e) {
    std::cerr << "plant_mujoco: " << e.what() << "\n";
    return auvsim::kExitDiverged;
  } catch (const std::exception& e) {
    std::cerr << "plant_mujoco: " << e.what() << "\n";
    return auvsim::kExitBusError;
  }
}
