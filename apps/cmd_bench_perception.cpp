// foresight bench perception: accuracy and speed of perception on rendered frames.
#include <cstdio>
#include <memory>

#include "cli_util.hpp"
#include "commands.hpp"
#include "foresight/bench/perception_bench.hpp"
#include "foresight/models/push_params.hpp"

namespace foresight::apps {

void RegisterBenchPerception(CLI::App& bench) {
  struct Options {
    bench::PerceptionBenchOptions bench;
    std::string json;
    std::string params;  // empty: push_params.yaml in the data folder
    bool quiet = false;
  };
  auto opt = std::make_shared<Options>();
  CLI::App* sub = bench.add_subcommand(
      "perception",
      "Perception on rendered 640x480 frames of the published scenes and random packed scenes, with and "
      "without depth noise: detection F1 (IoU >= 0.5), pose error, shape class, target, time per stage");
  sub->add_option("--random-scenes", opt->bench.random_scenes, "Random packed scenes")
      ->check(CLI::Range(0, 10000))
      ->capture_default_str();
  sub->add_option("--seed", opt->bench.seed, "Seed of the random packed scenes")->capture_default_str();
  sub->add_option("--dense-scenes", opt->bench.dense_scenes, "Dense flush packs (report seeds from 10000)")
      ->check(CLI::Range(0, 10000))
      ->capture_default_str();
  sub->add_flag("--dense-dev", opt->bench.dense_development, "Dense packs of the development seeds (from 0) instead");
  sub->add_option("--timing-repeats", opt->bench.timing_repeats, "Timed runs per frame")
      ->check(CLI::Range(1, 100))
      ->capture_default_str();
  sub->add_flag(
      "--no-method-comparison", [opt](std::int64_t) { opt->bench.compare_segmentation = false; },
      "Skip running every segmentation method");
  sub->add_option("--retrieval-trials", opt->bench.retrieval_trials,
                  "Trials per scene of the end-to-end comparison with ground truth (0 skips it)")
      ->check(CLI::Range(0, 1000))
      ->capture_default_str();
  sub->add_option("--retrieval-suite", opt->bench.retrieval_suite, "Suite of the end-to-end comparison")
      ->capture_default_str();
  sub->add_option("--retrieval-iterations", opt->bench.retrieval_iterations,
                  "Planner iterations per decision in the end-to-end comparison (deterministic)")
      ->check(CLI::Range(1, 1000000))
      ->capture_default_str();
  sub->add_option("--params", opt->params, "Push model parameters of the planner")
      ->check(CLI::ExistingFile)
      ->default_str(DataDefault("push_params.yaml"));
  sub->add_flag("--quiet", opt->quiet, "No line per scene");
  sub->add_option("--json", opt->json, "Write the report here");
  sub->add_option("--only", opt->bench.only,
                  "Run only these conditions (comma-separated): published, tilt, jitter, depth, mesh, calibration, "
                  "dense, unknown, retrieval")
      ->delimiter(',')
      ->check(CLI::IsMember(bench::kPerceptionConditions));
  sub->callback([opt]() {
    opt->bench.verbose = !opt->quiet;
    opt->bench.params = models::LoadPushParams(ConfigFileOr(opt->params, "push_params.yaml"));
    std::printf(
        "bench perception: %d published-suite(s), %d random packed scenes (seed %llu), clean and with depth noise\n",
        static_cast<int>(opt->bench.suites.size()), opt->bench.random_scenes,
        static_cast<unsigned long long>(opt->bench.seed));
    const nlohmann::json report = bench::RunPerceptionBench(opt->bench);
    // Headline figures first, then one line per condition and per segmentation method.
    for (const auto& [key, value] : report.items()) {
      if (!value.is_object()) std::printf("  %-30s %s\n", key.c_str(), value.dump().c_str());
    }
    if (report.contains("stage_ms_p50"))
      std::printf("  %-30s %s\n", "stage_ms_p50", report["stage_ms_p50"].dump().c_str());
    const nlohmann::json none = nlohmann::json::object();
    const nlohmann::json conditions = report.value("conditions", none);  // kept: items() refers into it
    for (const auto& [name, c] : conditions.items()) {
      std::printf(
          "  %-16s F1 %.4f  P %.4f  R %.4f  pos %.2f/%.2f mm  yaw %.2f/%.2f deg  class %.3f  target %.3f  "
          "%.2f/%.2f ms\n",
          name.c_str(), c["detection_f1"].get<double>(), c["detection_precision"].get<double>(),
          c["detection_recall"].get<double>(), c["pos_err_mm_median"].get<double>(), c["pos_err_mm_p90"].get<double>(),
          c["rot_err_deg_median"].get<double>(), c["rot_err_deg_p90"].get<double>(),
          c["shape_class_accuracy"].get<double>(), c["target_accuracy"].get<double>(),
          c["ms_per_frame_p50"].get<double>(), c["ms_per_frame_p99"].get<double>());
    }
    if (report.contains("retrieval")) std::printf("  retrieval %s\n", report["retrieval"].dump().c_str());
    const nlohmann::json methods = report.value("segmentation_methods", none);
    for (const auto& [name, m] : methods.items()) {
      std::printf("  segmentation %-26s %s\n", name.c_str(), m.dump().c_str());
    }
    if (!opt->json.empty()) {
      WriteJson(opt->json, report);
      std::printf("wrote %s\n", opt->json.c_str());
    }
  });
}

}  // namespace foresight::apps
