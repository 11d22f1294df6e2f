// foresight bench retrieval / summarize: the end-to-end benchmark against the published table.
#include "cli_util.hpp"
#include "commands.hpp"

#include "foresight/bench/retrieval.hpp"
#include "foresight/bench/summary.hpp"
#include "foresight/sim_hil/suites.hpp"

#include <cstdio>
#include <fstream>
#include <memory>

namespace foresight::apps {
namespace {

struct Shard {
  int index = 0, count = 1;
};

Shard ParseShard(const std::string& text) {
  const std::size_t slash = text.find('/');
  try {
    if (slash != std::string::npos) {
      std::size_t used = 0;
      const int i = std::stoi(text.substr(0, slash), &used);
      const int n = std::stoi(text.substr(slash + 1));
      if (used == slash && n >= 1 && i >= 0 && i < n) return {i, n};
    }
  } catch (const std::exception&) {
  }
  throw CommandError("--shard: expected I/N with 0 <= I < N (e.g. 0/4), got '" + text + "'");
}

void RegisterRetrieval(CLI::App& bench) {
  struct Options {
    std::string suite = "vft-hard";
    std::string planner = "mcts";
    double budget_ms = 200.0;
    int threads = 2;
    int trials = 30;
    int seed = 0;
    std::string shard = "0/1";
    std::string out;
    std::string params;  // empty: push_params.yaml in the data folder
    double friction = 0.0, mass = 0.0, pose_noise_mm = 0.0, yaw_noise_deg = 0.0;
    std::optional<std::int64_t> iterations, model_calls;
    std::vector<std::string> settings;
    std::string observe = "ground-truth";
    std::string through = "harness";
    bool clean_depth = false;
    std::optional<double> collision_margin_mm;
  };
  auto opt = std::make_shared<Options>();
  CLI::App* sub = bench.add_subcommand("retrieval",
                                       "Run whole retrieval episodes in the reference world; one JSON line per "
                                       "trial");
  sub->add_option(
         "--suite", opt->suite,
         "vft-simple, vft-hard (report), pmbs-random-hard (development), dense-dev (development), dense-report "
         "(report) or a folder of scenes")
      ->capture_default_str();
  sub->add_option("--planner", opt->planner, "mcts, greedy, grasp-only or vft150")->capture_default_str();
  sub->add_option("--budget-ms", opt->budget_ms, "Per-decision budget")
      ->check(CLI::Range(1.0, 600000.0))
      ->capture_default_str();
  sub->add_option("--iterations", opt->iterations,
                  "Per-decision iteration budget instead of the wall clock (deterministic)");
  sub->add_option("--model-calls", opt->model_calls,
                  "Per-decision model-call budget instead of the wall clock (deterministic)")
      ->check(CLI::Range(std::int64_t{1}, std::int64_t{100000000}));
  sub->add_option("--set", opt->settings,
                  "NAME=VALUE: a planner or grasp setting changed for a development sweep (repeatable; named in the "
                  "label): robust_samples, robust_pusher_friction, polish_clearance_mm, sure_clearance_mm, "
                  "prefer_pads_flat, search_sure_clearance_mm, near_target_mm, root_widening_k");
  sub->add_option("--threads", opt->threads, "Planner threads")->check(CLI::Range(1, 64))->capture_default_str();
  sub->add_option("--trials", opt->trials, "Trials per scene")->check(CLI::Range(1, 1000))->capture_default_str();
  sub->add_option("--seed", opt->seed, "First trial's seed (trial k uses seed + k)")->capture_default_str();
  sub->add_option("--shard", opt->shard, "Run only episodes i with i % N == I (array jobs)")->capture_default_str();
  sub->add_option("--out", opt->out, "JSON-lines output file")->required();
  sub->add_option("--params", opt->params, "Push model parameters")
      ->check(CLI::ExistingFile)
      ->default_str(DataDefault("push_params.yaml"));
  sub->add_option("--friction-perturbation", opt->friction, "Block friction x U(1-f, 1+f) per trial (e.g. 0.3)");
  sub->add_option("--mass-perturbation", opt->mass, "Block mass x U(1-m, 1+m) per trial (e.g. 0.5)");
  sub->add_option("--pose-noise-mm", opt->pose_noise_mm, "Observation position noise sigma");
  sub->add_option("--yaw-noise-deg", opt->yaw_noise_deg, "Observation yaw noise sigma");
  sub->add_option("--observe", opt->observe, "ground-truth, or perception (rendered RGB-D frames through the pipeline)")
      ->check(CLI::IsMember({"ground-truth", "perception"}))
      ->capture_default_str();
  sub->add_flag("--clean-depth", opt->clean_depth, "With --observe perception: frames without the depth noise model");
  sub->add_option("--through", opt->through,
                  "harness (world.Push / world.Grasp), controller (rt::Controller drives the emulated arm over CAN, "
                  "in lockstep), or both (each trial both ways, for the comparison)")
      ->check(CLI::IsMember({"harness", "controller", "both"}))
      ->capture_default_str();
  AddCollisionMarginOption(sub, &opt->collision_margin_mm);
  sub->callback([opt]() {
    const Shard shard = ParseShard(opt->shard);
    bench::EpisodeConfig cfg;
    try {
      cfg.planner = anytime_mcts::ParsePlannerKind(opt->planner);
    } catch (const std::invalid_argument& e) {
      throw CommandError(std::string("--planner: ") + e.what());
    }
    cfg.budget_ms = opt->budget_ms;
    cfg.iteration_budget = opt->iterations;
    cfg.model_call_budget = opt->model_calls;
    for (const std::string& s : opt->settings) {
      try {
        cfg.overrides.push_back(bench::ParseSettingOverride(s));
      } catch (const std::invalid_argument& e) {
        throw CommandError(std::string("--set ") + e.what());
      }
    }
    cfg.threads = opt->threads;
    cfg.params = models::LoadPushParams(ConfigFileOr(opt->params, "push_params.yaml"));
    cfg.friction_perturbation = opt->friction;
    cfg.mass_perturbation = opt->mass;
    cfg.observation_position_sigma_m = opt->pose_noise_mm / 1000.0;
    cfg.observation_yaw_sigma_rad = opt->yaw_noise_deg * models::kPi / 180.0;
    cfg.collision_margin_m = CollisionMargin_m(opt->collision_margin_mm, sim_hil::DefaultCollisionMargin_m(opt->suite));
    const std::vector<sim_hil::Scenario> scenes = sim_hil::LoadSuite(opt->suite);
    std::ofstream out(opt->out);
    if (!out) throw CommandError(opt->out + ": cannot open for writing");
    std::printf("bench retrieval: %s (%s suite), %zu scenes x %d trials, %s, collision margin %g mm\n",
                opt->suite.c_str(), std::string(sim_hil::SuiteRoleName(sim_hil::RoleOf(opt->suite))).c_str(),
                scenes.size(), opt->trials, bench::PlannerLabel(cfg).c_str(), 1000.0 * cfg.collision_margin_m);
    int index = 0, ran = 0, ok = 0;
    for (const sim_hil::Scenario& scenario : scenes) {
      const std::string name = std::filesystem::path(scenario.source).filename().string();
      for (int k = 0; k < opt->trials; ++k, ++index) {
        if (index % shard.count != shard.index) continue;
        const int trial_seed = opt->seed + k;
        std::unique_ptr<bench::PerceptionObservation> camera;
        if (opt->observe == "perception") {
          camera = std::make_unique<bench::PerceptionObservation>(
              !opt->clean_depth, static_cast<std::uint64_t>(trial_seed), cfg.collision_margin_m);
        }
        std::vector<bench::EpisodeResult> results;
        if (opt->through != "controller")
          results.push_back(bench::RunEpisode(scenario, opt->suite, trial_seed, cfg, camera.get()));
        // Through the controller: the same frames rendered by the simulated robot for its perception thread.
        std::optional<sim_hil::CameraConfig> frames;
        if (opt->observe == "perception") {
          frames.emplace();
          frames->noise.enabled = !opt->clean_depth;
          frames->noise.seed = static_cast<std::uint64_t>(trial_seed);
        }
        if (opt->through != "harness")
          results.push_back(bench::RunControllerEpisode(scenario, opt->suite, trial_seed, cfg, frames));
        for (const bench::EpisodeResult& r : results) {
          out << bench::ToJson(r).dump() << "\n" << std::flush;
          ++ran;
          ok += r.success ? 1 : 0;
          std::printf("%-12s trial %3d  %-10s %-10s actions %2d (pushes %d, grasps %d/%d)  %s\n", name.c_str(),
                      trial_seed, r.planner.c_str(), r.through.c_str(), r.actions, r.pushes, r.grasp_successes,
                      r.grasp_attempts, r.reason.c_str());
          std::fflush(stdout);
        }
      }
    }
    std::printf("%d episodes, %d successful; wrote %s\n", ran, ok, opt->out.c_str());
  });
}

void RegisterSummarize(CLI::App& bench) {
  struct Options {
    std::vector<std::string> files;
    std::string json;
  };
  auto opt = std::make_shared<Options>();
  CLI::App* sub = bench.add_subcommand("summarize",
                                       "Merge retrieval JSON-lines files (shards) into the table beside the "
                                       "published numbers");
  sub->add_option("files", opt->files, "JSON-lines files from bench retrieval")->required()->check(CLI::ExistingFile);
  sub->add_option("--json", opt->json, "Write the summary here");
  sub->callback([opt]() {
    std::vector<nlohmann::json> episodes;
    for (const std::string& f : opt->files) {
      std::ifstream in(f);
      std::string line;
      int n = 0;
      while (std::getline(in, line)) {
        ++n;
        if (line.empty()) continue;
        try {
          episodes.push_back(nlohmann::json::parse(line));
          bench::EpisodeRowFromJson(episodes.back(), f + ":" + std::to_string(n));
        } catch (const nlohmann::json::exception& e) {
          throw CommandError(f + ":" + std::to_string(n) + ": not a retrieval episode record: " + e.what());
        } catch (const std::runtime_error& e) {
          throw CommandError(e.what());
        }
      }
    }
    if (episodes.empty()) throw CommandError("summarize: no episode records in the files given");
    std::string md;
    nlohmann::json summary;
    try {
      summary = bench::Summarize(episodes, &md);
    } catch (const std::runtime_error& e) {
      throw CommandError(e.what());
    }
    std::printf("%s\n", md.c_str());
    if (!opt->json.empty()) {
      WriteJson(opt->json, summary);
      std::printf("wrote %s\n", opt->json.c_str());
    }
  });
}

}  // namespace

void RegisterBenchRetrieval(CLI::App& bench) {
  RegisterRetrieval(bench);
  RegisterSummarize(bench);
}

}  // namespace foresight::apps
