// The anytime push planner: Monte Carlo tree search over push sequences with the reduced-order
// push model, reward = the grasp evaluator's score, returning the best plan within a budget.
//
// Data during a search (KataGo-style banner):
//  - constant: the PlanarScene, the PushModel(s) and GraspEvaluator configured at the call, the
//    configuration;
//  - owned by the planner, mutated by the search: the node, state and candidate arenas (one per
//    tree), reset in O(1) at each call; the thread pool;
//  - safe from another thread while a search runs: Stop() only.
//
// Tree semantics: a node holds the planar state its push led to (closed loop), its grasp score
// and statistics of sample-wise max backups R(s) = max(grasp(s), discount * R(child)). A node is
// terminal when its grasp score reaches the grasp threshold, the target left the workspace, or at
// the maximum depth. Children are the node's candidate pushes in heuristic order, admitted by
// progressive widening (ceil(k * N^alpha)); UCT selects among admitted ones. The model being
// deterministic, the plan is the push whose subtree holds the best return found.
//
// Parallelism: root-parallel (independent trees, each its own arena and random stream for the
// candidate order, merged by action) or one shared tree (atomic statistics, expansion claimed by
// compare-and-swap, virtual loss held by a scope guard). No heap allocation during a search.
#pragma once

#include "foresight/anytime_mcts/candidates.hpp"
#include "foresight/anytime_mcts/thread_pool.hpp"
#include "foresight/models/grasp_evaluator.hpp"
#include "foresight/models/push_model.hpp"

#include <atomic>
#include <chrono>
#include <cstdint>
#include <memory>
#include <optional>
#include <vector>

namespace foresight::anytime_mcts {

enum class ParallelMode : std::uint8_t { kRootParallel, kSharedTree };

// Model parameters as weighted particles (uncertainty about friction); each expansion samples
// one. A single particle of weight 1 is the deterministic model.
struct ParamParticle {
  models::PushParams params;
  double weight = 1.0;
};

struct PlannerConfig {
  int threads = 1;
  // The CPUs the worker threads (all but the caller's) are pinned to, best effort (ThreadPool);
  // empty: any CPU. Where a search runs does not change what it finds.
  std::vector<int> worker_cpus;
  ParallelMode mode = ParallelMode::kRootParallel;
  int max_depth = 4;
  double discount = 0.8;
  double grasp_threshold = 0.8;
  double ucb_c = 0.42;      // exploration constant (sqrt(2) in the published configuration)
  double widening_k = 2.0;  // admitted children: ceil(k * N^alpha)
  double widening_alpha = 0.5;
  // At the root every candidate is kept; widening there is faster than below (k = 1, alpha = 1
  // would try every single push, as the greedy baseline does, before deepening: too slow in dense
  // scenes, where the good plans need two pushes).
  double root_widening_k = 2.0;
  double root_widening_alpha = 0.5;
  int max_children = 32;                  // candidates kept per node below the root
  double order_jitter = 0.3;              // per-tree random jitter of the heuristic (root-parallel)
  std::size_t memory_bytes = 256u << 20;  // all trees together
  double safety_margin_ms = 0.3;          // the search stops this long before the deadline
  // A state whose target centre is closer than this to the workspace edge counts as a lost target
  // (value 0): pushes overshoot the model, and off the workspace the episode is lost.
  double target_edge_margin_m = 0.05;
  // Robust rewards for the first push: its grasp score is the mean over this many predictions
  // from start poses perturbed by robust_sigma (the nominal one included). The reference world is
  // chaotic: a push whose outcome flips under a millimetre of pose error is a poor bet, but one
  // that frees the target in most outcomes beats a second push (vft-hard, 5 trials per scene:
  // 2.49 actions with the worst of 3, 2.44 with the mean of 4).
  int robust_samples = 4;
  double robust_position_sigma_m = 0.002;
  double robust_yaw_sigma_rad = 0.035;
  // Every other perturbed prediction also uses this pusher-object friction (0: never): whether a
  // pushed object slides along the fingers or is carried along is what the fitted model (0.05)
  // gets wrong most often in clutter (vft-simple: 2.19 -> 2.11 actions with 0.3, 10 trials).
  double robust_pusher_friction = 0.3;
  // Stop as soon as a single push reaches a grasp score of 1: no plan can then do better.
  bool stop_when_solved = true;
  // Then rank every first push again by its robust grasp score with this sure clearance, and take
  // the one leaving the most room (0: keep the first sure push found). The model is off by
  // centimetres in chains: of the pushes that all "surely" free the target the roomiest is the
  // best bet (vft-simple: 2.11 -> 2.02 actions, 10 trials).
  double polish_clearance_m = 0.045;
  std::uint64_t seed = 0;
  CandidateConfig candidates{};
  models::PushModelConfig model{};
  models::GraspConfig grasp{};  // decides "grasp now" at the root
  // Rewards inside the search: stricter than the decision, so that plans leave room for the
  // model's error (a push predicted to just free the target often does not in the world).
  models::GraspConfig search_grasp = StrictGrasp();

  static models::GraspConfig StrictGrasp() {
    models::GraspConfig g;
    g.sure_clearance_m = g.narrow_below_clearance_m = 0.012;
    return g;
  }
};

// The clock a search measures Budget::time_ms on: the steady clock, or one a test or a lockstep
// simulation supplies. Now() is called from every search thread: thread-safe, allocation-free.
class TimeSource {
 public:
  virtual ~TimeSource() = default;
  virtual std::chrono::steady_clock::time_point Now() const = 0;
};

inline constexpr int kMaxPlanDepth = 8;
inline constexpr int kMaxAlternatives = 4;
inline constexpr int kMaxThreads = 64;

// What may stop the search: any set limit (at least one must be set).
struct Budget {
  std::optional<double> time_ms;           // from the call, on `clock`
  std::optional<std::int64_t> iterations;  // per tree in root-parallel mode, total in shared mode
  std::optional<std::int64_t> model_calls;
  const TimeSource* clock = nullptr;  // null: std::chrono::steady_clock; must outlive Plan()
  // Replay of a decision made with an iteration budget: search thread t runs exactly this many
  // iterations (the recorded PlanStats::per_thread_iterations), whatever the others find, and
  // every other limit is ignored. Root-parallel MCTS then makes the recorded plan again bit for
  // bit even when a sure push stopped the threads at different points; a search cut short by the
  // clock is not reproduced this way (its last playout and its polish depended on the time).
  std::optional<std::array<std::int64_t, kMaxThreads>> thread_iterations;
};

struct PlanStats {
  std::int64_t iterations = 0;
  std::int64_t model_calls = 0;
  std::int64_t nodes = 0;
  int depth_reached = 0;
  double time_used_ms = 0.0;
  int threads = 1;
  std::array<std::int64_t, kMaxThreads> per_thread_iterations{};
  std::array<std::int64_t, kMaxThreads> per_thread_search_ns{};  // each worker's time in the search (steady clock)
  bool node_cap_reached = false;
  bool used_fallback = false;  // the search never beat the heuristic fallback
};

struct Plan {
  enum class Kind : std::uint8_t { kGraspNow, kPush };
  Kind kind = Kind::kGraspNow;
  models::Grasp grasp;                               // kGraspNow: pose and score
  std::array<models::Push, kMaxPlanDepth> pushes{};  // kPush: the first push and its continuation
  int num_pushes = 0;
  double expected_value = 0.0;  // discounted grasp score the plan expects
  // The heuristic first push, known before the search began (the first root candidate in
  // heuristic order): what a caller runs instead when the plan came back too late to use.
  models::Push fallback_push;
  bool has_fallback = false;
  // The other first pushes the planner rated next, best first (the chosen one excluded): what
  // a caller runs instead when the chosen push is refused, e.g. by the safety checks.
  std::array<models::Push, kMaxAlternatives> alternatives{};
  int num_alternatives = 0;
  PlanStats stats;
};

// A planner behind the common interface (MCTS and the baselines).
class PushPlanner {
 public:
  virtual ~PushPlanner() = default;
  // Always returns a valid plan; the clock starts at the call. Throws std::invalid_argument on an
  // empty budget or a scene the model cannot take.
  virtual anytime_mcts::Plan Plan(const models::PlanarWorld& world, const Budget& budget) = 0;
  // Asks a running Plan() to return as soon as it can; safe from any thread.
  virtual void Stop() = 0;
  // Where its worker threads run (PlannerConfig::worker_cpus); none for a planner without any.
  virtual WorkerAffinity worker_affinity() const { return {}; }
};

class MctsPlanner final : public PushPlanner {
 public:
  MctsPlanner(const PlannerConfig& config, std::vector<ParamParticle> particles);
  ~MctsPlanner() override;

  anytime_mcts::Plan Plan(const models::PlanarWorld& world, const Budget& budget) override;
  void Stop() override { stop_.store(true, std::memory_order_relaxed); }
  WorkerAffinity worker_affinity() const override { return pool_.affinity(); }

  const PlannerConfig& config() const { return config_; }
  // Node capacity of each tree (from the memory bound).
  std::int64_t node_capacity() const;

  struct Tree;

 private:
  PlannerConfig config_;
  std::vector<ParamParticle> particles_;
  std::vector<double> particle_cdf_;
  std::vector<std::unique_ptr<models::PushModel>> models_;         // one per particle
  std::vector<std::unique_ptr<models::PushModel>> robust_models_;  // per particle, robust friction
  models::GraspEvaluator grasps_, search_grasps_, polish_grasps_;
  ThreadPool pool_;
  std::vector<std::unique_ptr<Tree>> trees_;
  std::atomic<bool> stop_{false};
};

// Grasps at once, whatever the score (the published grasp-only baseline).
class GraspOnlyPlanner final : public PushPlanner {
 public:
  explicit GraspOnlyPlanner(const models::GraspConfig& grasp = {});
  anytime_mcts::Plan Plan(const models::PlanarWorld& world, const Budget& budget) override;
  void Stop() override {}

 private:
  models::GraspEvaluator grasps_;
};

// The published DIPN baseline: grasp now when the current score reaches the threshold, else
// simulate every candidate push once (config.threads share them) and take the best post-push
// grasp score; of equal scores the one whose best grasp comes closest to fitting (most clearance),
// then the first generated. It evaluates every candidate whatever the budget says: only Stop() or
// Budget::model_calls cut it short, and PlanStats::time_used_ms reports what it took.
class GreedyPlanner final : public PushPlanner {
 public:
  GreedyPlanner(const PlannerConfig& config, const models::PushParams& params);
  anytime_mcts::Plan Plan(const models::PlanarWorld& world, const Budget& budget) override;
  void Stop() override { stop_.store(true, std::memory_order_relaxed); }
  WorkerAffinity worker_affinity() const override { return pool_.affinity(); }

 private:
  PlannerConfig config_;
  models::PushModel model_;
  models::GraspEvaluator grasps_;
  std::unique_ptr<CandidateList> candidates_;
  ThreadPool pool_;
  std::atomic<bool> stop_{false};
};

// The greedy baseline as published: candidate pushes on every object, not only near the target.
PlannerConfig GreedyConfig(int threads);

// The published VFT configuration: 150 iterations, depth 4, UCT constant sqrt(2), discount 0.8,
// one thread, no deadline.
PlannerConfig Vft150Config();
inline constexpr std::int64_t kVft150Iterations = 150;

}  // namespace foresight::anytime_mcts
