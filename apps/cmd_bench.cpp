// foresight bench <capability>: benchmarks that print a table and write a JSON report.
#include "cli_util.hpp"
#include "commands.hpp"

#include "foresight/bench/planner_bench.hpp"
#include "foresight/bench/replay_bench.hpp"
#include "foresight/bench/sim_bench.hpp"

#include <unistd.h>
#include <cstdio>
#include <memory>

namespace foresight::apps {
namespace {

void RegisterBenchSim(CLI::App& bench) {
  struct Options {
    bench::SimBenchOptions bench;
    std::string json;
  };
  auto opt = std::make_shared<Options>();
  CLI::App* sub = bench.add_subcommand("sim",
                                       "Reference world: Bullet time per push and its reproducibility "
                                       "(final-pose spread under 0.3 mm / 0.3 deg start perturbations)");
  sub->add_option("--suite", opt->bench.suite, "Suite (vft-simple, vft-hard, pmbs-random-hard) or a folder")
      ->capture_default_str();
  sub->add_option("--pushes-per-scene", opt->bench.pushes_per_scene, "Pushes aimed at the target per scene")
      ->check(CLI::Range(1, 64))
      ->capture_default_str();
  sub->add_option("--runs", opt->bench.ensemble_runs, "Perturbed runs per push")
      ->check(CLI::Range(2, 100))
      ->capture_default_str();
  sub->add_option("--json", opt->json, "Write the report here");
  sub->callback([opt]() {
    std::printf("bench sim: suite %s, %d pushes per scene, %d perturbed runs each\n", opt->bench.suite.c_str(),
                opt->bench.pushes_per_scene, opt->bench.ensemble_runs);
    PrintReport(bench::RunSimBench(opt->bench), opt->json);
  });
}

void RegisterBenchPlanner(CLI::App& bench) {
  struct Options {
    std::string params;  // empty: push_params.yaml in the data folder
    std::string json;
  };
  auto opt = std::make_shared<Options>();
  CLI::App* sub = bench.add_subcommand("planner",
                                       "Planner throughput by threads, deadline overshoot, plan value against "
                                       "budget (MCTS, greedy, the published 150-iteration configuration)");
  sub->add_option("--params", opt->params, "Push model parameters")
      ->check(CLI::ExistingFile)
      ->default_str(DataDefault("push_params.yaml"));
  sub->add_option("--json", opt->json, "Write the report here");
  sub->callback([opt]() {
    bench::PlannerBenchOptions o;
    o.params = models::LoadPushParams(ConfigFileOr(opt->params, "push_params.yaml"));
    std::printf("bench planner: the 32 published start states\n");
    PrintReport(bench::RunPlannerBench(o), opt->json);
  });
}

void RegisterBenchReplay(CLI::App& bench) {
  struct Options {
    bench::ReplayBenchOptions bench;
    std::int64_t iterations = 200;
    bool ground_truth = false;
    std::string json;
  };
  auto opt = std::make_shared<Options>();
  opt->bench.episode.threads = 2;
  opt->bench.episode.collision_margin_m = 0.001;
  CLI::App* sub = bench.add_subcommand("replay",
                                       "Record every scene of a suite through the controller (lockstep, iteration "
                                       "budget) and replay each log: bit-identical frames and plans?");
  sub->add_option("--suite", opt->bench.suite, "Suite or folder")->capture_default_str();
  sub->add_option("--trial", opt->bench.trial, "Trial seed")->capture_default_str();
  sub->add_option("--iterations", opt->iterations, "Per-decision iteration budget")
      ->check(CLI::Range(1, 1000000))
      ->capture_default_str();
  sub->add_option("--threads", opt->bench.episode.threads, "Planner threads")
      ->check(CLI::Range(1, 64))
      ->capture_default_str();
  sub->add_flag("--ground-truth", opt->ground_truth, "The controller sees the ground truth instead of rendered frames");
  sub->add_option("--keep", opt->bench.scratch, "Keep the logs in this folder");
  sub->add_option("--json", opt->json, "Write the report here");
  sub->callback([opt]() {
    bench::ReplayBenchOptions o = opt->bench;
    o.episode.iteration_budget = opt->iterations;
    o.perception = !opt->ground_truth;
    o.keep = !o.scratch.empty();
    if (o.scratch.empty())
      o.scratch = std::filesystem::temp_directory_path() / ("foresight-bench-replay-" + std::to_string(::getpid()));
    std::printf("bench replay: %s, trial %d, %lld iterations per decision, %d thread(s), %s\n", o.suite.c_str(),
                o.trial, static_cast<long long>(opt->iterations), o.episode.threads,
                o.perception ? "perception on rendered frames" : "ground truth");
    const nlohmann::json report = bench::RunReplayBench(o);
    if (!o.keep) std::filesystem::remove_all(o.scratch);
    std::printf("replayed bit-identically: %d of %d\n", report["identical"].get<int>(), report["runs"].get<int>());
    if (!opt->json.empty()) WriteJson(opt->json, report);
  });
}

}  // namespace

void RegisterBench(CLI::App& app) {
  CLI::App* bench = app.add_subcommand("bench", "Benchmarks (print figures, write JSON)");
  bench->require_subcommand(1);
  RegisterBenchSim(*bench);
  RegisterBenchPlanner(*bench);
  RegisterBenchCan(*bench);
  RegisterBenchModel(*bench);
  RegisterBenchRetrieval(*bench);
  RegisterBenchPerception(*bench);
  RegisterBenchReplay(*bench);
  RegisterBenchRt(*bench);
  RegisterBenchHil(*bench);
  RegisterBenchFaults(*bench);
  RegisterBenchSoak(*bench);
}

}  // namespace foresight::apps
