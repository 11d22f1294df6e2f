// foresight sim-hil: the simulated robot as its own process (bench/hil_simulator.hpp): the
// reference world, the drive emulators behind a CAN over UDP link, and the streaming camera ring.
// The controller is `foresight run --lockstep` (or, with time.mode: wall_clock, a plain
// `foresight run --can udp`) in another process.
#include "cli_util.hpp"
#include "commands.hpp"

#include "foresight/bench/hil_simulator.hpp"
#include "foresight/sim_hil/scenario.hpp"

#include <nlohmann/json.hpp>

#include <atomic>
#include <csignal>
#include <cstdio>

namespace foresight::apps {
namespace {

struct SimHilOptions {
  std::string config;  // empty: sim.yaml in the data folder
  std::string scenario;
  int trial = 0;
  std::string can = "udp";
  std::string camera_segment, clock_segment;
  std::optional<double> collision_margin_mm;
  bool keep_running = false;
  bool wall_clock = false;
  double max_s = 0.0;
  double exit_after_silence_s = 0.0;
  std::vector<std::string> faults;
  std::string json;
};

std::atomic<bool> g_stop{false};
extern "C" void OnSimHilSignal(int) { g_stop.store(true); }

bench::HilConfig Configure(const SimHilOptions& opt) {
  bench::HilConfig c = [&] {
    try {
      return bench::LoadHilConfig(opt.config);
    } catch (const bench::HilConfigError& e) {
      throw CommandError(e.what());
    }
  }();
  if (!opt.camera_segment.empty()) c.camera_segment = opt.camera_segment;
  if (!opt.clock_segment.empty()) c.clock_segment = opt.clock_segment;
  if (opt.collision_margin_mm) c.collision_margin_m = 1e-3 * *opt.collision_margin_mm;
  if (opt.wall_clock) c.lockstep = false;
  return c;
}

nlohmann::json FaultsJson(const bench::HilSimulator& sim) {
  nlohmann::json faults = nlohmann::json::array();
  for (const bench::FaultEvent& e : sim.fault_events()) {
    faults.push_back({{"fault", e.fault}, {"began_ns", e.began_ns}, {"ended_ns", e.ended_ns}, {"acted", e.acted}});
  }
  return faults;
}

nlohmann::json Summary(bench::HilSimulator& sim, const SimHilOptions& opt) {
  const bench::HilStats& s = sim.stats();
  return {{"scenario", opt.scenario},
          {"trial", opt.trial},
          {"periods", s.periods},
          {"sessions", s.sessions},
          {"simulated_s", s.simulated_s},
          {"stepping_wall_s", s.stepping_wall_s},
          {"wall_s", s.wall_s},
          {"real_time_factor", s.real_time_factor()},
          {"late_periods", s.late_periods},
          {"silent_periods", s.silent_periods},
          {"missing_frames", s.missing_frames},
          {"camera_frames", sim.robot().frames_streamed()},
          {"can_frames", sim.robot().frames_seen()},
          {"can_hash", std::to_string(sim.robot().frames_hash())},
          {"target_held", sim.target_held()},
          {"target_dropped", sim.target_dropped()},
          {"silent_s", s.silent_s},
          {"tool_moved_while_silent_mm", 1e3 * s.tool_moved_while_silent_m},
          {"drive_states", sim.drive_states()},
          {"faults", FaultsJson(sim)}};
}

void RunSimHil(const SimHilOptions& opt) {
  const bench::HilConfig config = Configure(opt);
  const sim_hil::Scenario scenario = sim_hil::LoadScenario(opt.scenario);
  drivers::DeviceConfig devices;
  try {
    devices = drivers::LoadDeviceConfig(config.devices_path);
  } catch (const drivers::DeviceConfigError& e) {
    throw CommandError(std::string("sim-hil: devices: ") + e.what());
  }
  sim_hil::WorldConfig wc;
  wc.collision_margin_m = config.collision_margin_m;
  sim_hil::ReferenceWorld world(scenario, wc, sim_hil::Perturbation{static_cast<std::uint64_t>(opt.trial)});
  try {
    const bench::CanLink link =
        bench::OpenCanLink(opt.can, config.udp_local_port, config.udp_remote_address, config.udp_remote_port);
    bench::HilSimulator sim(world, config, devices, *link.counted, static_cast<std::uint64_t>(opt.trial));
    std::printf("sim-hil: %s trial %d, %s, %s, camera %s (%g Hz, %g ms latency, %d slots)%s\n", opt.scenario.c_str(),
                opt.trial, config.lockstep ? ("lockstep on " + config.clock_segment).c_str() : "wall clock",
                link.where.c_str(), config.camera_segment.c_str(), config.camera_rate_hz, 1e3 * config.camera_latency_s,
                config.camera_slots, config.lockstep ? ", waiting for the controller" : "");
    std::fflush(stdout);
    for (int s : {SIGINT, SIGTERM}) std::signal(s, OnSimHilSignal);
    sim.SetExitAfterSilence(opt.exit_after_silence_s);
    try {
      std::vector<bench::SimFault> faults;
      for (const std::string& f : opt.faults) faults.push_back(bench::ParseSimFault(f));
      sim.SetFaults(faults);
    } catch (const std::invalid_argument& e) {
      throw CommandError(std::string("sim-hil --fault: ") + e.what());
    }
    sim.Run(g_stop, opt.keep_running, opt.max_s);
    for (int s : {SIGINT, SIGTERM}) std::signal(s, SIG_DFL);
    const nlohmann::json summary = Summary(sim, opt);
    const bench::HilStats& st = sim.stats();
    std::printf(
        "sim-hil: %llu period(s), %.2f simulated s, real-time factor %.2f (simulated s per wall s of stepping), "
        "%llu camera frame(s), %llu late period(s), %llu silent-controller period(s); target %s\n",
        static_cast<unsigned long long>(st.periods), st.simulated_s, st.real_time_factor(),
        static_cast<unsigned long long>(sim.robot().frames_streamed()),
        static_cast<unsigned long long>(st.late_periods), static_cast<unsigned long long>(st.silent_periods),
        sim.target_held() ? "held" : "not held");
    if (st.silent_periods > 0) {
      std::string states;
      for (const std::string& d : sim.drive_states()) states += (states.empty() ? "" : ", ") + d;
      std::printf(
          "sim-hil: the controller fell silent; the world ran on %.2f s in real time; the tool moved %.1f mm since; "
          "drives: %s\n",
          st.silent_s, 1e3 * st.tool_moved_while_silent_m, states.c_str());
    }
    if (!config.lockstep && st.late_periods > 0) {
      std::printf("sim-hil: physics could not keep pace with the wall clock in %llu period(s)\n",
                  static_cast<unsigned long long>(st.late_periods));
    }
    if (!opt.json.empty()) WriteJson(opt.json, summary);
  } catch (const CommandError&) {
    throw;
  } catch (const std::invalid_argument& e) {  // the --can text (OpenCanLink)
    throw CommandError(std::string("sim-hil --can: ") + e.what());
  } catch (const std::runtime_error& e) {
    throw CommandError(std::string("sim-hil: ") + e.what());
  }
}

}  // namespace

void RegisterSimHil(CLI::App& app) {
  auto opt = std::make_shared<SimHilOptions>();
  CLI::App* sub = app.add_subcommand("sim-hil",
                                     "The simulated robot as its own process: reference world, drive emulators "
                                     "on CAN over UDP, streaming camera into shared memory (the controller: "
                                     "foresight run --lockstep)");
  sub->add_option("--config", opt->config, "The simulator configuration")
      ->check(CLI::ExistingFile)
      ->default_str(DataDefault("sim.yaml"));
  sub->add_option("--scenario", opt->scenario, "The scene file")->required()->check(CLI::ExistingFile);
  sub->add_option("--trial", opt->trial, "The trial seed (start-pose perturbation, depth noise)")
      ->capture_default_str();
  sub->add_option("--can", opt->can,
                  "udp (the configuration's ports), udp:LOCAL_PORT:HOST:REMOTE_PORT or a SocketCAN interface (vcan0)")
      ->capture_default_str();
  sub->add_option("--camera-segment", opt->camera_segment, "The camera ring instead of camera.segment");
  sub->add_option("--clock-segment", opt->clock_segment, "The lockstep clock segment instead of time.clock_segment");
  AddCollisionMarginOption(sub, &opt->collision_margin_mm);
  sub->add_flag("--wall-clock", opt->wall_clock, "Pace to real time instead of lockstep");
  sub->add_flag("--keep-running", opt->keep_running,
                "Lockstep: serve the next controller session after one ends (until a signal)");
  sub->add_option("--max-s", opt->max_s, "Wall clock: stop after this many simulated seconds (0: at a signal)")
      ->capture_default_str();
  sub->add_option("--exit-after-silence-s", opt->exit_after_silence_s,
                  "Lockstep: end once the controller has been silent this long (simulated s) and report the drives")
      ->check(CLI::Range(0.0, 3600.0));
  sub->add_option("--fault", opt->faults,
                  "A fault to inject, KIND@START_S[+DURATION_S][:PARAM] on the controller's clock "
                  "(can_loss, can_delay, can_reorder, can_corrupt, drive_emcy, heartbeat_loss, "
                  "encoder_jump, gripper_stall, gripper_slip, camera_dropout, camera_frozen, camera_latency; "
                  "docs/hil.md); repeatable");
  sub->add_option("--json", opt->json, "Write a JSON summary here");
  sub->callback([opt]() {
    opt->config = ConfigFileOr(opt->config, "sim.yaml");
    RunSimHil(*opt);
  });
}

}  // namespace foresight::apps
