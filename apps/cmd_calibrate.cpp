// foresight calibrate: fit the push model's parameters to the reference world and write them.
#include "cli_util.hpp"
#include "commands.hpp"

#include "foresight/bench/calibration.hpp"

#include <cstdio>
#include <fstream>
#include <memory>

namespace foresight::apps {

void RegisterCalibrate(CLI::App& app) {
  struct Options {
    bench::CalibrationOptions calibration;
    std::string out;  // empty: push_params.yaml in the data folder
  };
  auto opt = std::make_shared<Options>();
  CLI::App* sub = app.add_subcommand("calibrate",
                                     "Fit the push model's parameters to pushes run in the reference world "
                                     "and write them as YAML");
  sub->add_option("--out", opt->out, "Parameter file to write")->default_str(DataDefault("push_params.yaml"));
  sub->add_option("--singles", opt->calibration.singles_per_shape, "Single-object pushes per shape")
      ->check(CLI::Range(5, 1000))
      ->capture_default_str();
  sub->add_option("--scenes", opt->calibration.multi_scenes, "Generated packed scenes")
      ->check(CLI::Range(1, 1000))
      ->capture_default_str();
  sub->add_option("--seed", opt->calibration.seed, "Seed of the calibration scenes (validation uses seeds below 1000)")
      ->capture_default_str();
  sub->add_option("--rounds", opt->calibration.rounds, "Rounds of block-coordinate fitting")
      ->check(CLI::Range(1, 10))
      ->capture_default_str();
  sub->callback([opt]() {
    opt->out = ConfigFileOr(opt->out, "push_params.yaml");
    const bench::CalibrationOptions& c = opt->calibration;
    std::printf("calibrate: %d single pushes per shape, %d packed scenes x %d pushes, seed %llu\n", c.singles_per_shape,
                c.multi_scenes, c.pushes_per_multi_scene, static_cast<unsigned long long>(c.seed));
    const bench::CalibrationData data = bench::CollectCalibrationData(c);
    std::string log;
    const models::PushParams start = models::DefaultPushParams();
    const models::PushParams fitted = bench::FitPushParams(data, start, c, &log);
    const std::string command = "foresight calibrate --singles " + std::to_string(c.singles_per_shape) + " --scenes " +
                                std::to_string(c.multi_scenes) + " --seed " + std::to_string(c.seed) + " --rounds " +
                                std::to_string(c.rounds);
    const std::string header = "Push model parameters fitted to the reference world. Produced by:\n  " + command +
                               "\nFit log (robust loss per block, before -> after):\n" + log;
    std::ofstream out(opt->out);
    if (!out) throw CommandError(opt->out + ": cannot open for writing");
    out << models::FormatPushParams(fitted, header);
    if (!out) throw CommandError(opt->out + ": write failed");
    std::printf("single-object loss %.4f -> %.4f, packed-scene loss %.4f -> %.4f\nwrote %s\n",
                bench::DatasetLoss(data.single, start), bench::DatasetLoss(data.single, fitted),
                bench::DatasetLoss(data.multi, start), bench::DatasetLoss(data.multi, fitted), opt->out.c_str());
  });
}

}  // namespace foresight::apps
