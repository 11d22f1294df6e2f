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
#include <cstdio>
#include <fstream>
#include <vector>

extern char** environ;

namespace foresight::apps {
namespace {

struct BenchHilOptions {
  std::string suite = "vft-hard";
  int trials = 10;
  std::string config = (ConfigDir() / "sim.yaml").string();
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
  const std::filesystem::path dir = std::filesystem::path(opt.out) / (scene.stem().string() + "-" + std::to_string(trial));
  MakeDirectory(dir);
  const int sim_port = opt.port_base + 2 * slot, ctl_port = sim_port + 1;
  const std::string clock = "/foresight-bench-hil-clock-" + std::to_string(::getpid());
  const std::string camera = "/foresight-bench-hil-camera-" + std::to_string(::getpid());
  const std::vector<std::string> planner = PlannerArgs(opt, trial);
  std::vector<std::string> run = {"run", "--lockstep", "--can", "udp:" + std::to_string(ctl_port) + ":127.0.0.1:" + std::to_string(sim_port),
                                  "--clock-segment", clock, "--camera-segment", camera, "--wait-s", "30",
                                  "--json", (dir / "hil.json").string()};
  run.insert(run.end(), planner.begin(), planner.end());
  const std::vector<std::string> sim = {"sim-hil", "--config", opt.config, "--scenario", scene.string(), "--trial", std::to_string(trial),
                                        "--can", "udp:" + std::to_string(sim_port) + ":127.0.0.1:" + std::to_string(ctl_port),
                                        "--clock-segment", clock, "--camera-segment", camera, "--json", (dir / "sim.json").string()};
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
  const nlohmann::json hil = ReadJson(dir / "hil.json", dir / "hil.log"), s = ReadJson(dir / "sim.json", dir / "sim.log");
  e.success = hil["success"];
  e.actions = hil["actions"];
  e.rtf = s["real_time_factor"];

  std::vector<std::string> twin = {"run", "--sim", "--sim-config", opt.config, "--scenario", scene.string(),
                                   "--json", (dir / "twin.json").string()};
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
  std::printf("bench hil: %s (%s suite), %zu scenes x %d trial(s), two processes over CAN over UDP in lockstep "
              "against the in-process twin, %s\n",
              opt.suite.c_str(), std::string(sim_hil::SuiteRoleName(sim_hil::RoleOf(opt.suite))).c_str(), scenes.size(),
              opt.trials, opt.iterations ? (std::to_string(*opt.iterations) + " iterations per decision").c_str()
                                         : "the planner of robot.yaml (or --budget-ms/--threads)");
  std::vector<Episode> episodes;
  int slot = 0;
  for (const std::filesystem::path& scene : scenes) {
    for (int trial = 0; trial < opt.trials; ++trial) {
      const Episode e = RunTrial(opt, scene, trial, slot++ % 500);
      std::printf("  %s trial %d: two processes %s in %d action(s) (%.1f s, rtf %.2f); in-process %s in %d%s\n", e.scene.c_str(),
                  e.trial, e.success ? "retrieved" : "FAILED", e.actions, e.wall_s, e.rtf,
                  e.success_in_process ? "retrieved" : "FAILED", e.actions_in_process, e.same_can ? ", CAN traffic identical" : "");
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
  const double d_mean = diff / n, d_se = n > 1 ? std::sqrt(std::max(0.0, (diff2 - n * d_mean * d_mean) / (n - 1)) / n) : 0.0;
  std::printf("\n  %-40s %-11s %-20s %s\n", "through", "completion", "actions (VFT)", "wall per episode");
  std::printf("  %-40s %5.0f%%      %.2f ± %.2f          %.1f s\n", "two processes (UDP, lockstep)", 100 * two.completion, two.actions,
              two.actions_se, two.wall_s);
  std::printf("  %-40s %5.0f%%      %.2f ± %.2f          %.1f s\n", "in-process controller (twin)", 100 * one.completion, one.actions,
              one.actions_se, one.wall_s);
  std::printf("  paired actions difference %+.3f ± %.3f over %zu trials; CAN traffic bit-identical in %d of %zu\n", d_mean, d_se,
              episodes.size(), same, episodes.size());
  std::printf("  simulator real-time factor (lockstep, simulated s per wall s of stepping): mean %.2f, min %.2f\n", rtf_sum / n, rtf_min);
  if (!opt.json.empty()) {
    nlohmann::json trials = nlohmann::json::array();
    for (const Episode& e : episodes) {
      trials.push_back({{"scene", e.scene}, {"trial", e.trial}, {"success", e.success}, {"actions", e.actions},
                        {"success_in_process", e.success_in_process}, {"actions_in_process", e.actions_in_process},
                        {"can_identical", e.same_can}, {"wall_s", e.wall_s}, {"real_time_factor", e.rtf}});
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

}  // namespace

void RegisterBenchHil(CLI::App& bench) {
  auto opt = std::make_shared<BenchHilOptions>();
  CLI::App* sub = bench.add_subcommand("hil", "A suite through foresight sim-hil and foresight run as two processes (CAN over UDP, "
                                              "lockstep) against the in-process twin on the same trials");
  sub->add_option("--suite", opt->suite, "Suite or folder of scene files")->capture_default_str();
  sub->add_option("--trials", opt->trials, "Trials per scene")->check(CLI::Range(1, 100))->capture_default_str();
  sub->add_option("--config", opt->config, "The simulator configuration")->check(CLI::ExistingFile)->capture_default_str();
  sub->add_option("--iterations", opt->iterations, "Per-decision iteration budget (bit-identical runs) instead of the clock")
      ->check(CLI::Range(1, 100000000));
  sub->add_option("--budget-ms", opt->budget_ms, "Per-decision budget (overrides robot.yaml)")->check(CLI::Range(1.0, 600000.0));
  sub->add_option("--threads", opt->threads, "Planner threads (overrides robot.yaml)")->check(CLI::Range(1, 64));
  sub->add_option("--port-base", opt->port_base, "First UDP port of the links")->check(CLI::Range(1024, 64000))->capture_default_str();
  sub->add_option("--out", opt->out, "A folder for each trial's logs and JSON")->capture_default_str();
  sub->add_option("--json", opt->json, "Write the report here");
  sub->callback([opt]() { RunBenchHil(*opt); });
}

}  // namespace foresight::apps
