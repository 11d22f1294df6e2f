#include "foresight/bench/model_bench.hpp"

#include "foresight/anytime_mcts/candidates.hpp"
#include "foresight/anytime_mcts/thread_pool.hpp"
#include "foresight/bench/push_dataset.hpp"
#include "foresight/bench/stats.hpp"
#include "foresight/models/grasp_evaluator.hpp"
#include "foresight/models/random.hpp"
#include "foresight/sim_hil/ground_truth.hpp"
#include "foresight/sim_hil/scene_generator.hpp"
#include "foresight/sim_hil/suites.hpp"

#include <algorithm>
#include <atomic>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <exception>
#include <mutex>
#include <numeric>
#include <utility>
#include <vector>

namespace foresight::bench {
namespace {

using Clock = std::chrono::steady_clock;

struct State {
  std::string name;
  sim_hil::Scenario scenario;
  std::shared_ptr<const models::PlanarWorld> planar;
  sim_hil::WorldState start;
};

State Settle(const std::string& name, const sim_hil::Scenario& scenario) {
  sim_hil::ReferenceWorld world(scenario);
  return {name, scenario, std::make_shared<const models::PlanarWorld>(sim_hil::ObservePlanar(world)), world.Save()};
}

std::vector<State> LoadStates(const ModelBenchOptions& opt) {
  std::vector<State> states;
  for (const char* suite : {"vft-hard", "vft-simple"}) {
    for (const auto& f : sim_hil::SuiteFiles(suite))
      states.push_back(Settle(f.filename().string(), sim_hil::LoadScenario(f)));
  }
  for (int g = 0; g < opt.generated_scenes; ++g) {
    const std::uint64_t seed = opt.seed + static_cast<std::uint64_t>(g);
    states.push_back(Settle("generated-" + std::to_string(seed), sim_hil::GeneratePackedScene(seed)));
  }
  return states;
}

anytime_mcts::CandidateConfig PlannerCandidates() { return {}; }

// Calls work(i) for every i in [0, n) once, spread over the pool's threads in no fixed order;
// rethrows the first exception once all have stopped.
template <class Work>
void ParallelFor(anytime_mcts::ThreadPool& pool, int n, Work&& work) {
  std::atomic<int> next{0};
  std::exception_ptr error;
  std::mutex error_mutex;
  auto job = [&](int) {
    for (int i = next++; i < n; i = next++) {
      try {
        work(i);
      } catch (...) {
        const std::lock_guard<std::mutex> lock(error_mutex);
        if (!error) error = std::current_exception();
        next = n;
      }
    }
  };
  pool.Run(pool.size(), job);
  if (error) std::rethrow_exception(error);
}

}  // namespace

nlohmann::json RunModelBench(const ModelBenchOptions& opt) {
  const auto t_start = Clock::now();
  const std::vector<State> states = LoadStates(opt);
  models::RandomStream rng(models::HashKeys(opt.seed, 0xbe4c));
  const models::GraspEvaluator grasps;
  const EnsembleConfig ensemble{opt.ensemble_runs};
  const int published = 32;
  anytime_mcts::ThreadPool pool(std::max(1, opt.threads));
  std::mutex print_mutex;

  // 1. Accuracy: model against Bullet ensembles on sampled candidate pushes. The pushes are
  // drawn first, state by state; each state's ensembles then run in a world of its own.
  std::vector<std::vector<models::Push>> pushes(states.size());
  for (std::size_t si = 0; si < states.size(); ++si) {
    const State& st = states[si];
    const models::PushModel model(st.planar->scene, opt.params);
    auto candidates = std::make_unique<anytime_mcts::CandidateList>();
    anytime_mcts::GenerateCandidates(model, st.planar->state, PlannerCandidates(), nullptr, candidates.get());
    const int want = static_cast<int>(si) < published ? opt.published_pushes_per_scene : opt.generated_pushes_per_scene;
    for (int k = 0; k < want && candidates->size > 0; ++k) {
      pushes[si].push_back(candidates->items[rng.Below(static_cast<std::uint64_t>(candidates->size))].push);
    }
  }
  struct AccuracyPart {
    std::vector<double> pos_single, rot_single, pos_chain, rot_chain, z_pos, z_rot;
    int tp = 0, fp = 0, fn = 0, confident = 0;
    std::vector<sim_hil::WorldState> after;  // after the first two pushes: more grasp states
  };
  std::vector<AccuracyPart> accuracy(states.size());
  int states_done = 0;
  ParallelFor(pool, static_cast<int>(states.size()), [&](int index) {
    const auto si = static_cast<std::size_t>(index);
    const State& st = states[si];
    AccuracyPart& part = accuracy[si];
    sim_hil::ReferenceWorld world(st.scenario);
    const models::PushModel model(st.planar->scene, opt.params);
    for (std::size_t k = 0; k < pushes[si].size(); ++k) {
      const models::Push& push = pushes[si][k];
      const PushSample sample =
          RunPushEnsemble(world, st.start, st.planar, push, ensemble, opt.seed * 100000 + si * 100 + k);
      if (k < 2) part.after.push_back(sample.after);
      models::PlanarState predicted;
      const models::PushOutcome out = model.Predict(st.planar->state, push, &predicted);
      part.confident += out.confident() ? 1 : 0;
      // Bullet's moved set: objects moved in most runs.
      std::uint32_t bullet_moved = 0;
      for (int i = 0; i < sample.scene_objects; ++i) {
        if (ObjectStats(sample, i).moved_fraction > 0.5) bullet_moved |= 1u << i;
      }
      part.tp += std::popcount(bullet_moved & out.moved_mask);
      part.fp += std::popcount(~bullet_moved & out.moved_mask);
      part.fn += std::popcount(bullet_moved & ~out.moved_mask);
      const bool chain = std::popcount(bullet_moved) > 1;
      for (int i = 0; i < sample.scene_objects; ++i) {
        if (!(bullet_moved & (1u << i))) continue;
        const ObjectError e = PredictionError(sample, predicted, i);
        const EnsembleStats s = ObjectStats(sample, i);
        (chain ? part.pos_chain : part.pos_single).push_back(1000.0 * e.pos_m);
        (chain ? part.rot_chain : part.rot_single).push_back(e.rot_rad / models::kRadPerDeg);
        part.z_pos.push_back(e.pos_m / std::max(s.spread_pos_m, 0.0005));
        part.z_rot.push_back(e.rot_rad / std::max(s.spread_rot_rad, 0.5 * models::kRadPerDeg));
      }
    }
    const std::lock_guard<std::mutex> lock(print_mutex);
    if (opt.verbose && (++states_done % 10 == 0 || states_done == static_cast<int>(states.size()))) {
      std::printf("  accuracy: %d/%zu states\n", states_done, states.size());
      std::fflush(stdout);
    }
  });
  std::vector<double> pos_single, rot_single, pos_chain, rot_chain, z_pos, z_rot;
  int tp = 0, fp = 0, fn = 0, pairs = 0, confident_pairs = 0;
  std::vector<std::pair<const State*, sim_hil::WorldState>> grasp_states;
  for (std::size_t si = 0; si < states.size(); ++si) {
    const AccuracyPart& part = accuracy[si];
    auto append = [](std::vector<double>& to, const std::vector<double>& from) {
      to.insert(to.end(), from.begin(), from.end());
    };
    append(pos_single, part.pos_single), append(rot_single, part.rot_single);
    append(pos_chain, part.pos_chain), append(rot_chain, part.rot_chain);
    append(z_pos, part.z_pos), append(z_rot, part.z_rot);
    tp += part.tp, fp += part.fp, fn += part.fn;
    pairs += static_cast<int>(pushes[si].size());
    confident_pairs += part.confident;
    grasp_states.emplace_back(&states[si], states[si].start);
    for (const sim_hil::WorldState& ws : part.after) grasp_states.emplace_back(&states[si], ws);
  }

  // 2. Planner relevance: rank every candidate of a state by the post-push grasp score.
  struct Ranking {
    bool ranked = false;
    double rho = 0.0, best = 0.0, picked = 0.0, regret = 0.0;
    int candidates = 0;
  };
  const int num_ranking = std::min(opt.ranking_states, static_cast<int>(states.size()));
  std::vector<Ranking> ranking(static_cast<std::size_t>(std::max(num_ranking, 0)));
  // Published hard scenes first, then generated ones.
  auto ranking_state = [&](int r) -> const State& {
    return states[static_cast<std::size_t>(r < 22 ? r : published + (r - 22))];
  };
  ParallelFor(pool, num_ranking, [&](int r) {
    const State& st = ranking_state(r);
    sim_hil::ReferenceWorld world(st.scenario);
    const models::PushModel model(st.planar->scene, opt.params);
    auto candidates = std::make_unique<anytime_mcts::CandidateList>();
    anytime_mcts::GenerateCandidates(model, st.planar->state, PlannerCandidates(), nullptr, candidates.get());
    if (candidates->size < 3) return;
    std::vector<double> model_score, bullet_score;
    for (int c = 0; c < candidates->size; ++c) {
      const models::Push& push = candidates->items[static_cast<std::size_t>(c)].push;
      models::PlanarState predicted;
      model.Predict(st.planar->state, push, &predicted);
      model_score.push_back(grasps.Evaluate(st.planar->scene, predicted).score);
      world.Restore(st.start);
      world.Push(push);
      const models::PlanarWorld after = sim_hil::ObservePlanar(world);
      bullet_score.push_back(grasps.Evaluate(after.scene, after.state).score);
    }
    Ranking& out = ranking[static_cast<std::size_t>(r)];
    out.ranked = true;
    out.candidates = candidates->size;
    out.best = *std::max_element(bullet_score.begin(), bullet_score.end());
    const double worst = *std::min_element(bullet_score.begin(), bullet_score.end());
    const std::size_t pick =
        static_cast<std::size_t>(std::max_element(model_score.begin(), model_score.end()) - model_score.begin());
    out.picked = bullet_score[pick];
    out.regret = out.best > worst ? (out.best - out.picked) / (out.best - worst) : 0.0;
    out.rho = Spearman(model_score, bullet_score);
  });
  std::vector<double> rhos, regrets;
  int top1 = 0, ranked = 0;
  for (int r = 0; r < num_ranking; ++r) {
    const Ranking& rk = ranking[static_cast<std::size_t>(r)];
    if (!rk.ranked) continue;
    ++ranked;
    // A pick within Bullet's noise floor (0.05 in score) of the best counts as agreement.
    if (rk.picked >= rk.best - 0.05) ++top1;
    regrets.push_back(rk.regret);
    if (std::isfinite(rk.rho)) rhos.push_back(rk.rho);
    if (opt.verbose) {
      const State& st = ranking_state(r);
      std::printf("  ranking %-16s %3d candidates  rho %.2f  best %.2f picked %.2f\n", st.name.c_str(), rk.candidates,
                  std::isfinite(rk.rho) ? rk.rho : 0.0, rk.best, rk.picked);
    }
  }

  // 3. Grasp evaluator against executed grasps: the best pose per closing axis in each state.
  struct Executed {
    bool sure, success;
    double clearance_m;  // -1: infeasible
  };
  const double threshold = 0.8;
  std::vector<std::vector<Executed>> executed_in(grasp_states.size());
  ParallelFor(pool, static_cast<int>(grasp_states.size()), [&](int index) {
    const auto& [st, ws] = grasp_states[static_cast<std::size_t>(index)];
    sim_hil::ReferenceWorld world(st->scenario);
    world.Restore(ws);
    const models::PlanarWorld planar = sim_hil::ObservePlanar(world);
    const int distinct = grasps.config().num_yaws / 2;
    for (int k = 0; k < std::min(distinct, opt.grasp_yaws_per_state); ++k) {
      const models::Grasp g = grasps.BestForYaw(
          planar.scene, planar.state, planar.state.pose(planar.scene.target).yaw_rad + models::kPi * k / distinct);
      world.Restore(ws);
      const sim_hil::GraspReport report = world.Grasp({g.pose_W.Translation(), g.pose_W.yaw_rad, g.opening_m});
      executed_in[static_cast<std::size_t>(index)].push_back(
          {g.score >= threshold, report.success, g.score > 0.0 ? g.clearance_m : -1.0});
    }
  });
  int g_pos = 0, g_pos_ok = 0, g_ok = 0, g_ok_found = 0, executed = 0;
  std::vector<std::pair<double, bool>> grasp_clearance_success;  // clearance (-1: infeasible), lifted
  for (const std::vector<Executed>& in_state : executed_in) {
    for (const Executed& e : in_state) {
      ++executed;
      if (e.sure) ++g_pos, g_pos_ok += e.success ? 1 : 0;
      if (e.success) ++g_ok, g_ok_found += e.sure ? 1 : 0;
      grasp_clearance_success.emplace_back(e.clearance_m, e.success);
    }
  }
  // The same grasps judged with other sure clearances (the score reaches the threshold at a fixed
  // share of it): the evidence for choosing GraspConfig::sure_clearance_m.
  nlohmann::json sweep = nlohmann::json::array();
  {
    models::GraspConfig unit;
    unit.sure_clearance_m = 1.0;
    double lo = 0.0, hi = 1.0;  // the clearance share x scoring the threshold, by bisection
    for (int i = 0; i < 60; ++i) {
      const double m = 0.5 * (lo + hi);
      (models::GraspScoreAtClearance(unit, m) < threshold ? lo : hi) = m;
    }
    const double x = 0.5 * (lo + hi);
    for (double sure_mm : {1.0, 1.5, 2.0, 2.5, 3.0, 3.5, 4.0, 5.0, 6.0}) {
      int pos = 0, pos_ok = 0;
      for (const auto& [clearance, ok] : grasp_clearance_success) {
        if (clearance >= x * sure_mm / 1000.0) ++pos, pos_ok += ok ? 1 : 0;
      }
      sweep.push_back({{"sure_clearance_mm", sure_mm},
                       {"precision", pos > 0 ? static_cast<double>(pos_ok) / pos : 0.0},
                       {"recall", g_ok > 0 ? static_cast<double>(pos_ok) / g_ok : 0.0}});
      if (opt.verbose) {
        std::printf("  grasps sure at %.1f mm clearance: precision %.3f recall %.3f\n", sure_mm,
                    sweep.back()["precision"].get<double>(), sweep.back()["recall"].get<double>());
      }
    }
  }
  if (opt.verbose) std::printf("  grasps: %d executed, %d called sure, %d succeeded\n", executed, g_pos, g_ok);

  // 4. Runtime, on one thread with the others idle. First the accuracy pairs: the model per
  // push against one unperturbed Bullet run of the same push.
  std::vector<double> bullet_ms, model_us;
  for (std::size_t si = 0; si < states.size(); ++si) {
    const State& st = states[si];
    sim_hil::ReferenceWorld world(st.scenario);
    const models::PushModel model(st.planar->scene, opt.params);
    for (const models::Push& push : pushes[si]) {
      models::PlanarState predicted;
      const auto t0 = Clock::now();
      for (int r = 0; r < opt.timing_repeats; ++r) model.Predict(st.planar->state, push, &predicted);
      model_us.push_back(std::chrono::duration<double, std::micro>(Clock::now() - t0).count() / opt.timing_repeats);
      world.Restore(st.start);
      const auto t1 = Clock::now();
      world.Push(push);
      bullet_ms.push_back(std::chrono::duration<double, std::milli>(Clock::now() - t1).count());
    }
  }
  // Then by scene size: model per push against Bullet on the same pushes.
  nlohmann::json timing = nlohmann::json::object();
  double us_p50_10 = 0.0;
  for (int size : {1, 5, 10, 15}) {
    std::vector<double> us, ms;
    for (std::uint64_t seed = 500; static_cast<int>(us.size()) < opt.timing_pushes_per_size && seed < 600; ++seed) {
      sim_hil::SceneGeneratorConfig gen;
      gen.min_objects = gen.max_objects = size;
      const sim_hil::Scenario sc = sim_hil::GeneratePackedScene(seed, gen);
      if (static_cast<int>(sc.objects.size()) != size) continue;
      const State st = Settle("timing", sc);
      sim_hil::ReferenceWorld world(st.scenario);
      const models::PushModel model(st.planar->scene, opt.params);
      auto candidates = std::make_unique<anytime_mcts::CandidateList>();
      anytime_mcts::GenerateCandidates(model, st.planar->state, PlannerCandidates(), nullptr, candidates.get());
      for (int c = 0; c < candidates->size && static_cast<int>(us.size()) < opt.timing_pushes_per_size; c += 3) {
        const models::Push& push = candidates->items[static_cast<std::size_t>(c)].push;
        models::PlanarState predicted;
        const auto t0 = Clock::now();
        for (int r = 0; r < opt.timing_repeats; ++r) model.Predict(st.planar->state, push, &predicted);
        us.push_back(std::chrono::duration<double, std::micro>(Clock::now() - t0).count() / opt.timing_repeats);
        if (us.size() % 10 == 1) {
          world.Restore(st.start);
          const auto t1 = Clock::now();
          world.Push(push);
          ms.push_back(std::chrono::duration<double, std::milli>(Clock::now() - t1).count());
        }
      }
    }
    const std::string key = std::to_string(size) + "obj";
    timing[key] = {{"pushes", us.size()},
                   {"us_p50", Median(us)},
                   {"us_p99", Percentile(us, 99)},
                   {"bullet_ms_median", Median(ms)},
                   {"bullet_samples", ms.size()}};
    if (size == 10) us_p50_10 = Median(us);
    if (opt.verbose)
      std::printf("  timing %2d objects: %.2f us p50, %.2f us p99 (Bullet %.1f ms)\n", size, Median(us),
                  Percentile(us, 99), Median(ms));
  }

  const double precision = g_pos > 0 ? static_cast<double>(g_pos_ok) / g_pos : std::numeric_limits<double>::quiet_NaN();
  const double recall = g_ok > 0 ? static_cast<double>(g_ok_found) / g_ok : std::numeric_limits<double>::quiet_NaN();
  const double f1 = tp > 0 ? 2.0 * tp / (2.0 * tp + fp + fn) : 0.0;
  nlohmann::json j = {
      {"params", opt.params_source},
      {"pairs", pairs},
      {"states", states.size()},
      {"ensemble_runs", opt.ensemble_runs},
      {"threads", pool.size()},
      {"moved_objects_single", pos_single.size()},
      {"moved_objects_chain", pos_chain.size()},
      {"pos_err_mm_median_single", Median(pos_single)},
      {"pos_err_mm_p90_single", Percentile(pos_single, 90)},
      {"rot_err_deg_median_single", Median(rot_single)},
      {"rot_err_deg_p90_single", Percentile(rot_single, 90)},
      {"pos_err_mm_median_chain", Median(pos_chain)},
      {"pos_err_mm_p90_chain", Percentile(pos_chain, 90)},
      {"rot_err_deg_median_chain", Median(rot_chain)},
      {"rot_err_deg_p90_chain", Percentile(rot_chain, 90)},
      {"pos_err_over_spread_median", Median(z_pos)},
      {"rot_err_over_spread_median", Median(z_rot)},
      {"moved_f1", f1},
      {"confident_fraction", pairs > 0 ? static_cast<double>(confident_pairs) / pairs : 0.0},
      {"ranking_states", ranked},
      {"spearman_median", Median(rhos)},
      {"top1_agreement", ranked > 0 ? static_cast<double>(top1) / ranked : 0.0},
      {"regret_normalised_median", Median(regrets)},
      {"grasps_executed", executed},
      {"grasp_threshold", threshold},
      {"grasp_precision", precision},
      {"grasp_recall", recall},
      {"grasp_sure_clearance_sweep", sweep},
      {"timing", timing},
      {"us_per_push_p50_10obj", us_p50_10},
      {"us_per_push_p50_all_pairs", Median(model_us)},
      {"bullet_ms_per_push_median", Median(bullet_ms)},
      {"speedup_vs_bullet", 1000.0 * Median(bullet_ms) / Median(model_us)},
      {"bench_seconds", std::chrono::duration<double>(Clock::now() - t_start).count()},
  };
  return j;
}

}  // namespace foresight::bench
