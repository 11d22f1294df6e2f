// foresight bench model: the push model and grasp evaluator against the reference world.
#include "cli_util.hpp"
#include "commands.hpp"

#include "foresight/bench/model_bench.hpp"

#include <cstdio>
#include <memory>

namespace foresight::apps {

void RegisterBenchModel(CLI::App& bench) {
  struct Options {
    bench::ModelBenchOptions bench;
    std::string params;  // empty: push_params.yaml in the data folder
    std::string json;
    bool quick = false;
  };
  auto opt = std::make_shared<Options>();
  CLI::App* sub = bench.add_subcommand("model",
                                       "Push model and grasp evaluator against Bullet ensembles: accuracy, "
                                       "moved-set F1, candidate ranking, grasp precision/recall, speed");
  sub->add_option("--params", opt->params, "Push model parameter file")
      ->default_str(DataDefault("push_params.yaml"))
      ->check(CLI::ExistingFile);
  sub->add_option("--json", opt->json, "Write the report here");
  sub->add_option("--seed", opt->bench.seed, "Seed of the generated scenes and sampled pushes")->capture_default_str();
  sub->add_option("--threads", opt->bench.threads,
                  "Threads for the Bullet reference runs (the figures do not depend on it; timing runs on one)")
      ->capture_default_str()
      ->check(CLI::Range(1, 64));
  sub->add_flag("--quick", opt->quick, "A small run (a few minutes) for development; not the reported figures");
  sub->callback([opt]() {
    bench::ModelBenchOptions b = opt->bench;
    opt->params = ConfigFileOr(opt->params, "push_params.yaml");
    b.params = models::LoadPushParams(opt->params);
    b.params_source = opt->params;
    if (opt->quick) {
      b.published_pushes_per_scene = 4;
      b.generated_scenes = 10;
      b.generated_pushes_per_scene = 4;
      b.ensemble_runs = 4;
      b.ranking_states = 6;
      b.grasp_yaws_per_state = 4;
      b.timing_pushes_per_size = 40;
    }
    std::printf("bench model: params %s, %d ensemble runs per pair, %d threads\n", opt->params.c_str(), b.ensemble_runs,
                b.threads);
    PrintReport(bench::RunModelBench(b), opt->json);
  });
}

}  // namespace foresight::apps
