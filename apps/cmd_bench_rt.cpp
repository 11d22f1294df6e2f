// foresight bench rt: the control cycle's wake-up latency against cyclictest's, in alternating
// blocks under the same load (stress-ng and the planner).
#include "cli_util.hpp"
#include "commands.hpp"

#include "foresight/bench/rt_bench.hpp"
#include "foresight/rt/robot_config.hpp"
#include "foresight/sim_hil/suites.hpp"

#include <cstdio>
#include <memory>
#include <optional>

namespace foresight::apps {
namespace {

struct RtOptions {
  std::string config;  // empty: robot.yaml in the data folder
  int seconds = 300;
  int block_seconds = 3;
  std::optional<int> cpu;
  std::optional<int> priority;
  std::string scene;
  std::string json;
};

// The controller's settings from robot.yaml: devices, cycle thread, planner.
bench::RtBenchOptions FromConfig(const RtOptions& opt) {
  rt::RobotConfig config = [&] {
    try {
      return rt::LoadRobotConfig(ConfigFileOr(opt.config, "robot.yaml"));
    } catch (const rt::RobotConfigError& e) {
      throw CommandError(e.what());
    }
  }();
  bench::RtBenchOptions o;
  o.devices = config.controller.devices;
  o.home_B_m = config.controller.mission.home_B_m;
  o.fifo_priority = opt.priority.value_or(config.controller.realtime.fifo_priority);
  o.cpu = opt.cpu.value_or(config.controller.realtime.cpu);
  o.lock_memory = config.controller.realtime.lock_memory;
  o.seconds = opt.seconds;
  o.block_seconds = opt.block_seconds;
  o.scene = opt.scene.empty() ? DefaultScene() : std::filesystem::path(opt.scene);
  o.budget_ms = config.budget_ms;
  o.planner_threads = config.threads;
  o.grasp_threshold = config.grasp_threshold;
  o.params = models::LoadPushParams(config.push_params_path);
  return o;
}

void PrintTable(const nlohmann::json& r) {
  std::printf("  %-40s %8s %8s %8s %9s\n", "", "p50 us", "p99 us", "p99.9 us", "samples");
  std::printf("  %-40s %8d %8d %8d %9d\n", "control cycle wake-up (woke - scheduled)", r["wakeup_us_p50"].get<int>(),
              r["wakeup_us_p99"].get<int>(), r["wakeup_us_p999"].get<int>(), r["samples"].get<int>());
  std::printf("  %-40s %8d %8d %8d %9d\n", "cyclictest", r["cyclictest_us_p50"].get<int>(),
              r["cyclictest_us_p99"].get<int>(), r["cyclictest_us_p999"].get<int>(),
              r["cyclictest_samples"].get<int>());
  std::printf("  ratio ours / cyclictest at p99.9: %.3f, 95%% interval [%.3f, %.3f] (paired block bootstrap)\n",
              r["ratio_p999"].get<double>(), r["ratio_p999_ci95"][0].get<double>(),
              r["ratio_p999_ci95"][1].get<double>());
  std::printf("  ratio at p99: %.3f [%.3f, %.3f]\n", r["ratio_p99"].get<double>(), r["ratio_p99_ci95"][0].get<double>(),
              r["ratio_p99_ci95"][1].get<double>());
  std::printf("  cycle compute (Read..Write) p50 / p99: %.0f / %.0f us; %lld overrun(s) in %lld cycles\n",
              r["cycle_compute_us_p50"].get<double>(), r["cycle_compute_us_p99"].get<double>(),
              r["overruns"].get<long long>(), r["cycles"].get<long long>());
  std::printf("  cycle compute p99 with the trace written (profiling on) / without: %.0f / %.0f us\n",
              r["cycle_compute_us_p99_profiling_on"].get<double>(),
              r["cycle_compute_us_p99_profiling_off"].get<double>());
  std::printf("  planner decision p99: %.1f ms (%lld decisions, %.0f ms budget)\n",
              r["decision_ms_p99"].is_null() ? 0.0 : r["decision_ms_p99"].get<double>(),
              r["decisions"].get<long long>(), r["decision_budget_ms"].get<double>());
  std::printf("  perception p99, end-to-end p99: not measured here (null; measured by foresight run --profile)\n");
}

}  // namespace

void RegisterBenchRt(CLI::App& bench) {
  auto opt = std::make_shared<RtOptions>();
  CLI::App* sub =
      bench.add_subcommand("rt",
                           "Control cycle: wake-up latency against cyclictest (same period, priority and CPU), "
                           "in alternating blocks under stress-ng and the planner");
  sub->add_option("--config", opt->config, "The robot configuration (devices, cycle thread, planner)")
      ->check(CLI::ExistingFile)
      ->default_str(DataDefault("robot.yaml"));
  sub->add_option("--seconds", opt->seconds, "Measured seconds, both kinds of block together")
      ->check(CLI::Range(2, 86400))
      ->capture_default_str();
  sub->add_option("--block-seconds", opt->block_seconds, "One block of either kind")
      ->check(CLI::Range(1, 600))
      ->capture_default_str();
  sub->add_option("--cpu", opt->cpu, "CPU both run on (default: the configuration's cycle.cpu; -1: the last CPU)")
      ->check(CLI::Range(-1, 1023));
  sub->add_option("--priority", opt->priority,
                  "SCHED_FIFO priority of both (default: the configuration's; 0: both under the normal policy)")
      ->check(CLI::Range(0, 99));
  sub->add_option("--scene", opt->scene, "The planner's scene (default: vft-hard test10)")->check(CLI::ExistingFile);
  sub->add_option("--json", opt->json, "Write the report here");
  sub->callback([opt]() {
    const bench::RtBenchOptions o = FromConfig(*opt);
    std::printf("bench rt: %d s in blocks of %d s (ours and cyclictest alternating), under stress-ng and the planner\n",
                o.seconds, o.block_seconds);
    std::fflush(stdout);
    const nlohmann::json report = bench::RunRtBench(o);
    for (const auto& w : report["warnings"]) std::fprintf(stderr, "warning: %s\n", w.get<std::string>().c_str());
    std::printf("%s priority %d on CPU %d, period %d us, memory %s; %d blocks of each kind\n",
                report["policy"].get<std::string>().c_str(), report["priority"].get<int>(), report["cpu"].get<int>(),
                report["period_us"].get<int>(), report["memory_locked"].get<bool>() ? "locked" : "not locked",
                report["blocks"].get<int>());
    PrintTable(report);
    if (!opt->json.empty()) {
      WriteJson(opt->json, report);
      std::printf("wrote %s\n", opt->json.c_str());
    }
  });
}

}  // namespace foresight::apps
