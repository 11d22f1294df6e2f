// foresight bench soak: episodes in lockstep through the controller with random scenes and faults;
// crashes, RSS growth after warm-up, and (on an ASan build) leaks at exit (bench/soak.hpp).
#include "cli_util.hpp"
#include "commands.hpp"

#include "foresight/bench/soak.hpp"

#include <cstdio>
#include <memory>

namespace foresight::apps {
namespace {

struct SoakCommand {
  bench::SoakOptions soak;
  std::string sim_config, robot_config, json;
  std::int64_t max_growth_kib = 1024;
  bool quiet = false;
};

nlohmann::json ReportJson(const bench::SoakReport& r, const SoakCommand& c) {
  nlohmann::json rss = nlohmann::json::array();
  for (const bench::RssSample& s : r.rss) {
    rss.push_back({{"episodes", s.episodes_done}, {"rss_kib", s.rss_kib}, {"heap_in_use_kib", s.heap_in_use_kib}});
  }
  return {{"episodes", r.episodes},
          {"retrieved", r.retrieved},
          {"with_fault", r.with_fault},
          {"reasons", r.reasons},
          {"rss", rss},
          {"rss_growth_after_warmup_kib", r.rss_growth_after_warmup_kib},
          {"heap_growth_after_warmup_kib", r.heap_growth_after_warmup_kib},
          {"rss_median_growth_kib", r.rss_median_growth_kib},
          {"heap_median_growth_kib", r.heap_median_growth_kib},
          {"warmup_episodes", c.soak.warmup_episodes},
          {"iterations", c.soak.iterations},
          {"seed", c.soak.seed},
          {"malloc_policy_refused", r.warnings},
          {"wall_s", r.wall_s}};
}

void RunBenchSoak(SoakCommand& c) {
  c.soak.sim_config = ConfigFileOr(c.sim_config, "sim.yaml");
  c.soak.robot_config = ConfigFileOr(c.robot_config, "robot.yaml");
  std::printf("bench soak: %d episode(s), seed %llu, %lld iterations per decision, fault in %.0f%% of episodes\n",
              c.soak.episodes, static_cast<unsigned long long>(c.soak.seed), static_cast<long long>(c.soak.iterations),
              100.0 * c.soak.fault_probability);
  std::fflush(stdout);
  const bench::SoakReport r = bench::RunSoak(c.soak, [&c](const bench::SoakEpisode& e) {
    if (c.quiet && (e.index + 1) % c.soak.sample_every != 0) return;
    std::printf(
        "episode %d: scene seed %llu (%d objects), %s: %s after %d action(s), %.1f s, RSS %lld KiB, heap %lld KiB\n",
        e.index, static_cast<unsigned long long>(e.scene_seed), e.objects,
        e.fault.empty() ? "no fault" : e.fault.c_str(), e.retrieved ? "retrieved" : e.reason.c_str(), e.actions,
        e.wall_s, static_cast<long long>(bench::ResidentKib()), static_cast<long long>(bench::HeapInUseKib()));
    std::fflush(stdout);
  });
  for (const std::string& w : r.warnings) std::printf("warning: %s: RSS is not the deployed allocator's\n", w.c_str());
  std::printf("soak: %d of %d episodes ran to their end (%d retrieved, %d with a fault) in %.0f s\n", r.episodes,
              c.soak.episodes, r.retrieved, r.with_fault, r.wall_s);
  for (const auto& [reason, n] : r.reasons) std::printf("  ended %-28s %d\n", reason.c_str(), n);
  for (const bench::RssSample& s : r.rss)
    std::printf("  RSS after %5d episodes: %lld KiB (heap in use %lld KiB)\n", s.episodes_done,
                static_cast<long long>(s.rss_kib), static_cast<long long>(s.heap_in_use_kib));
  std::printf("soak: growth after warm-up (%d episodes), sample to sample: RSS %+lld KiB, heap in use %+lld KiB\n",
              c.soak.warmup_episodes, static_cast<long long>(r.rss_growth_after_warmup_kib),
              static_cast<long long>(r.heap_growth_after_warmup_kib));
  std::printf(
      "soak: growth after warm-up, median of the last %d episodes minus of the first %d: RSS %+lld KiB "
      "(limit %lld KiB), heap in use %+lld KiB\n",
      c.soak.sample_every, c.soak.sample_every, static_cast<long long>(r.rss_median_growth_kib),
      static_cast<long long>(c.max_growth_kib), static_cast<long long>(r.heap_median_growth_kib));
  std::fflush(stdout);
  if (!c.json.empty()) WriteJson(c.json, ReportJson(r, c));
#ifdef FORESIGHT_SANITIZER_ALLOCATOR
  // ASan's quarantine and TSan's shadow memory grow RSS by design: leaks are LeakSanitizer's to
  // report at exit, and RSS is judged on a Release build.
  std::printf("soak: RSS not judged under the sanitizer's allocator (LeakSanitizer reports leaks at exit)\n");
  return;
#endif
  if (r.rss_median_growth_kib > c.max_growth_kib) {
    throw CommandError("bench soak: resident memory grew " + std::to_string(r.rss_median_growth_kib) +
                       " KiB after warm-up (median of the last window minus the first)");
  }
}

}  // namespace

void RegisterBenchSoak(CLI::App& bench) {
  auto c = std::make_shared<SoakCommand>();
  CLI::App* sub = bench.add_subcommand("soak",
                                       "Episodes in lockstep through the controller (random scenes, random faults "
                                       "of the fault campaign): crashes and resident-memory growth after warm-up");
  sub->add_option("--episodes", c->soak.episodes, "Episodes")->check(CLI::Range(1, 1000000))->capture_default_str();
  sub->add_option("--seed", c->soak.seed, "Seed of the scenes, faults and planners")->capture_default_str();
  sub->add_option("--iterations", c->soak.iterations, "Planner iterations per decision")
      ->check(CLI::Range(1, 100000))
      ->capture_default_str();
  sub->add_option("--fault-probability", c->soak.fault_probability, "Share of episodes with a fault")
      ->check(CLI::Range(0.0, 1.0))
      ->capture_default_str();
  sub->add_option("--sample-every", c->soak.sample_every, "RSS sampled every this many episodes")
      ->check(CLI::Range(1, 100000))
      ->capture_default_str();
  sub->add_option("--warmup", c->soak.warmup_episodes, "Episodes before growth is counted")
      ->check(CLI::Range(0, 1000000))
      ->capture_default_str();
  sub->add_option("--max-growth-kib", c->max_growth_kib, "Fail when the median RSS grows more after warm-up")
      ->capture_default_str();
  sub->add_option("--port-base", c->soak.port_base, "Two UDP ports from here (loopback)")->capture_default_str();
  sub->add_option("--sim-config", c->sim_config, "The simulator configuration")
      ->check(CLI::ExistingFile)
      ->default_str(DataDefault("sim.yaml"));
  sub->add_option("--config", c->robot_config, "The robot configuration")
      ->check(CLI::ExistingFile)
      ->default_str(DataDefault("robot.yaml"));
  sub->add_flag("--quiet", c->quiet, "One line per RSS sample instead of one per episode");
  sub->add_option("--json", c->json, "Write the report here");
  sub->callback([c]() { RunBenchSoak(*c); });
}

}  // namespace foresight::apps
