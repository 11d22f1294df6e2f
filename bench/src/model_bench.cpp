#include "foresight/bench/model_bench.hpp"

#include "foresight/anytime_mcts/candidates.hpp"
#include "foresight/bench/push_dataset.hpp"
#include "foresight/bench/stats.hpp"
#include "foresight/models/grasp_evaluator.hpp"
#include "foresight/models/random.hpp"
#include "foresight/sim_hil/ground_truth.hpp"
#include "foresight/sim_hil/scene_generator.hpp"
#include "foresight/sim_hil/suites.hpp"

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <numeric>
#include <utility>
#include <vector>

namespace foresight::bench {
namespace {

constexpr double kDeg = models::kPi / 180.0;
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
    for (const auto& f : sim_hil::SuiteFiles(suite)) states.push_back(Settle(f.filename().string(), sim_hil::LoadScenario(f)));
  }
  for (int g = 0; g < opt.generated_scenes; ++g) {
    const std::uint64_t seed = opt.seed + static_cast<std::uint64_t>(g);
    states.push_back(Settle("generated-" + std::to_string(seed), sim_hil::GeneratePackedScene(seed)));
  }
  return states;
}

// Spearman rank correlation (average ranks for ties).
double Spearman(const std::vector<double>& x, const std::vector<double>& y) {
  auto ranks = [](const std::vector<double>& v) {
    std::vector<std::size_t> idx(v.size());
    std::iota(idx.begin(), idx.end(), 0);
    std::sort(idx.begin(), idx.end(), [&](std::size_t a, std::size_t b) { return v[a] < v[b]; });
    std::vector<double> r(v.size());
    for (std::size_t i = 0; i < idx.size();) {
      std::size_t j = i;
      while (j + 1 < idx.size() && v[idx[j + 1]] == v[idx[i]]) ++j;
      for (std::size_t k = i; k <= j; ++k) r[idx[k]] = 0.5 * static_cast<double>(i + j);
      i = j + 1;
    }
    return r;
  };
  const std::vector<double> rx = ranks(x), ry = ranks(y);
  const double mx = Mean(rx), my = Mean(ry);
  double sxy = 0, sxx = 0, syy = 0;
  for (std::size_t i = 0; i < x.size(); ++i) {
    sxy += (rx[i] - mx) * (ry[i] - my), sxx += (rx[i] - mx) * (rx[i] - mx), syy += (ry[i] - my) * (ry[i] - my);
  }
  return sxx > 0 && syy > 0 ? sxy / std::sqrt(sxx * syy) : std::numeric_limits<double>::quiet_NaN();
}

anytime_mcts::CandidateConfig PlannerCandidates() { return {}; }

}  // namespace

nlohmann::json RunModelBench(const ModelBenchOptions& opt) {
  const auto t_start = Clock::now();
  const std::vector<State> states = LoadStates(opt);
  models::RandomStream rng(models::HashKeys(opt.seed, 0xbe4c));
  const models::GraspEvaluator grasps;
  const EnsembleConfig ensemble{opt.ensemble_runs};
  const int published = 32;

  // 1. Accuracy: model against Bullet ensembles on sampled candidate pushes.
  std::vector<double> pos_single, rot_single, pos_chain, rot_chain, z_pos, z_rot, bullet_ms, model_us;
  int tp = 0, fp = 0, fn = 0;
  int pairs = 0, confident_pairs = 0;
  std::vector<std::pair<const State*, sim_hil::WorldState>> grasp_states;
  for (std::size_t si = 0; si < states.size(); ++si) {
    const State& st = states[si];
    sim_hil::ReferenceWorld world(st.scenario);
    const models::PushModel model(st.planar->scene, opt.params);
    auto candidates = std::make_unique<anytime_mcts::CandidateList>();
    anytime_mcts::GenerateCandidates(model, st.planar->state, PlannerCandidates(), nullptr, candidates.get());
    grasp_states.emplace_back(&st, st.start);
    const int want = static_cast<int>(si) < published ? opt.published_pushes_per_scene : opt.generated_pushes_per_scene;
    for (int k = 0; k < want && candidates->size > 0; ++k) {
      const models::Push push = candidates->items[rng.Below(static_cast<std::uint64_t>(candidates->size))].push;
      const PushSample sample = RunPushEnsemble(world, st.start, st.planar, push, ensemble, opt.seed * 100000 + si * 100 + static_cast<std::uint64_t>(k));
      if (k < 2) grasp_states.emplace_back(&st, sample.after);
      models::PlanarState predicted;
      const auto t0 = Clock::now();
      models::PushOutcome out;
      for (int r = 0; r < opt.timing_repeats; ++r) out = model.Predict(st.planar->state, push, &predicted);
      model_us.push_back(std::chrono::duration<double, std::micro>(Clock::now() - t0).count() / opt.timing_repeats);
      bullet_ms.push_back(sample.bullet_ms);
      ++pairs;
      confident_pairs += out.confident() ? 1 : 0;
      // Bullet's moved set: objects moved in most runs.
      std::uint32_t bullet_moved = 0;
      for (int i = 0; i < sample.scene_objects; ++i) {
        if (ObjectStats(sample, i).moved_fraction > 0.5) bullet_moved |= 1u << i;
      }
      tp += std::popcount(bullet_moved & out.moved_mask);
      fp += std::popcount(~bullet_moved & out.moved_mask);
      fn += std::popcount(bullet_moved & ~out.moved_mask);
      const bool chain = std::popcount(bullet_moved) > 1;
      for (int i = 0; i < sample.scene_objects; ++i) {
        if (!(bullet_moved & (1u << i))) continue;
        const ObjectError e = PredictionError(sample, predicted, i);
        const EnsembleStats s = ObjectStats(sample, i);
        (chain ? pos_chain : pos_single).push_back(1000.0 * e.pos_m);
        (chain ? rot_chain : rot_single).push_back(e.rot_rad / kDeg);
        z_pos.push_back(e.pos_m / std::max(s.spread_pos_m, 0.0005));
        z_rot.push_back(e.rot_rad / std::max(s.spread_rot_rad, 0.5 * kDeg));
      }
    }
    if (opt.verbose && (si % 10 == 9 || si + 1 == states.size())) {
      std::printf("  accuracy: %zu/%zu states, %d pairs\n", si + 1, states.size(), pairs);
      std::fflush(stdout);
    }
  }

  // 2. Planner relevance: rank every candidate of a state by the post-push grasp score.
  std::vector<double> rhos, regrets;
  int top1 = 0, ranked = 0;
  for (int r = 0; r < opt.ranking_states && r < static_cast<int>(states.size()); ++r) {
    // Published hard scenes first, then generated ones.
    const State& st = states[static_cast<std::size_t>(r < 22 ? r : published + (r - 22))];
    sim_hil::ReferenceWorld world(st.scenario);
    const models::PushModel model(st.planar->scene, opt.params);
    auto candidates = std::make_unique<anytime_mcts::CandidateList>();
    anytime_mcts::GenerateCandidates(model, st.planar->state, PlannerCandidates(), nullptr, candidates.get());
    if (candidates->size < 3) continue;
    std::vector<double> model_score, bullet_score;
    for (int c = 0; c < candidates->size; ++c) {
      const models::Push& push = candidates->items[static_cast<std::size_t>(c)].push;
      models::PlanarState predicted;
      model.Predict(st.planar->state, push, &predicted);
      model_score.push_back(grasps.Evaluate(st.planar->scene, predicted).score);
      world.Restore(st.start);
      world.Push({push.start_W, push.direction_rad, push.length_m, push.height_m});
      const models::PlanarWorld after = sim_hil::ObservePlanar(world);
      bullet_score.push_back(grasps.Evaluate(after.scene, after.state).score);
    }
    const double best = *std::max_element(bullet_score.begin(), bullet_score.end());
    const double worst = *std::min_element(bullet_score.begin(), bullet_score.end());
    const std::size_t pick = static_cast<std::size_t>(std::max_element(model_score.begin(), model_score.end()) - model_score.begin());
    ++ranked;
    // A pick within Bullet's noise floor (0.05 in score) of the best counts as agreement.
    if (bullet_score[pick] >= best - 0.05) ++top1;
    regrets.push_back(best > worst ? (best - bullet_score[pick]) / (best - worst) : 0.0);
    const double rho = Spearman(model_score, bullet_score);
    if (std::isfinite(rho)) rhos.push_back(rho);
    if (opt.verbose) {
      std::printf("  ranking %-16s %3d candidates  rho %.2f  best %.2f picked %.2f\n", st.name.c_str(), candidates->size,
                  std::isfinite(rho) ? rho : 0.0, best, bullet_score[pick]);
      std::fflush(stdout);
    }
  }

  // 3. Grasp evaluator against executed grasps: the best pose per closing axis in each state.
  int g_pos = 0, g_pos_ok = 0, g_ok = 0, g_ok_found = 0, executed = 0;
  std::vector<std::pair<double, bool>> grasp_clearance_success;  // clearance (-1: infeasible), lifted
  const double threshold = 0.8;
  for (const auto& [st, ws] : grasp_states) {
    sim_hil::ReferenceWorld world(st->scenario);
    world.Restore(ws);
    const models::PlanarWorld planar = sim_hil::ObservePlanar(world);
    const int distinct = grasps.config().num_yaws / 2;
    for (int k = 0; k < std::min(distinct, opt.grasp_yaws_per_state); ++k) {
      const models::Grasp g = grasps.BestForYaw(planar.scene, planar.state,
                                                planar.state.pose(planar.scene.target).yaw_rad + models::kPi * k / distinct);
      world.Restore(ws);
      const sim_hil::GraspReport report = world.Grasp({g.pose_W.Translation(), g.pose_W.yaw_rad, g.opening_m});
      ++executed;
      const bool sure = g.score >= threshold;
      if (sure) ++g_pos, g_pos_ok += report.success ? 1 : 0;
      if (report.success) ++g_ok, g_ok_found += sure ? 1 : 0;
      grasp_clearance_success.emplace_back(g.score > 0.0 ? g.clearance_m : -1.0, report.success);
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

  // 4. Runtime by scene size: model per push against Bullet on the same pushes.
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
          world.Push({push.start_W, push.direction_rad, push.length_m, push.height_m});
          ms.push_back(std::chrono::duration<double, std::milli>(Clock::now() - t1).count());
        }
      }
    }
    const std::string key = std::to_string(size) + "obj";
    timing[key] = {{"pushes", us.size()}, {"us_p50", Median(us)}, {"us_p99", Percentile(us, 99)},
                   {"bullet_ms_median", Median(ms)}, {"bullet_samples", ms.size()}};
    if (size == 10) us_p50_10 = Median(us);
    if (opt.verbose) std::printf("  timing %2d objects: %.2f us p50, %.2f us p99 (Bullet %.1f ms)\n", size, Median(us), Percentile(us, 99), Median(ms));
  }

  const double precision = g_pos > 0 ? static_cast<double>(g_pos_ok) / g_pos : std::numeric_limits<double>::quiet_NaN();
  const double recall = g_ok > 0 ? static_cast<double>(g_ok_found) / g_ok : std::numeric_limits<double>::quiet_NaN();
  const double f1 = tp > 0 ? 2.0 * tp / (2.0 * tp + fp + fn) : 0.0;
  nlohmann::json j = {
      {"params", opt.params_source},
      {"pairs", pairs},
      {"states", states.size()},
      {"ensemble_runs", opt.ensemble_runs},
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
