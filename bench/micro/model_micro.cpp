// Google Benchmark micro-benchmarks of the hot model calls, for profiling (perf record on this
// binary) and quick before/after comparisons. The reported figures come from `foresight bench
// model` and `foresight bench planner`; these use the same pushes as the model benchmark's
// timing section: settled packed scenes of one size (seeds 500 on), every third planner candidate.
#include "foresight/anytime_mcts/candidates.hpp"
#include "foresight/models/grasp_evaluator.hpp"
#include "foresight/models/push_model.hpp"
#include "foresight/models/push_params.hpp"
#include "foresight/sim_hil/ground_truth.hpp"
#include "foresight/sim_hil/scene_generator.hpp"

#include <benchmark/benchmark.h>

#include <memory>
#include <vector>

namespace {

namespace anytime_mcts = foresight::anytime_mcts;
namespace models = foresight::models;
namespace sim_hil = foresight::sim_hil;

struct Case {
  std::shared_ptr<const models::PlanarWorld> world;
  std::shared_ptr<const models::PushModel> model;
  std::vector<models::Push> pushes;
};

// Up to `max_pushes` timing pushes over settled scenes of exactly `size` objects.
const std::vector<Case>& Cases(int size) {
  static std::vector<std::vector<Case>> by_size(32);
  std::vector<Case>& cases = by_size[static_cast<std::size_t>(size)];
  if (!cases.empty()) return cases;
  const models::PushParams params = models::LoadPushParams(FORESIGHT_CONFIG_DIR "/push_params.yaml");
  constexpr int kMaxPushes = 200;
  int total = 0;
  for (std::uint64_t seed = 500; total < kMaxPushes && seed < 600; ++seed) {
    sim_hil::SceneGeneratorConfig gen;
    gen.min_objects = gen.max_objects = size;
    const sim_hil::Scenario sc = sim_hil::GeneratePackedScene(seed, gen);
    if (static_cast<int>(sc.objects.size()) != size) continue;
    const sim_hil::ReferenceWorld reference(sc);
    Case c;
    c.world = std::make_shared<const models::PlanarWorld>(sim_hil::ObservePlanar(reference));
    c.model = std::make_shared<const models::PushModel>(c.world->scene, params);
    auto candidates = std::make_unique<anytime_mcts::CandidateList>();
    anytime_mcts::GenerateCandidates(*c.model, c.world->state, {}, nullptr, candidates.get());
    for (int k = 0; k < candidates->size && total < kMaxPushes; k += 3, ++total) {
      c.pushes.push_back(candidates->items[static_cast<std::size_t>(k)].push);
    }
    cases.push_back(std::move(c));
  }
  return cases;
}

void BM_Predict(benchmark::State& state) {
  const std::vector<Case>& cases = Cases(static_cast<int>(state.range(0)));
  models::PlanarState out;
  std::int64_t pushes = 0;
  for (auto _ : state) {  // NOLINT(clang-analyzer-deadcode.DeadStores): Google Benchmark's loop
    for (const Case& c : cases) {
      for (const models::Push& p : c.pushes) {
        benchmark::DoNotOptimize(c.model->Predict(c.world->state, p, &out));
        ++pushes;
      }
    }
  }
  // Seconds per push (printed with an SI prefix: "69.3u" is 69.3 us).
  state.counters["per_push"] =
      benchmark::Counter(static_cast<double>(pushes), benchmark::Counter::kIsRate | benchmark::Counter::kInvert);
}
BENCHMARK(BM_Predict)->Arg(1)->Arg(5)->Arg(10)->Arg(15)->Unit(benchmark::kMillisecond);

void BM_GraspEvaluate(benchmark::State& state) {
  const std::vector<Case>& cases = Cases(static_cast<int>(state.range(0)));
  const models::GraspEvaluator evaluator{models::GraspConfig{}};
  std::int64_t calls = 0;
  for (auto _ : state) {  // NOLINT(clang-analyzer-deadcode.DeadStores): Google Benchmark's loop
    for (const Case& c : cases) {
      benchmark::DoNotOptimize(evaluator.Evaluate(c.world->scene, c.world->state));
      ++calls;
    }
  }
  state.counters["per_call"] =
      benchmark::Counter(static_cast<double>(calls), benchmark::Counter::kIsRate | benchmark::Counter::kInvert);
}
BENCHMARK(BM_GraspEvaluate)->Arg(10)->Unit(benchmark::kMicrosecond);

}  // namespace

BENCHMARK_MAIN();
