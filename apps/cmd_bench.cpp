// foresight bench <capability>: benchmarks that print a table and write a JSON report.
#include "cli_util.hpp"
#include "commands.hpp"

#include "foresight/bench/planner_bench.hpp"
#include "foresight/bench/sim_bench.hpp"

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
  CLI::App* sub = bench.add_subcommand("sim", "Reference world: Bullet time per push and its reproducibility "
                                              "(final-pose spread under 0.3 mm / 0.3 deg start perturbations)");
  sub->add_option("--suite", opt->bench.suite, "Suite (vft-simple, vft-hard, pmbs-random-hard) or a folder")
      ->capture_default_str();
  sub->add_option("--pushes-per-scene", opt->bench.pushes_per_scene, "Pushes aimed at the target per scene")
      ->check(CLI::Range(1, 64))
      ->capture_default_str();
  sub->add_option("--runs", opt->bench.ensemble_runs, "Perturbed runs per push")->check(CLI::Range(2, 100))->capture_default_str();
  sub->add_option("--json", opt->json, "Write the report here");
  sub->callback([opt]() {
    std::printf("bench sim: suite %s, %d pushes per scene, %d perturbed runs each\n", opt->bench.suite.c_str(),
                opt->bench.pushes_per_scene, opt->bench.ensemble_runs);
    PrintReport(bench::RunSimBench(opt->bench), opt->json);
  });
}

void RegisterBenchPlanner(CLI::App& bench) {
  struct Options {
    std::string params = (ConfigDir() / "push_params.yaml").string();
    std::string json;
  };
  auto opt = std::make_shared<Options>();
  CLI::App* sub = bench.add_subcommand("planner", "Planner throughput by threads, deadline overshoot, plan value against "
                                                  "budget (MCTS, greedy, the published 150-iteration configuration)");
  sub->add_option("--params", opt->params, "Push model parameters")->check(CLI::ExistingFile)->capture_default_str();
  sub->add_option("--json", opt->json, "Write the report here");
  sub->callback([opt]() {
    bench::PlannerBenchOptions o;
    o.params = models::LoadPushParams(opt->params);
    std::printf("bench planner: the 32 published start states\n");
    PrintReport(bench::RunPlannerBench(o), opt->json);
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
  RegisterBenchRt(*bench);
}

}  // namespace foresight::apps
