#include "foresight/anytime_mcts/planner.hpp"

#include "alloc_counter.hpp"
#include "planar_worlds.hpp"

#include <gtest/gtest.h>

#include <sched.h>

#include <atomic>
#include <chrono>
#include <future>
#include <thread>

namespace foresight::anytime_mcts {
namespace {

using models::ShapeClass;

using foresight::testing::MakeWorld;

// A push's identity for comparing plans.
std::array<double, 4> ActionKeyOf(const models::Push& p) {
  return {p.start_W.x(), p.start_W.y(), p.direction_rad, p.length_m};
}

// The target cube boxed in by cubes on both y sides and a rect on its +x side; its -x side is
// open, so one push of a neighbour frees one closing axis.
models::PlanarWorld Blocked() {
  return MakeWorld({{ShapeClass::kCube, 0.5, 0.0, 0.0},
                    {ShapeClass::kCube, 0.5, 0.047, 0.0},
                    {ShapeClass::kCube, 0.5, -0.047, 0.0},
                    {ShapeClass::kRect, 0.547, 0.0, 0.0}});
}

std::vector<ParamParticle> Particles() { return {{models::DefaultPushParams(), 1.0}}; }

PlannerConfig Config(int threads = 1) {
  PlannerConfig c;
  c.threads = threads;
  c.memory_bytes = 8u << 20;
  return c;
}

TEST(MctsPlanner, FindsThePushThatFreesABlockedTarget) {
  const models::PlanarWorld w = Blocked();
  const models::GraspEvaluator grasps;
  ASSERT_LT(grasps.Evaluate(w.scene, w.state).score, 0.8);
  MctsPlanner planner(Config(), Particles());
  Budget budget;
  budget.iterations = 2000;
  const Plan plan = planner.Plan(w, budget);
  ASSERT_EQ(plan.kind, Plan::Kind::kPush);
  ASSERT_GE(plan.num_pushes, 1);
  EXPECT_GE(plan.expected_value, 0.8 * 0.8 - 1e-9);
  // Under the planner's own model the first push frees the target.
  const models::PushModel model(w.scene, models::DefaultPushParams());
  models::PlanarState after;
  model.Predict(w.state, plan.pushes[0], &after);
  EXPECT_GE(grasps.Evaluate(w.scene, after).score, 0.8);
  // The runners-up: other first pushes, each once, none of them the chosen one.
  ASSERT_GT(plan.num_alternatives, 0);
  for (int a = 0; a < plan.num_alternatives; ++a) {
    EXPECT_NE(ActionKeyOf(plan.alternatives[a]), ActionKeyOf(plan.pushes[0])) << a;
    for (int b = 0; b < a; ++b)
      EXPECT_NE(ActionKeyOf(plan.alternatives[a]), ActionKeyOf(plan.alternatives[b])) << a << b;
  }
}

TEST(MctsPlanner, GraspsNowWhenTheTargetIsFree) {
  const models::PlanarWorld w = MakeWorld({{ShapeClass::kCube, 0.5, 0.0, 0.0}, {ShapeClass::kRect, 0.6, 0.1, 0.0}});
  MctsPlanner planner(Config(), Particles());
  Budget budget;
  budget.time_ms = 50.0;
  const Plan plan = planner.Plan(w, budget);
  EXPECT_EQ(plan.kind, Plan::Kind::kGraspNow);
  EXPECT_DOUBLE_EQ(plan.grasp.score, 1.0);
  EXPECT_EQ(plan.stats.iterations, 0);
}

// A clock that moves only when read: each Now() call advances it by a fixed step, so a search's
// use of the time is the same on any machine and under any load.
class SteppingClock final : public TimeSource {
 public:
  explicit SteppingClock(std::chrono::nanoseconds step) : step_(step) {}
  std::chrono::steady_clock::time_point Now() const override {
    return std::chrono::steady_clock::time_point(step_ * ticks_.fetch_add(1, std::memory_order_relaxed));
  }
  std::int64_t ticks() const { return ticks_.load(); }

 private:
  std::chrono::nanoseconds step_;
  mutable std::atomic<std::int64_t> ticks_{1};
};

TEST(MctsPlanner, OneMillisecondBudgetReturnsAValidPlanWithinItInVirtualTime) {
  const models::PlanarWorld w = Blocked();
  MctsPlanner planner(Config(2), Particles());
  const SteppingClock clock(std::chrono::microseconds(5));
  Budget budget;
  budget.time_ms = 1.0;
  budget.clock = &clock;
  const Plan plan = planner.Plan(w, budget);
  ASSERT_EQ(plan.kind, Plan::Kind::kPush);
  ASSERT_GE(plan.num_pushes, 1);
  EXPECT_TRUE(w.scene.workspace.Contains(plan.pushes[0].start_W));
  EXPECT_GT(plan.pushes[0].length_m, 0.0);
  // The search ran on the budget's clock, stopped in time, and did some work before it.
  EXPECT_LE(plan.stats.time_used_ms, 1.0);
  EXPECT_GT(plan.stats.time_used_ms, 0.5);
  EXPECT_GT(plan.stats.iterations, 0);
}

TEST(MctsPlanner, StopsWhenAskedFromAnotherThread) {
  const models::PlanarWorld w = Blocked();
  PlannerConfig cfg = Config(2);
  cfg.stop_when_solved = false;
  MctsPlanner planner(cfg, Particles());
  Budget budget;
  budget.iterations = std::int64_t{1} << 40;  // never reached: only Stop() ends this search
  auto result = std::async(std::launch::async, [&] { return planner.Plan(w, budget); });
  // Let the search get going (setting up the trees takes a while under ThreadSanitizer); Plan()
  // clears a stop that arrives before it has started, so keep asking until it returns.
  std::this_thread::sleep_for(std::chrono::seconds(1));
  const auto give_up = std::chrono::steady_clock::now() + std::chrono::seconds(30);
  while (result.wait_for(std::chrono::milliseconds(10)) != std::future_status::ready &&
         std::chrono::steady_clock::now() < give_up) {
    planner.Stop();
  }
  ASSERT_EQ(result.wait_for(std::chrono::seconds(0)), std::future_status::ready);
  const Plan plan = result.get();
  EXPECT_EQ(plan.kind, Plan::Kind::kPush);
  EXPECT_GT(plan.stats.iterations, 0);
}

Plan RunDeterministic(int threads, ParallelMode mode, const std::vector<int>& worker_cpus = {},
                      WorkerAffinity* affinity = nullptr) {
  PlannerConfig cfg = Config(threads);
  cfg.mode = mode;
  cfg.seed = 7;
  cfg.stop_when_solved = false;
  cfg.worker_cpus = worker_cpus;
  MctsPlanner planner(cfg, Particles());
  if (affinity != nullptr) *affinity = planner.worker_affinity();
  Budget budget;
  budget.iterations = 300;
  return planner.Plan(Blocked(), budget);
}

void ExpectSamePlan(const Plan& a, const Plan& b) {
  ASSERT_EQ(a.num_pushes, b.num_pushes);
  for (int i = 0; i < a.num_pushes; ++i) {
    EXPECT_EQ(a.pushes[static_cast<std::size_t>(i)].start_W, b.pushes[static_cast<std::size_t>(i)].start_W);
    EXPECT_EQ(a.pushes[static_cast<std::size_t>(i)].direction_rad, b.pushes[static_cast<std::size_t>(i)].direction_rad);
    EXPECT_EQ(a.pushes[static_cast<std::size_t>(i)].length_m, b.pushes[static_cast<std::size_t>(i)].length_m);
  }
  EXPECT_EQ(a.expected_value, b.expected_value);
  EXPECT_EQ(a.stats.iterations, b.stats.iterations);
  EXPECT_EQ(a.stats.model_calls, b.stats.model_calls);
  EXPECT_EQ(a.stats.nodes, b.stats.nodes);
}

TEST(MctsPlanner, OneThreadIsDeterministic) {
  ExpectSamePlan(RunDeterministic(1, ParallelMode::kRootParallel), RunDeterministic(1, ParallelMode::kRootParallel));
}

TEST(MctsPlanner, RootParallelWithAnIterationBudgetIsDeterministic) {
  const Plan a = RunDeterministic(2, ParallelMode::kRootParallel);
  ExpectSamePlan(a, RunDeterministic(2, ParallelMode::kRootParallel));
  EXPECT_EQ(a.stats.per_thread_iterations[0], 300);
  EXPECT_EQ(a.stats.per_thread_iterations[1], 300);
}

TEST(MctsPlanner, ADecisionWithAnIterationBudgetReplaysFromItsPerThreadCountsOnAnyNumberOfThreads) {
  // Two threads that stop when one finds a sure push: where the other stops depends on timing.
  // Given each thread's count, a fresh planner makes the same plan again.
  PlannerConfig cfg = Config(2);
  cfg.seed = 11;
  ASSERT_TRUE(cfg.stop_when_solved);
  Budget budget;
  budget.iterations = 3000;
  const Plan recorded = MctsPlanner(cfg, Particles()).Plan(Blocked(), budget);
  ASSERT_GT(recorded.stats.per_thread_iterations[0] + recorded.stats.per_thread_iterations[1], 0);
  Budget replay = budget;
  replay.thread_iterations = recorded.stats.per_thread_iterations;
  for (int again = 0; again < 3; ++again) {
    const Plan plan = MctsPlanner(cfg, Particles()).Plan(Blocked(), replay);
    ExpectSamePlan(recorded, plan);
    EXPECT_EQ(plan.stats.per_thread_iterations, recorded.stats.per_thread_iterations);
    ASSERT_EQ(plan.num_alternatives, recorded.num_alternatives);
    for (int a = 0; a < recorded.num_alternatives; ++a) {
      EXPECT_EQ(ActionKeyOf(plan.alternatives[static_cast<std::size_t>(a)]),
                ActionKeyOf(recorded.alternatives[static_cast<std::size_t>(a)]));
    }
  }
}

TEST(MctsPlanner, WorkersGivenACpuSetRunOffTheCyclesCpuAndFindTheSamePlan) {
  cpu_set_t set;
  CPU_ZERO(&set);
  ASSERT_EQ(sched_getaffinity(0, sizeof set, &set), 0);
  std::vector<int> allowed;
  for (int c = 0; c < CPU_SETSIZE; ++c) {
    if (CPU_ISSET(c, &set)) allowed.push_back(c);
  }
  if (allowed.size() < 2) GTEST_SKIP() << "a single CPU: there is no other CPU to keep the workers on";
  // The cycle's CPU: the first this process may use; the worker gets every other one.
  const std::vector<int> others(allowed.begin() + 1, allowed.end());
  WorkerAffinity affinity;
  const Plan pinned = RunDeterministic(2, ParallelMode::kRootParallel, others, &affinity);
  EXPECT_EQ(affinity.pinned, 1);
  EXPECT_EQ(affinity.effective, others);  // read inside the worker thread
  EXPECT_TRUE(affinity.warning.empty()) << affinity.warning;
  ExpectSamePlan(pinned, RunDeterministic(2, ParallelMode::kRootParallel));
}

TEST(MctsPlanner, SharedTreeSearchesWithTwoThreads) {
  PlannerConfig cfg = Config(2);
  cfg.mode = ParallelMode::kSharedTree;
  cfg.stop_when_solved = false;
  MctsPlanner planner(cfg, Particles());
  Budget budget;
  budget.iterations = 400;
  const Plan plan = planner.Plan(Blocked(), budget);
  EXPECT_EQ(plan.kind, Plan::Kind::kPush);
  EXPECT_EQ(plan.stats.per_thread_iterations[0] + plan.stats.per_thread_iterations[1], 400);
  EXPECT_GE(plan.expected_value, 0.8 * 0.8 - 1e-9);
}

// Plans Blocked() twice with an iteration budget; the second, warmed-up search is counted on
// every thread (malloc and new alike).
Plan PlanWarm(const PlannerConfig& cfg, std::int64_t iterations, std::uint64_t* allocations) {
  const models::PlanarWorld w = Blocked();
  MctsPlanner planner(cfg, Particles());
  Budget budget;
  budget.iterations = iterations;
  planner.Plan(w, budget);
  const testing::ProcessAllocationGuard guard;
  Plan plan = planner.Plan(w, budget);
  *allocations = guard.count();
  return plan;
}

TEST(MctsPlanner, SearchAllocatesNothingAfterWarmUp) {
  PlannerConfig cfg = Config(1);
  cfg.stop_when_solved = false;
  std::uint64_t allocations = 1;
  const Plan plan = PlanWarm(cfg, 200, &allocations);
  EXPECT_EQ(allocations, 0u);
  EXPECT_EQ(plan.stats.iterations, 200);
}

TEST(MctsPlanner, TwoThreadSearchAllocatesNothingAfterWarmUp) {
  PlannerConfig cfg = Config(2);
  cfg.stop_when_solved = false;
  std::uint64_t allocations = 1;
  const Plan plan = PlanWarm(cfg, 200, &allocations);
  EXPECT_EQ(allocations, 0u);
  EXPECT_EQ(plan.stats.per_thread_iterations[1], 200);
}

TEST(MctsPlanner, SolvedSearchAndItsPolishAllocateNothing) {
  std::uint64_t allocations = 1;
  const Plan plan = PlanWarm(Config(1), 2000, &allocations);
  EXPECT_EQ(allocations, 0u);
  EXPECT_LT(plan.stats.iterations, 2000);  // stopped on the first sure push, then polished
}

// The grasp score of the target after a push under the nominal model, with sure clearance sure_m.
double ScoreAfter(const models::PlanarWorld& w, const models::Push& push, double sure_m) {
  models::GraspConfig g;
  g.sure_clearance_m = sure_m;
  const models::PushModel model(w.scene, models::DefaultPushParams());
  models::PlanarState after;
  model.Predict(w.state, push, &after);
  return models::GraspEvaluator(g).Evaluate(w.scene, after).score;
}

TEST(MctsPlanner, OfTheSureFirstPushesTakesTheOneLeavingTheMostRoom) {
  const models::PlanarWorld w = Blocked();
  Budget budget;
  budget.iterations = 2000;
  PlannerConfig first_found = Config();
  first_found.polish_clearance_m = 0.0;
  const Plan a = MctsPlanner(first_found, Particles()).Plan(w, budget);
  const Plan b = MctsPlanner(Config(), Particles()).Plan(w, budget);
  ASSERT_EQ(a.kind, Plan::Kind::kPush);
  ASSERT_EQ(b.kind, Plan::Kind::kPush);
  const double sure = Config().search_grasp.sure_clearance_m, wide = Config().polish_clearance_m;
  // Both free the target surely under the search's strict score; the polished one leaves more room.
  EXPECT_DOUBLE_EQ(ScoreAfter(w, a.pushes[0], sure), 1.0);
  EXPECT_DOUBLE_EQ(ScoreAfter(w, b.pushes[0], sure), 1.0);
  EXPECT_GT(ScoreAfter(w, b.pushes[0], wide), ScoreAfter(w, a.pushes[0], wide));
  EXPECT_EQ(b.num_pushes, 1);
  EXPECT_GT(b.stats.model_calls, a.stats.model_calls);
}

TEST(MctsPlanner, NodeCapStopsExpansionWithoutFailing) {
  PlannerConfig cfg = Config(1);
  cfg.memory_bytes = 64u << 10;  // a few dozen nodes
  cfg.stop_when_solved = false;
  MctsPlanner planner(cfg, Particles());
  Budget budget;
  budget.iterations = 5000;
  const Plan plan = planner.Plan(Blocked(), budget);
  EXPECT_TRUE(plan.stats.node_cap_reached);
  EXPECT_LE(plan.stats.nodes, planner.node_capacity());
  EXPECT_EQ(plan.kind, Plan::Kind::kPush);
  EXPECT_GE(plan.num_pushes, 1);
}

TEST(MctsPlanner, RejectsAnEmptyBudget) {
  MctsPlanner planner(Config(), Particles());
  EXPECT_THROW(planner.Plan(Blocked(), Budget{}), std::invalid_argument);
}

// Every candidate greedy considers, scored as it scores them: the best post-push grasp.
std::vector<models::Grasp> ScoreEveryCandidate(const models::PlanarWorld& w, const PlannerConfig& config,
                                               CandidateList* candidates) {
  const models::PushModel model(w.scene, models::DefaultPushParams());
  const models::GraspEvaluator grasps(config.grasp);
  GenerateCandidates(model, w.state, config.candidates, nullptr, candidates);
  std::vector<models::Grasp> scores;
  for (int c = 0; c < candidates->size; ++c) {
    models::PlanarState after;
    model.Predict(w.state, candidates->items[static_cast<std::size_t>(c)].push, &after);
    scores.push_back(grasps.Evaluate(w.scene, after));
  }
  return scores;
}

TEST(GreedyPlanner, EvaluatesEveryCandidateOnEveryObjectAndTakesTheBest) {
  const models::PlanarWorld w = Blocked();
  const PlannerConfig config = GreedyConfig(2);
  auto candidates = std::make_unique<CandidateList>();
  const std::vector<models::Grasp> scores = ScoreEveryCandidate(w, config, candidates.get());
  // Best: the highest score, then the most clearance; the first such candidate.
  std::size_t best = 0;
  for (std::size_t c = 1; c < scores.size(); ++c) {
    if (scores[c].score > scores[best].score ||
        (scores[c].score == scores[best].score && scores[c].clearance_m > scores[best].clearance_m)) {
      best = c;
    }
  }
  GreedyPlanner greedy(config, models::DefaultPushParams());
  // A budget of one millisecond on a clock that jumps a second per reading does not cut it short.
  const SteppingClock clock(std::chrono::seconds(1));
  Budget budget;
  budget.time_ms = 1.0;
  budget.clock = &clock;
  const Plan plan = greedy.Plan(w, budget);
  ASSERT_EQ(plan.kind, Plan::Kind::kPush);
  EXPECT_EQ(plan.stats.model_calls, candidates->size);
  EXPECT_EQ(plan.stats.threads, 2);
  EXPECT_GT(plan.stats.per_thread_iterations[1], 0);
  EXPECT_EQ(ActionKeyOf(plan.pushes[0]), ActionKeyOf(candidates->items[best].push));
  EXPECT_DOUBLE_EQ(plan.expected_value, config.discount * scores[best].score);
  // The alternatives are the next candidates in the same order.
  std::vector<std::size_t> order(scores.size());
  for (std::size_t c = 0; c < order.size(); ++c) order[c] = c;
  std::stable_sort(order.begin(), order.end(), [&](std::size_t a, std::size_t b) {
    return scores[a].score != scores[b].score ? scores[a].score > scores[b].score
                                              : scores[a].clearance_m > scores[b].clearance_m;
  });
  ASSERT_EQ(order[0], best);
  ASSERT_EQ(plan.num_alternatives, kMaxAlternatives);
  for (int a = 0; a < kMaxAlternatives; ++a) {
    EXPECT_EQ(ActionKeyOf(plan.alternatives[a]), ActionKeyOf(candidates->items[order[a + 1]].push)) << a;
  }
  // Candidates on every object, a far one too, not only those near the target.
  const models::PlanarWorld with_far = MakeWorld({{ShapeClass::kCube, 0.5, 0.0, 0.0},
                                                  {ShapeClass::kCube, 0.5, 0.047, 0.0},
                                                  {ShapeClass::kCube, 0.5, -0.047, 0.0},
                                                  {ShapeClass::kRect, 0.547, 0.0, 0.0},
                                                  {ShapeClass::kCube, 0.33, 0.17, 0.0}});
  PlannerConfig near = config;
  near.candidates.target_only_pushes = true;
  auto all = std::make_unique<CandidateList>(), near_only = std::make_unique<CandidateList>();
  ScoreEveryCandidate(with_far, config, all.get());
  ScoreEveryCandidate(with_far, near, near_only.get());
  EXPECT_GT(all->size, near_only->size);
  EXPECT_EQ(greedy.Plan(with_far, budget).stats.model_calls, all->size);
  // One thread chooses the same push.
  GreedyPlanner one(GreedyConfig(1), models::DefaultPushParams());
  EXPECT_EQ(ActionKeyOf(one.Plan(w, budget).pushes[0]), ActionKeyOf(plan.pushes[0]));
}

TEST(GreedyPlanner, AModelCallBudgetCutsItShort) {
  GreedyPlanner greedy(GreedyConfig(2), models::DefaultPushParams());
  Budget budget;
  budget.model_calls = 5;
  EXPECT_EQ(greedy.Plan(Blocked(), budget).stats.model_calls, 5);
}

TEST(GraspOnlyPlanner, GraspsTheBestGraspWhereTheOthersWouldPush) {
  const models::PlanarWorld w = Blocked();
  const models::Grasp best = models::GraspEvaluator().Evaluate(w.scene, w.state);
  ASSERT_LT(best.score, 0.8);
  Budget budget;
  budget.iterations = 200;
  ASSERT_EQ(MctsPlanner(Config(), Particles()).Plan(w, budget).kind, Plan::Kind::kPush);
  ASSERT_EQ(GreedyPlanner(GreedyConfig(1), models::DefaultPushParams()).Plan(w, budget).kind, Plan::Kind::kPush);
  GraspOnlyPlanner planner;
  const Plan plan = planner.Plan(w, budget);
  EXPECT_EQ(plan.kind, Plan::Kind::kGraspNow);
  EXPECT_EQ(plan.num_pushes, 0);
  // The evaluator's own best grasp of the target, not a default-constructed one.
  EXPECT_EQ(plan.grasp.pose_W.x_m, best.pose_W.x_m);
  EXPECT_EQ(plan.grasp.pose_W.y_m, best.pose_W.y_m);
  EXPECT_EQ(plan.grasp.pose_W.yaw_rad, best.pose_W.yaw_rad);
  EXPECT_EQ(plan.grasp.opening_m, best.opening_m);
  EXPECT_NEAR(plan.grasp.pose_W.x_m, 0.5, 0.02);
}

}  // namespace
}  // namespace foresight::anytime_mcts
