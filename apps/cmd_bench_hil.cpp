// foresight bench hil: a suite through two processes (foresight sim-hil and foresight run
// --lockstep over CAN over UDP) and, on the same trials in the same run, through the in-process
// twin (foresight run --sim --sim-config): completion, actions (VFT's definition), the paired
// difference, wall time per episode and the simulator's real-time factor.
#include "cli_util.hpp"
#include "commands.hpp"

#include "foresight/sim_hil/suites.hpp"

#include <nlohmann/json.hpp>

#include <fcntl.h>
#include <spawn.h>
#include <sys/wait.h>
#include <unistd.h>

#include <chrono>
#include <cmath>
#include <csignal>
#include <cstdio>
#include <fstream>
#include <iterator>
#include <thread>
#include <vector>

extern char** environ;

namespace foresight::apps {
namespace {

struct BenchHilOptions {
  std::string suite = "vft-hard";
  int trials = 10;
  std::string config;  // empty: sim.yaml in the data folder
  std::optional<std::int64_t> iterations;
  std::optional<double> budget_ms;
  std::optional<int> threads;
  int port_base = 23000;
  std::string out = "out/bench-hil";
  std::string json;
};

// One child: this program with `args`, stdout and stderr into `log`.
pid_t Spawn(const std::vector<std::string>& args, const std::filesystem::path& log) {
  posix_spawn_file_actions_t files;
  posix_spawn_file_actions_init(&files);
  posix_spawn_file_actions_addopen(&files, 1, log.c_str(), O_WRONLY | O_CREAT | O_TRUNC, 0644);
  posix_spawn_file_actions_adddup2(&files, 1, 2);
  std::vector<char*> argv;
  std::string self = "/proc/self/exe";
  argv.push_back(self.data());
  std::vector<std::string> copy = args;
  for (std::string& a : copy) argv.push_back(a.data());
  argv.push_back(nullptr);
  pid_t pid = -1;
  const int error = posix_spawn(&pid, "/proc/self/exe", &files, nullptr, argv.data(), environ);
  posix_spawn_file_actions_destroy(&files);
  if (error != 0) throw CommandError("bench hil: cannot start a child process: " + std::string(std::strerror(error)));
  return pid;
}

int Wait(pid_t pid) {
  int status = 0;
  while (::waitpid(pid, &status, 0) < 0 && errno == EINTR) {
  }
  return WIFEXITED(status) ? WEXITSTATUS(status) : 128 + WTERMSIG(status);
}

nlohmann::json ReadJson(const std::filesystem::path& path, const std::filesystem::path& log) {
  std::ifstream in(path);
  if (!in) throw CommandError("bench hil: no " + path.string() + " (see " + log.string() + ")");
  return nlohmann::json::parse(in);
}

std::vector<std::string> PlannerArgs(const BenchHilOptions& opt, int trial) {
  std::vector<std::string> a = {"--trial", std::to_string(trial)};
  if (opt.iterations) a.insert(a.end(), {"--iterations", std::to_string(*opt.iterations)});
  if (opt.budget_ms) a.insert(a.end(), {"--budget-ms", std::to_string(*opt.budget_ms)});
  if (opt.threads) a.insert(a.end(), {"--threads", std::to_string(*opt.threads)});
  return a;
}

struct Episode {
  std::string scene;
  int trial = 0;
  bool success = false, success_in_process = false, same_can = false;
  int actions = 0, actions_in_process = 0;
  double wall_s = 0.0, wall_s_in_process = 0.0, rtf = 0.0;
};

double Seconds(std::chrono::steady_clock::time_point a) {
  return std::chrono::duration<double>(std::chrono::steady_clock::now() - a).count();
}

// One trial: the two processes (controller first: it waits for the simulator), then the twin.
Episode RunTrial(const BenchHilOptions& opt, const std::filesystem::path& scene, int trial, int slot) {
  const std::filesystem::path dir =
      std::filesystem::path(opt.out) / (scene.stem().string() + "-" + std::to_string(trial));
  MakeDirectory(dir);
  const int sim_port = opt.port_base + 2 * slot, ctl_port = sim_port + 1;
  const std::string clock = "/foresight-bench-hil-clock-" + std::to_string(::getpid());
  const std::string camera = "/foresight-bench-hil-camera-" + std::to_string(::getpid());
  const std::vector<std::string> planner = PlannerArgs(opt, trial);
  std::vector<std::string> run = {"run",
                                  "--lockstep",
                                  "--can",
                                  "udp:" + std::to_string(ctl_port) + ":127.0.0.1:" + std::to_string(sim_port),
                                  "--clock-segment",
                                  clock,
                                  "--camera-segment",
                                  camera,
                                  "--wait-s",
                                  "30",
                                  "--json",
                                  (dir / "hil.json").string()};
  run.insert(run.end(), planner.begin(), planner.end());
  const std::vector<std::string> sim = {"sim-hil",
                                        "--config",
                                        opt.config,
                                        "--scenario",
                                        scene.string(),
                                        "--trial",
                                        std::to_string(trial),
                                        "--can",
                                        "udp:" + std::to_string(sim_port) + ":127.0.0.1:" + std::to_string(ctl_port),
                                        "--clock-segment",
                                        clock,
                                        "--camera-segment",
                                        camera,
                                        "--json",
                                        (dir / "sim.json").string()};
  Episode e;
  e.scene = scene.stem().string();
  e.trial = trial;
  const auto t0 = std::chrono::steady_clock::now();
  const pid_t controller = Spawn(run, dir / "hil.log");
  const pid_t simulator = Spawn(sim, dir / "sim.log");
  Wait(controller);  // exit status 1 is a failed retrieval, read from the JSON
  const int sim_status = Wait(simulator);
  e.wall_s = Seconds(t0);
  if (sim_status != 0) throw CommandError("bench hil: sim-hil failed (see " + (dir / "sim.log").string() + ")");
  const nlohmann::json hil = ReadJson(dir / "hil.json", dir / "hil.log"),
                       s = ReadJson(dir / "sim.json", dir / "sim.log");
  e.success = hil["success"];
  e.actions = hil["actions"];
  e.rtf = s["real_time_factor"];

  std::vector<std::string> twin = {"run",        "--sim",        "--sim-config", opt.config,
                                   "--scenario", scene.string(), "--json",       (dir / "twin.json").string()};
  twin.insert(twin.end(), planner.begin(), planner.end());
  const auto t1 = std::chrono::steady_clock::now();
  Wait(Spawn(twin, dir / "twin.log"));
  e.wall_s_in_process = Seconds(t1);
  const nlohmann::json in = ReadJson(dir / "twin.json", dir / "twin.log");
  e.success_in_process = in["success"];
  e.actions_in_process = in["actions"];
  e.same_can = in.value("can_hash", std::string()) == s["can_hash"].get<std::string>();
  return e;
}

struct Figures {
  double completion = 0.0, actions = 0.0, actions_se = 0.0, wall_s = 0.0;
};

// Completion and VFT's actions figure (all episodes' actions over the successful ones), with the
// standard error of the per-episode actions.
Figures Summarise(const std::vector<Episode>& episodes, bool in_process) {
  Figures f;
  double total = 0.0, sum = 0.0, sum2 = 0.0;
  int successes = 0;
  for (const Episode& e : episodes) {
    const int a = in_process ? e.actions_in_process : e.actions;
    successes += (in_process ? e.success_in_process : e.success) ? 1 : 0;
    total += a;
    sum += a;
    sum2 += static_cast<double>(a) * a;
    f.wall_s += in_process ? e.wall_s_in_process : e.wall_s;
  }
  const double n = static_cast<double>(episodes.size());
  f.completion = successes / n;
  f.actions = successes > 0 ? total / successes : 0.0;
  const double mean = sum / n, var = n > 1 ? (sum2 - n * mean * mean) / (n - 1) : 0.0;
  f.actions_se = std::sqrt(std::max(var, 0.0) / n);
  f.wall_s /= n;
  return f;
}

void RunBenchHil(const BenchHilOptions& opt) {
  std::vector<std::filesystem::path> scenes;
  try {
    scenes = sim_hil::SuiteFiles(opt.suite);
  } catch (const std::exception& e) {
    throw CommandError(std::string("bench hil: ") + e.what());
  }
  std::printf(
      "bench hil: %s (%s suite), %zu scenes x %d trial(s), two processes over CAN over UDP in lockstep "
      "against the in-process twin, %s\n",
      opt.suite.c_str(), std::string(sim_hil::SuiteRoleName(sim_hil::RoleOf(opt.suite))).c_str(), scenes.size(),
      opt.trials,
      opt.iterations ? (std::to_string(*opt.iterations) + " iterations per decision").c_str()
                     : "the planner of robot.yaml (or --budget-ms/--threads)");
  std::vector<Episode> episodes;
  int slot = 0;
  for (const std::filesystem::path& scene : scenes) {
    for (int trial = 0; trial < opt.trials; ++trial) {
      const Episode e = RunTrial(opt, scene, trial, slot++ % 500);
      std::printf("  %s trial %d: two processes %s in %d action(s) (%.1f s, rtf %.2f); in-process %s in %d%s\n",
                  e.scene.c_str(), e.trial, e.success ? "retrieved" : "FAILED", e.actions, e.wall_s, e.rtf,
                  e.success_in_process ? "retrieved" : "FAILED", e.actions_in_process,
                  e.same_can ? ", CAN traffic identical" : "");
      std::fflush(stdout);
      episodes.push_back(e);
    }
  }
  const Figures two = Summarise(episodes, false), one = Summarise(episodes, true);
  double diff = 0.0, diff2 = 0.0, rtf_sum = 0.0, rtf_min = 1e9;
  int same = 0;
  for (const Episode& e : episodes) {
    const double d = e.actions - e.actions_in_process;
    diff += d;
    diff2 += d * d;
    rtf_sum += e.rtf;
    rtf_min = std::min(rtf_min, e.rtf);
    same += e.same_can ? 1 : 0;
  }
  const double n = static_cast<double>(episodes.size());
  const double d_mean = diff / n,
               d_se = n > 1 ? std::sqrt(std::max(0.0, (diff2 - n * d_mean * d_mean) / (n - 1)) / n) : 0.0;
  std::printf("\n  %-40s %-11s %-20s %s\n", "through", "completion", "actions (VFT)", "wall per episode");
  std::printf("  %-40s %5.0f%%      %.2f ± %.2f          %.1f s\n", "two processes (UDP, lockstep)",
              100 * two.completion, two.actions, two.actions_se, two.wall_s);
  std::printf("  %-40s %5.0f%%      %.2f ± %.2f          %.1f s\n", "in-process controller (twin)",
              100 * one.completion, one.actions, one.actions_se, one.wall_s);
  std::printf("  paired actions difference %+.3f ± %.3f over %zu trials; CAN traffic bit-identical in %d of %zu\n",
              d_mean, d_se, episodes.size(), same, episodes.size());
  std::printf("  simulator real-time factor (lockstep, simulated s per wall s of stepping): mean %.2f, min %.2f\n",
              rtf_sum / n, rtf_min);
  if (!opt.json.empty()) {
    nlohmann::json trials = nlohmann::json::array();
    for (const Episode& e : episodes) {
      trials.push_back({{"scene", e.scene},
                        {"trial", e.trial},
                        {"success", e.success},
                        {"actions", e.actions},
                        {"success_in_process", e.success_in_process},
                        {"actions_in_process", e.actions_in_process},
                        {"can_identical", e.same_can},
                        {"wall_s", e.wall_s},
                        {"real_time_factor", e.rtf}});
    }
    WriteJson(opt.json, {{"suite", opt.suite},
                         {"trials_per_scene", opt.trials},
                         {"completion", two.completion},
                         {"actions_mean", two.actions},
                         {"actions_se", two.actions_se},
                         {"completion_in_process", one.completion},
                         {"actions_mean_in_process", one.actions},
                         {"actions_difference", d_mean},
                         {"actions_difference_se", d_se},
                         {"can_identical", same},
                         {"wall_s_per_episode", two.wall_s},
                         {"wall_s_per_episode_in_process", one.wall_s},
                         {"real_time_factor", rtf_sum / n},
                         {"real_time_factor_min", rtf_min},
                         {"episodes", trials}});
  }
}

// ---- foresight bench faults: the fault matrix on one hard scene -------------------------------

struct FaultBenchOptions {
  std::string scene;   // empty: vft/hard/test10.txt of the shipped scenes
  std::string config;  // empty: sim.yaml in the data folder
  std::int64_t iterations = 150;
  int port_base = 25000;
  std::string out = "out/bench-faults";
  std::string json;
};

// One row of the matrix: what is injected where, and the reaction written down beforehand.
struct FaultRow {
  std::string fault, expected;
  std::vector<std::string> sim_faults, controller_faults, run_args;
  bool kill = false;  // the controller killed with SIGKILL mid-push
};

struct Moments {
  double push_s = 0, look_s = 0, grasp_s = 0, lift_s = 0;
};

std::string At(double s) {
  char b[32];
  std::snprintf(b, sizeof b, "%.3f", s);
  return b;
}

// The rows, with each fault's moment from the fault-free run: mid-way through the first push,
// just before the second look, just before and during the grasp.
std::vector<FaultRow> FaultMatrix(const Moments& m) {
  const std::string push = At(m.push_s), look = At(m.look_s), grasp = At(m.grasp_s), lift = At(m.lift_s);
  const std::string tolerated = "tolerated", hold = "hold and recover", stop = "stop";
  return {
      {"can_loss 1% (from the first push on)", tolerated, {"can_loss@" + push + ":0.01"}, {}, {}},
      {"can_delay 6 ms for 1 s", tolerated, {"can_delay@" + push + "+1:6ms"}, {}, {}},
      {"can_reorder 5% for 1 s", tolerated, {"can_reorder@" + push + "+1:0.05"}, {}, {}},
      {"can_corrupt 1% for 1 s", tolerated, {"can_corrupt@" + push + "+1:0.01"}, {}, {}},
      {"drive EMCY (elbow)", hold, {"drive_emcy@" + push + ":2"}, {}, {}},
      {"drive heartbeat lost 1 s (elbow)", hold, {"heartbeat_loss@" + push + "+1:2"}, {}, {}},
      {"encoder jump 0.2 rad (shoulder lift)", stop, {"encoder_jump@" + push + ":1"}, {}, {}},
      {"gripper stall 3 s (before the grasp)", hold, {"gripper_stall@" + grasp + "+3"}, {}, {}},
      {"gripper slip (during the lift)", hold, {"gripper_slip@" + lift + "+2"}, {}, {}},
      {"camera dropout 3 s", hold, {"camera_dropout@" + look + "+3"}, {}, {}},
      {"camera frozen 3 s", hold, {"camera_frozen@" + look + "+3"}, {}, {}},
      {"camera latency spike +200 ms for 3 s", tolerated, {"camera_latency@" + look + "+3:200"}, {}, {}},
      {"bus-off 0.5 s (controller side)", hold, {}, {"bus_off@" + push + "+0.5"}, {}},
      {"TX queue full 0.2 s (controller side)", hold, {}, {"tx_full@" + push + "+0.2"}, {}},
      {"controller killed (kill -9) mid-push", stop, {}, {}, {}, true},
      {"planner starvation (1 ms budget)", tolerated, {}, {}, {"--budget-ms", "1"}},
  };
}

bool Contains(const nlohmann::json& list, const char* text) {
  for (const auto& s : list) {
    if (s.get<std::string>().find(text) != std::string::npos) return true;
  }
  return false;
}

// What the controller did, read from its summary (the episode's outcome is a column of its own):
// a safe stop waiting for an operator, a hold it came back from (a device recovery, a camera
// watchdog, a grasp found empty and tried again), or it carried on.
std::string Reaction(const nlohmann::json& r) {
  const std::string reason = r["reason"];
  if (!r["success"].get<bool>() && reason.rfind("fault:", 0) == 0) return "stop";
  const bool held = r["recoveries"].get<int>() > 0 || r["camera"]["stale_answers"].get<std::uint64_t>() > 0 ||
                    r["grasp_attempts"].get<int>() > r["grasp_successes"].get<int>();
  return held ? "hold and recover" : "tolerated";
}

// How the controller noticed, from its counters against the fault-free run's.
std::string DetectedBy(const nlohmann::json& r, const nlohmann::json& base) {
  std::vector<std::string> by;
  const nlohmann::json& b = r["bus"];
  const nlohmann::json& b0 = base["bus"];
  for (const auto& f : r["faults"]) by.push_back(f.get<std::string>());
  if (r["reason"].get<std::string>().rfind("fault:", 0) == 0) by.push_back(r["reason"]);
  if (b["tpdo_missed"].get<std::uint64_t>() > b0["tpdo_missed"].get<std::uint64_t>()) {
    by.push_back("TPDOs missed: " +
                 std::to_string(b["tpdo_missed"].get<std::uint64_t>() - b0["tpdo_missed"].get<std::uint64_t>()));
  }
  if (b["sdo_retries"].get<std::uint64_t>() > 0)
    by.push_back("SDO retries: " + std::to_string(b["sdo_retries"].get<std::uint64_t>()));
  if (b["encoder_samples_set_aside"].get<std::uint64_t>() > 0) {
    by.push_back("position samples set aside: " + std::to_string(b["encoder_samples_set_aside"].get<std::uint64_t>()));
  }
  if (b["bad_length"].get<std::uint64_t>() > 0)
    by.push_back("frames of a wrong length: " + std::to_string(b["bad_length"].get<std::uint64_t>()));
  if (b["send_failures"].get<std::uint64_t>() > 0)
    by.push_back("sends refused: " + std::to_string(b["send_failures"].get<std::uint64_t>()));
  if (r["camera"]["stale_answers"].get<std::uint64_t>() > 0) by.push_back("camera watchdog: no fresh frame");
  if (r["camera"]["old_frames"].get<std::uint64_t>() > 0) {
    by.push_back("frames older than 150 ms: " + std::to_string(r["camera"]["old_frames"].get<std::uint64_t>()));
  }
  if (r["grasp_attempts"].get<int>() > r["grasp_successes"].get<int>())
    by.push_back("held check: the target not between the fingers");
  if (r["starved_plans"].get<int>() > 0)
    by.push_back("starved plans: " + std::to_string(r["starved_plans"].get<int>()));
  if (r["discarded_plans"].get<int>() > 0)
    by.push_back("late plans: " + std::to_string(r["discarded_plans"].get<int>()));
  std::string text;
  for (const std::string& s : by) text += (text.empty() ? "" : "; ") + s;
  return text;
}

struct FaultRun {
  nlohmann::json run, sim;
};

FaultRun RunFaultTrial(const FaultBenchOptions& opt, const FaultRow& row, int slot, const std::string& name) {
  const std::filesystem::path dir = std::filesystem::path(opt.out) / name;
  MakeDirectory(dir);
  const int sim_port = opt.port_base + 2 * slot, ctl_port = sim_port + 1;
  const std::string tag = std::to_string(::getpid()) + "-" + std::to_string(slot);
  const std::string clock = "/foresight-bench-faults-clock-" + tag, camera = "/foresight-bench-faults-camera-" + tag;
  std::vector<std::string> run = {"run",
                                  "--lockstep",
                                  "--can",
                                  "udp:" + std::to_string(ctl_port) + ":127.0.0.1:" + std::to_string(sim_port),
                                  "--clock-segment",
                                  clock,
                                  "--camera-segment",
                                  camera,
                                  "--wait-s",
                                  "30",
                                  "--threads",
                                  "1",
                                  "--json",
                                  (dir / "run.json").string(),
                                  "--record",
                                  (dir / "run.mcap").string()};
  if (row.run_args.empty()) run.insert(run.end(), {"--iterations", std::to_string(opt.iterations)});
  run.insert(run.end(), row.run_args.begin(), row.run_args.end());
  for (const std::string& f : row.controller_faults) run.insert(run.end(), {"--fault", f});
  std::vector<std::string> sim = {"sim-hil",
                                  "--config",
                                  opt.config,
                                  "--scenario",
                                  opt.scene,
                                  "--can",
                                  "udp:" + std::to_string(sim_port) + ":127.0.0.1:" + std::to_string(ctl_port),
                                  "--clock-segment",
                                  clock,
                                  "--camera-segment",
                                  camera,
                                  "--json",
                                  (dir / "sim.json").string()};
  for (const std::string& f : row.sim_faults) sim.insert(sim.end(), {"--fault", f});
  if (row.kill) sim.insert(sim.end(), {"--exit-after-silence-s", "1.5"});
  const pid_t controller = Spawn(run, dir / "run.log");
  const pid_t simulator = Spawn(sim, dir / "sim.log");
  if (row.kill) {
    // SIGKILL once the first push is decided and its motion has begun.
    for (int i = 0; i < 600; ++i) {
      std::ifstream log(dir / "run.log");
      const std::string text((std::istreambuf_iterator<char>(log)), std::istreambuf_iterator<char>());
      if (text.find("\naction 1: push") != std::string::npos) break;
      std::this_thread::sleep_for(std::chrono::milliseconds(100));
    }
    std::this_thread::sleep_for(std::chrono::milliseconds(300));
    ::kill(controller, SIGKILL);
  }
  Wait(controller);
  if (Wait(simulator) != 0) throw CommandError("bench faults: sim-hil failed (see " + (dir / "sim.log").string() + ")");
  FaultRun r;
  if (!row.kill) r.run = ReadJson(dir / "run.json", dir / "run.log");
  r.sim = ReadJson(dir / "sim.json", dir / "sim.log");
  return r;
}

nlohmann::json JudgeKill(const FaultRow& row, const nlohmann::json& sim) {
  bool stopped = true;
  const nlohmann::json& states = sim["drive_states"];
  for (std::size_t j = 0; j < 6 && j < states.size(); ++j) {
    const std::string d = states[j];
    stopped = stopped && d != "operation enabled";
  }
  char outcome[160];
  std::snprintf(outcome, sizeof outcome, "controller gone; arm %s, tool moved %.1f mm in %.1f s after",
                stopped ? "quick-stopped" : "STILL ENABLED", sim["tool_moved_while_silent_mm"].get<double>(),
                sim["silent_s"].get<double>());
  return {{"fault", row.fault},
          {"expected_reaction", row.expected},
          {"reaction", stopped ? "stop" : "none"},
          {"detected", stopped},
          {"detected_by", stopped ? "the drives' heartbeat consumers (CiA 402 quick stop)" : ""},
          {"cycles_to_safe_hold", nullptr},
          {"setpoint_jump", false},
          {"target_dropped", sim["target_dropped"]},
          {"recovered", nullptr},
          {"outcome", outcome}};
}

void RunBenchFaults(const FaultBenchOptions& opt) {
  std::printf("bench faults: %s, %lld iterations per decision, 1 thread; two processes over CAN over UDP in lockstep\n",
              opt.scene.c_str(), static_cast<long long>(opt.iterations));
  // The fault-free run: its timeline places the faults, its counters are the baseline.
  const FaultRun base = RunFaultTrial(opt, FaultRow{"none", "tolerated", {}, {}, {}}, 0, "baseline");
  const nlohmann::json& log = base.run["log"];
  if (!base.run["success"].get<bool>() || log.size() < 2)
    throw CommandError("bench faults: the fault-free run did not retrieve the target");
  Moments m;
  m.push_s = 1e-9 * (log[0]["observed_ns"].get<double>() + log[0]["done_ns"].get<double>()) / 2;
  m.look_s = 1e-9 * log[1]["observed_ns"].get<double>() - 0.5;
  const nlohmann::json& last = log[log.size() - 1];
  m.grasp_s = 1e-9 * last["observed_ns"].get<double>() - 0.2;
  m.lift_s = 1e-9 * (last["observed_ns"].get<double>() +
                     0.7 * (last["done_ns"].get<double>() - last["observed_ns"].get<double>()));
  std::printf(
      "fault-free: retrieved in %d action(s); faults at %.2f s (mid-push), %.2f s (before a look), %.2f / %.2f s "
      "(grasp, lift)\n\n",
      base.run["actions"].get<int>(), m.push_s, m.look_s, m.grasp_s, m.lift_s);
  std::printf(
      "| fault | expected | reaction | detected (by what) | set-point jump | target dropped | recovered | outcome |\n");
  std::printf("|---|---|---|---|---|---|---|---|\n");
  nlohmann::json rows = nlohmann::json::array();
  int slot = 1, met = 0;
  for (const FaultRow& row : FaultMatrix(m)) {
    const FaultRun r = RunFaultTrial(opt, row, slot, "fault-" + std::to_string(slot));
    ++slot;
    nlohmann::json j;
    if (row.kill) {
      j = JudgeKill(row, r.sim);
    } else {
      const std::string reaction = Reaction(r.run);
      const std::string by = DetectedBy(r.run, base.run);
      const bool jump = Contains(r.run["faults"], "set point jump") ||
                        r.run["reason"].get<std::string>().find("set point jump") != std::string::npos;
      nlohmann::json recovered = nullptr;
      if (row.expected != "stop") recovered = r.run["success"].get<bool>();
      j = {{"fault", row.fault},
           {"expected_reaction", row.expected},
           {"reaction", reaction},
           {"detected", !by.empty()},
           {"detected_by", by},
           {"cycles_to_safe_hold", nullptr},
           {"setpoint_jump", jump},
           {"target_dropped", r.sim["target_dropped"]},
           {"recovered", recovered},
           {"outcome", r.run["success"].get<bool>()
                           ? "retrieved in " + std::to_string(r.run["actions"].get<int>()) + " action(s)"
                           : r.run["reason"].get<std::string>()}};
    }
    const bool as_expected =
        j["detected"].get<bool>() && j["reaction"] == j["expected_reaction"] && !j["setpoint_jump"].get<bool>();
    met += as_expected ? 1 : 0;
    auto yes = [](const nlohmann::json& v) {
      return v.is_null() ? std::string("-") : v.get<bool>() ? std::string("yes") : std::string("no");
    };
    std::printf("| %s | %s | %s | %s | %s | %s | %s | %s |\n", j["fault"].get<std::string>().c_str(),
                row.expected.c_str(), j["reaction"].get<std::string>().c_str(),
                (j["detected"].get<bool>() ? "yes: " + j["detected_by"].get<std::string>() : std::string("no")).c_str(),
                yes(j["setpoint_jump"]).c_str(), yes(j["target_dropped"]).c_str(), yes(j["recovered"]).c_str(),
                j["outcome"].get<std::string>().c_str());
    std::fflush(stdout);
    rows.push_back(j);
  }
  std::printf("\n%d of %zu faults met with their expected reaction (detected, no set-point jump)\n", met, rows.size());
  if (!opt.json.empty()) WriteJson(opt.json, {{"scene", opt.scene}, {"faults", rows}});
}

}  // namespace

void RegisterBenchFaults(CLI::App& bench) {
  auto opt = std::make_shared<FaultBenchOptions>();
  CLI::App* sub = bench.add_subcommand("faults",
                                       "The fault matrix: each fault injected into a two-process HIL run of one hard "
                                       "scene, met against the reaction written down for it");
  sub->add_option("--scenario", opt->scene, "The scene")
      ->check(CLI::ExistingFile)
      ->default_str(DataDefault("scenarios/vft/hard/test10.txt"));
  sub->add_option("--config", opt->config, "The simulator configuration")
      ->check(CLI::ExistingFile)
      ->default_str(DataDefault("sim.yaml"));
  sub->add_option("--iterations", opt->iterations, "Per-decision iteration budget")
      ->check(CLI::Range(1, 100000000))
      ->capture_default_str();
  sub->add_option("--port-base", opt->port_base, "First UDP port of the links")
      ->check(CLI::Range(1024, 64000))
      ->capture_default_str();
  sub->add_option("--out", opt->out, "A folder for each run's logs, JSON and MCAP recording")->capture_default_str();
  sub->add_option("--json", opt->json, "Write the matrix here");
  sub->callback([opt]() {
    opt->config = ConfigFileOr(opt->config, "sim.yaml");
    if (opt->scene.empty()) opt->scene = DefaultScene().string();
    RunBenchFaults(*opt);
  });
}

void RegisterBenchHil(CLI::App& bench) {
  auto opt = std::make_shared<BenchHilOptions>();
  CLI::App* sub =
      bench.add_subcommand("hil",
                           "A suite through foresight sim-hil and foresight run as two processes (CAN over UDP, "
                           "lockstep) against the in-process twin on the same trials");
  sub->add_option("--suite", opt->suite, "Suite or folder of scene files")->capture_default_str();
  sub->add_option("--trials", opt->trials, "Trials per scene")->check(CLI::Range(1, 100))->capture_default_str();
  sub->add_option("--config", opt->config, "The simulator configuration")
      ->check(CLI::ExistingFile)
      ->default_str(DataDefault("sim.yaml"));
  sub->add_option("--iterations", opt->iterations,
                  "Per-decision iteration budget (bit-identical runs) instead of the clock")
      ->check(CLI::Range(1, 100000000));
  sub->add_option("--budget-ms", opt->budget_ms, "Per-decision budget (overrides robot.yaml)")
      ->check(CLI::Range(1.0, 600000.0));
  sub->add_option("--threads", opt->threads, "Planner threads (overrides robot.yaml)")->check(CLI::Range(1, 64));
  sub->add_option("--port-base", opt->port_base, "First UDP port of the links")
      ->check(CLI::Range(1024, 64000))
      ->capture_default_str();
  sub->add_option("--out", opt->out, "A folder for each trial's logs and JSON")->capture_default_str();
  sub->add_option("--json", opt->json, "Write the report here");
  sub->callback([opt]() {
    opt->config = ConfigFileOr(opt->config, "sim.yaml");
    RunBenchHil(*opt);
  });
}

}  // namespace foresight::apps
