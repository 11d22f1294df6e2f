#include "foresight/anytime_mcts/planner.hpp"

#include "foresight/models/random.hpp"

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstring>
#include <limits>
#include <stdexcept>

namespace foresight::anytime_mcts {
namespace {

using Clock = std::chrono::steady_clock;

// The budget's clock, or the steady clock.
Clock::time_point Now(const TimeSource* clock) { return clock != nullptr ? clock->Now() : Clock::now(); }
constexpr double kFixedPoint = 4294967296.0;  // value sums in 32.32 fixed point (order-independent)
constexpr std::uint64_t kPurposeOrder = 1, kPurposeParticle = 2, kPurposeRobust = 3;

struct alignas(64) Node {
  std::atomic<std::int32_t> visits{0};
  std::atomic<std::int32_t> virtual_loss{0};
  std::atomic<std::int64_t> value_fp{0};
  std::atomic<std::int64_t> best_fp{0};   // the best return seen through this node
  std::atomic<std::int32_t> admitted{0};  // children claimed (a prefix of the slots)
  std::atomic<std::uint8_t> expand{0};    // 0 not expanded, 1 being expanded, 2 expanded
  std::atomic<std::uint8_t> ready{0};     // state, grasp and terminal are written
  std::uint8_t depth = 0;
  std::uint8_t terminal = 0;
  float grasp = 0.0f;
  std::int32_t parent = -1;
  std::int32_t first_child = -1;  // children occupy [first_child, first_child + num_children)
  std::int32_t num_children = 0;
  std::int32_t candidate = -1;  // this node's push in the candidate arena (-1: root)
  std::int32_t state = -1;      // in the state arena

  // The arena index of child i (0 <= i < num_children), widened before the sum.
  std::size_t ChildIndex(std::int32_t i) const {
    return static_cast<std::size_t>(first_child) + static_cast<std::size_t>(i);
  }

  void Init(std::int32_t parent_index, std::uint8_t node_depth, std::int32_t candidate_index) {
    visits.store(0, std::memory_order_relaxed);
    virtual_loss.store(0, std::memory_order_relaxed);
    value_fp.store(0, std::memory_order_relaxed);
    best_fp.store(0, std::memory_order_relaxed);
    admitted.store(0, std::memory_order_relaxed);
    expand.store(0, std::memory_order_relaxed);
    ready.store(0, std::memory_order_relaxed);
    depth = node_depth;
    terminal = 0;
    grasp = 0.0f;
    parent = parent_index;
    first_child = -1;
    num_children = 0;
    candidate = candidate_index;
    state = -1;
  }
};

// Holds one virtual loss on a node for the life of an iteration.
class VirtualLoss {
 public:
  VirtualLoss() = default;
  VirtualLoss(const VirtualLoss&) = delete;
  VirtualLoss& operator=(const VirtualLoss&) = delete;
  void Hold(Node* node) {
    node_ = node;
    node_->virtual_loss.fetch_add(1, std::memory_order_relaxed);
  }
  ~VirtualLoss() {
    if (node_ != nullptr) node_->virtual_loss.fetch_sub(1, std::memory_order_relaxed);
  }

 private:
  Node* node_ = nullptr;
};

// 1/n and 1/sqrt(n) for the visit counts UCT sees most: a division and a square root per child
// were most of a search's time at a root with hundreds of admitted children.
struct VisitTables {
  static constexpr int kSize = 8192;
  std::array<double, kSize> inv{}, inv_sqrt{};
  VisitTables() {
    for (int n = 1; n < kSize; ++n)
      inv[static_cast<std::size_t>(n)] = 1.0 / n, inv_sqrt[static_cast<std::size_t>(n)] = 1.0 / std::sqrt(n);
  }
  double Inv(std::int64_t n) const {
    return n < kSize ? inv[static_cast<std::size_t>(n)] : 1.0 / static_cast<double>(n);
  }
  double InvSqrt(std::int64_t n) const {
    return n < kSize ? inv_sqrt[static_cast<std::size_t>(n)] : 1.0 / std::sqrt(static_cast<double>(n));
  }
};
const VisitTables kVisitTables;

// Identity of a push for merging root-parallel trees by action.
std::uint64_t ActionKey(const models::Push& p) {
  auto q = [](double v, double unit) {
    return static_cast<std::uint64_t>(static_cast<std::int64_t>(std::lround(v / unit)));
  };
  return models::HashKeys(q(p.start_W.x(), 1e-5), q(p.start_W.y(), 1e-5), q(p.direction_rad, 1e-5),
                          q(p.length_m, 1e-5));
}

}  // namespace

struct MctsPlanner::Tree {
  Tree(std::int64_t node_capacity, std::uint64_t tree_seed)
      : capacity(node_capacity),
        nodes(std::make_unique<Node[]>(static_cast<std::size_t>(node_capacity))),
        states(std::make_unique<models::PlanarState[]>(static_cast<std::size_t>(node_capacity))),
        candidates(std::make_unique<Candidate[]>(static_cast<std::size_t>(node_capacity))),
        seed(tree_seed) {}

  // O(1): the arenas are bump-allocated again from the start.
  void Reset() {
    node_count.store(0, std::memory_order_relaxed);
    state_count.store(0, std::memory_order_relaxed);
    candidate_count.store(0, std::memory_order_relaxed);
    iterations.store(0, std::memory_order_relaxed);
    model_calls.store(0, std::memory_order_relaxed);
    depth_reached.store(0, std::memory_order_relaxed);
    full.store(false, std::memory_order_relaxed);
  }
  // Reserves n consecutive slots of an arena; -1 when it is full.
  static std::int64_t Bump(std::atomic<std::int64_t>& count, std::int64_t n, std::int64_t capacity) {
    std::int64_t at = count.load(std::memory_order_relaxed);
    while (at + n <= capacity) {
      if (count.compare_exchange_weak(at, at + n, std::memory_order_relaxed)) return at;
    }
    return -1;
  }

  const std::int64_t capacity;
  std::unique_ptr<Node[]> nodes;
  std::unique_ptr<models::PlanarState[]> states;
  std::unique_ptr<Candidate[]> candidates;
  std::atomic<std::int64_t> node_count{0}, state_count{0}, candidate_count{0};
  std::atomic<std::int64_t> iterations{0}, model_calls{0};
  std::atomic<int> depth_reached{0};
  std::atomic<bool> full{false};
  std::uint64_t seed;
};

namespace {

// Everything one search needs, fixed for its duration.
struct SearchContext {
  const PlannerConfig* config;
  const models::PlanarScene* scene;
  const std::vector<std::unique_ptr<models::PushModel>>* models;
  const std::vector<std::unique_ptr<models::PushModel>>* robust_models;  // empty: nominal only
  const std::vector<double>* particle_cdf;
  const models::GraspEvaluator* grasps;
  const std::atomic<bool>* stop;
  std::atomic<bool>* solved;  // a one-push plan with a sure grasp was found
  const TimeSource* clock = nullptr;
  Clock::time_point deadline;
  bool has_deadline = false;
  std::int64_t max_iterations = std::numeric_limits<std::int64_t>::max();
  std::int64_t max_model_calls = std::numeric_limits<std::int64_t>::max();
  bool shared = false;
  std::atomic<std::int64_t>* shared_model_calls = nullptr;
};

// Cheap prior for ordering a node's candidate pushes: objects near the target first, pushed away
// from it; the target itself pushed away from its neighbours; continuations favoured.
double Heuristic(const models::PlanarScene& scene, const models::PlanarState& s, const Candidate& c,
                 const models::Vec2& neighbours_center) {
  const models::Vec2 target = s.pose(scene.target).Translation();
  const models::Vec2 dir = c.push.Direction();
  if (c.object < 0) return 1.0;
  if (c.object == scene.target) {
    const models::Vec2 away = target - neighbours_center;
    return 0.5 + (away.norm() > 1e-6 ? 0.5 * dir.dot(away.normalized()) : 0.0) - 0.3;
  }
  const models::Vec2 rel = s.pose(c.object).Translation() - target;
  const double d = rel.norm();
  return (d > 1e-6 ? dir.dot(rel / d) : 0.0) - 8.0 * d;
}

void Expand(MctsPlanner::Tree& tree, Node& node, const SearchContext& ctx, CandidateList* scratch) {
  const models::PlanarState& s = tree.states[static_cast<std::size_t>(node.state)];
  const models::Push* previous =
      node.candidate >= 0 ? &tree.candidates[static_cast<std::size_t>(node.candidate)].push : nullptr;
  GenerateCandidates(*ctx.models->front(), s, ctx.config->candidates, previous, scratch);
  // Heuristic order with a per-tree jitter (diversifies root-parallel trees); ties by index.
  const models::PlanarScene& scene = *ctx.scene;
  models::Vec2 center = models::Vec2::Zero();
  int around = 0;
  const models::Vec2 target = s.pose(scene.target).Translation();
  for (int i = 0; i < s.num_objects; ++i) {
    if (i == scene.target || (s.pose(i).Translation() - target).norm() > 0.1) continue;
    center += s.pose(i).Translation(), ++around;
  }
  center = around > 0 ? models::Vec2(center / around) : target;
  std::array<std::pair<double, int>, kMaxCandidates> order;
  models::RandomStream rng(
      models::HashKeys(tree.seed, kPurposeOrder, static_cast<std::uint64_t>(&node - tree.nodes.get())));
  for (int c = 0; c < scratch->size; ++c) {
    const double h = Heuristic(scene, s, scratch->items[static_cast<std::size_t>(c)], center) +
                     ctx.config->order_jitter * rng.Uniform();
    order[static_cast<std::size_t>(c)] = {-h, c};
  }
  int keep = node.depth == 0 ? scratch->size : std::min(scratch->size, ctx.config->max_children);
  // Near the node cap keep what still fits (the best in heuristic order); at the cap, none.
  const std::int64_t room = std::min(tree.capacity - tree.node_count.load(std::memory_order_relaxed),
                                     tree.capacity - tree.candidate_count.load(std::memory_order_relaxed));
  if (room < keep) {
    keep = static_cast<int>(std::max<std::int64_t>(0, room));
    tree.full.store(true, std::memory_order_relaxed);
  }
  std::partial_sort(order.begin(), order.begin() + keep, order.begin() + scratch->size);
  const std::int64_t first = keep > 0 ? MctsPlanner::Tree::Bump(tree.node_count, keep, tree.capacity) : -1;
  const std::int64_t cands = first >= 0 ? MctsPlanner::Tree::Bump(tree.candidate_count, keep, tree.capacity) : -1;
  if (keep > 0 && (first < 0 || cands < 0)) tree.full.store(true, std::memory_order_relaxed);
  if (first >= 0 && cands >= 0) {
    for (int k = 0; k < keep; ++k) {
      tree.candidates[static_cast<std::size_t>(cands + k)] =
          scratch->items[static_cast<std::size_t>(order[static_cast<std::size_t>(k)].second)];
      tree.nodes[static_cast<std::size_t>(first + k)].Init(static_cast<std::int32_t>(&node - tree.nodes.get()),
                                                           static_cast<std::uint8_t>(node.depth + 1),
                                                           static_cast<std::int32_t>(cands + k));
    }
    node.first_child = static_cast<std::int32_t>(first);
    node.num_children = keep;
  } else {
    node.num_children = 0;
  }
  node.expand.store(2, std::memory_order_release);
}

// One model call, counted on the tree and, when a limit spans all trees, on the shared count.
void CountModelCall(MctsPlanner::Tree& tree, const SearchContext& ctx) {
  tree.model_calls.fetch_add(1, std::memory_order_relaxed);
  if (ctx.shared_model_calls) ctx.shared_model_calls->fetch_add(1, std::memory_order_relaxed);
}

// The target left the workspace, or ended so close to its edge that it counts as lost.
bool TargetLost(const SearchContext& ctx, const models::PushOutcome& out, const models::PlanarState& s) {
  const models::Vec2 target_xy = s.pose(ctx.scene->target).Translation();
  const models::Workspace& ws = ctx.scene->workspace;
  const double edge = ctx.config->target_edge_margin_m;
  const bool near_edge = target_xy.x() < ws.x_min_m + edge || target_xy.x() > ws.x_max_m - edge ||
                         target_xy.y() < ws.y_min_m + edge || target_xy.y() > ws.y_max_m - edge;
  return ((out.left_mask >> ctx.scene->target) & 1u) || near_edge;
}

// The mean grasp score over predictions of a first push: the nominal one and robust_samples - 1
// from perturbed start poses (every other one with the robust friction variant). A chance that
// the target comes free, rather than the worst case: a push that frees it in most outcomes is
// worth more than a second push.
double RobustScore(MctsPlanner::Tree& tree, const SearchContext& ctx, const models::GraspEvaluator& grasps,
                   const models::PlanarState& parent, const models::Push& push, std::int32_t candidate,
                   std::size_t particle, double nominal) {
  const PlannerConfig& cfg = *ctx.config;
  double sum = nominal;
  int samples = 1;
  models::RandomStream noise(models::HashKeys(tree.seed, kPurposeRobust, static_cast<std::uint64_t>(candidate)));
  for (int k = 1; k < cfg.robust_samples; ++k, ++samples) {
    // Past the deadline the mean is over the predictions made: a dense push costs a millisecond.
    if (ctx.has_deadline && Now(ctx.clock) >= ctx.deadline) break;
    models::PlanarState start = parent, after;
    for (int i = 0; i < start.num_objects; ++i) {
      start.pose(i).x_m += cfg.robust_position_sigma_m * noise.Normal();
      start.pose(i).y_m += cfg.robust_position_sigma_m * noise.Normal();
      start.pose(i).yaw_rad += cfg.robust_yaw_sigma_rad * noise.Normal();
    }
    const bool variant = !ctx.robust_models->empty() && k % 2 == 0;
    const models::PushModel& m = variant ? *(*ctx.robust_models)[particle] : *(*ctx.models)[particle];
    const models::PushOutcome o = m.Predict(start, push, &after);
    CountModelCall(tree, ctx);
    sum += ((o.left_mask >> ctx.scene->target) & 1u) ? 0.0 : grasps.Evaluate(*ctx.scene, after).score;
  }
  return sum / samples;
}

// Simulates a claimed child's push; false when the state arena is full.
bool Materialise(MctsPlanner::Tree& tree, Node& parent, Node& child, const SearchContext& ctx, std::int64_t iteration) {
  const std::int64_t slot = MctsPlanner::Tree::Bump(tree.state_count, 1, tree.capacity);
  if (slot < 0) {
    tree.full.store(true, std::memory_order_relaxed);
    return false;
  }
  // One parameter particle per expansion, drawn from a counter-based stream.
  std::size_t particle = 0;
  if (ctx.particle_cdf->size() > 1) {
    models::RandomStream rng(models::HashKeys(tree.seed, kPurposeParticle, static_cast<std::uint64_t>(iteration)));
    const double u = rng.Uniform() * ctx.particle_cdf->back();
    particle = static_cast<std::size_t>(std::upper_bound(ctx.particle_cdf->begin(), ctx.particle_cdf->end(), u) -
                                        ctx.particle_cdf->begin());
    particle = std::min(particle, ctx.particle_cdf->size() - 1);
  }
  models::PlanarState& s = tree.states[static_cast<std::size_t>(slot)];
  const models::PushOutcome out =
      (*ctx.models)[particle]->Predict(tree.states[static_cast<std::size_t>(parent.state)],
                                       tree.candidates[static_cast<std::size_t>(child.candidate)].push, &s);
  CountModelCall(tree, ctx);
  child.state = static_cast<std::int32_t>(slot);
  const bool target_lost = TargetLost(ctx, out, s);
  double grasp = target_lost ? 0.0 : ctx.grasps->Evaluate(*ctx.scene, s).score;
  // First pushes: the mean score over predictions from perturbed start poses.
  if (child.depth == 1 && grasp > 0.0) {
    grasp =
        RobustScore(tree, ctx, *ctx.grasps, tree.states[static_cast<std::size_t>(parent.state)],
                    tree.candidates[static_cast<std::size_t>(child.candidate)].push, child.candidate, particle, grasp);
  }
  child.grasp = static_cast<float>(grasp);
  child.terminal = target_lost || child.grasp >= ctx.config->grasp_threshold || child.depth >= ctx.config->max_depth;
  int depth = tree.depth_reached.load(std::memory_order_relaxed);
  while (child.depth > depth &&
         !tree.depth_reached.compare_exchange_weak(depth, child.depth, std::memory_order_relaxed)) {
  }
  child.ready.store(1, std::memory_order_release);
  if (ctx.config->stop_when_solved && child.depth == 1 && child.grasp >= 1.0f)
    ctx.solved->store(true, std::memory_order_relaxed);
  return true;
}

bool OutOfBudget(const MctsPlanner::Tree& tree, const SearchContext& ctx) {
  if (ctx.stop->load(std::memory_order_relaxed) || ctx.solved->load(std::memory_order_relaxed)) return true;
  if (tree.iterations.load(std::memory_order_relaxed) >= ctx.max_iterations) return true;
  const std::int64_t calls = ctx.shared_model_calls ? ctx.shared_model_calls->load(std::memory_order_relaxed)
                                                    : tree.model_calls.load(std::memory_order_relaxed);
  if (calls >= ctx.max_model_calls) return true;
  return ctx.has_deadline && Now(ctx.clock) >= ctx.deadline;
}

// One playout: select (with virtual loss), expand or widen, back up the sample-wise max return.
void Iterate(MctsPlanner::Tree& tree, const SearchContext& ctx, CandidateList* scratch, std::int64_t iteration) {
  const PlannerConfig& cfg = *ctx.config;
  std::array<Node*, kMaxPlanDepth + 2> path;
  std::array<VirtualLoss, kMaxPlanDepth + 2> losses;
  int len = 0;
  Node* node = &tree.nodes[0];
  path[static_cast<std::size_t>(len++)] = node;
  for (;;) {
    if (node->terminal) break;
    std::uint8_t state = node->expand.load(std::memory_order_acquire);
    if (state == 0) {
      std::uint8_t expected = 0;
      if (node->expand.compare_exchange_strong(expected, 1, std::memory_order_acq_rel)) {
        Expand(tree, *node, ctx, scratch);
        state = 2;
      } else {
        state = expected;
      }
    }
    if (state != 2 || node->num_children == 0) break;
    // Progressive widening: claim the next child while the visit count allows it.
    const double n = node->visits.load(std::memory_order_relaxed) + 1.0;
    const double k = node->depth == 0 ? cfg.root_widening_k : cfg.widening_k;
    const double alpha = node->depth == 0 ? cfg.root_widening_alpha : cfg.widening_alpha;
    const int limit = std::min(node->num_children, static_cast<int>(std::ceil(k * std::pow(n, alpha))));
    std::int32_t admitted = node->admitted.load(std::memory_order_acquire);
    if (admitted < limit && !tree.full.load(std::memory_order_relaxed) &&
        node->admitted.compare_exchange_strong(admitted, admitted + 1, std::memory_order_acq_rel)) {
      Node& child = tree.nodes[node->ChildIndex(admitted)];
      if (Materialise(tree, *node, child, ctx, iteration)) {
        losses[static_cast<std::size_t>(len)].Hold(&child);
        path[static_cast<std::size_t>(len++)] = &child;
      }
      break;
    }
    // UCT over ready children; virtual loss counts as visits with zero return. Ties: lowest index.
    const int count = std::min<std::int32_t>(node->admitted.load(std::memory_order_acquire), node->num_children);
    const double parent_n =
        node->visits.load(std::memory_order_relaxed) + node->virtual_loss.load(std::memory_order_relaxed) + 1.0;
    const double explore = cfg.ucb_c * std::sqrt(std::log(parent_n));
    Node* best = nullptr;
    double best_u = -std::numeric_limits<double>::infinity();
    for (int c = 0; c < count; ++c) {
      Node& child = tree.nodes[node->ChildIndex(c)];
      if (!child.ready.load(std::memory_order_acquire)) continue;
      const std::int64_t visits = static_cast<std::int64_t>(child.visits.load(std::memory_order_relaxed)) +
                                  child.virtual_loss.load(std::memory_order_relaxed);
      const double w = static_cast<double>(child.value_fp.load(std::memory_order_relaxed)) * (1.0 / kFixedPoint);
      const double u = (visits > 0 ? w * kVisitTables.Inv(visits) : 0.0) + explore * kVisitTables.InvSqrt(visits + 1);
      if (u > best_u) best_u = u, best = &child;
    }
    if (best == nullptr) break;
    losses[static_cast<std::size_t>(len)].Hold(best);
    path[static_cast<std::size_t>(len++)] = best;
    node = best;
  }
  // Back up R(s) = max(grasp(s), discount * R(next)), the leaf's R being its grasp score.
  double r = path[static_cast<std::size_t>(len - 1)]->grasp;
  for (int i = len - 1; i >= 1; --i) {
    Node* p = path[static_cast<std::size_t>(i)];
    if (i < len - 1) r = std::max(static_cast<double>(p->grasp), cfg.discount * r);
    const std::int64_t r_fp = static_cast<std::int64_t>(std::llround(r * kFixedPoint));
    p->value_fp.fetch_add(r_fp, std::memory_order_relaxed);
    std::int64_t best = p->best_fp.load(std::memory_order_relaxed);
    while (r_fp > best && !p->best_fp.compare_exchange_weak(best, r_fp, std::memory_order_relaxed)) {
    }
    p->visits.fetch_add(1, std::memory_order_relaxed);
  }
  path[0]->visits.fetch_add(1, std::memory_order_relaxed);
}

// Once a first push is known to free the target surely, the first pushes are ranked again by a
// wider margin: the robust grasp score with sure clearance polish_clearance_m, over the root's
// candidates split among the threads (candidate c goes to thread c % threads). The nominal model
// is off by millimetres in single pushes and by centimetres in chains, so of the pushes that
// all "surely" free the target the one leaving the most room is the best bet.
struct PolishResult {
  double margin = -1.0;
  int child = -1;  // root child index in the first tree
};

void PolishThread(MctsPlanner::Tree& tree, const SearchContext& ctx, const models::GraspEvaluator& margin_grasps,
                  int thread, int threads, PolishResult* result) {
  const Node& root = tree.nodes[0];
  const models::PlanarState& start = tree.states[0];
  const int samples = std::max(1, ctx.config->robust_samples);
  Clock::duration peak{0};
  for (int c = thread; c < root.num_children; c += threads) {
    const Clock::time_point t0 = Now(ctx.clock);
    if (ctx.stop->load(std::memory_order_relaxed) || (ctx.has_deadline && t0 + peak >= ctx.deadline)) break;
    const std::int32_t candidate = tree.nodes[root.ChildIndex(c)].candidate;
    const models::Push& push = tree.candidates[static_cast<std::size_t>(candidate)].push;
    models::PlanarState after;
    const models::PushOutcome out = ctx.models->front()->Predict(start, push, &after);
    CountModelCall(tree, ctx);
    double margin = TargetLost(ctx, out, after) ? 0.0 : margin_grasps.Evaluate(*ctx.scene, after).score;
    // The mean over the robust predictions can beat the best found only if this bound does.
    if (margin > 0.0 && (margin + samples - 1) / samples > result->margin) {
      margin = RobustScore(tree, ctx, margin_grasps, start, push, candidate, 0, margin);
      if (ctx.has_deadline && Now(ctx.clock) >= ctx.deadline) break;  // a mean cut short ranks nothing
    }
    if (margin > result->margin) *result = {margin, c};
    if (ctx.has_deadline) peak = std::max(peak, Now(ctx.clock) - t0);
  }
}

models::GraspConfig PolishGrasp(const PlannerConfig& config) {
  models::GraspConfig g = config.search_grasp;
  if (config.polish_clearance_m > 0.0) g.sure_clearance_m = g.narrow_below_clearance_m = config.polish_clearance_m;
  return g;
}

}  // namespace

PlannerConfig Vft150Config() {
  PlannerConfig c;
  c.threads = 1;
  c.max_depth = 4;
  c.discount = 0.8;
  c.ucb_c = std::sqrt(2.0);
  // Plain UCT: every visit of a node with untried pushes tries one more.
  c.widening_k = 1.0;
  c.widening_alpha = 1.0;
  c.max_children = kMaxCandidates;
  c.root_widening_k = 1.0;
  c.root_widening_alpha = 1.0;
  c.robust_samples = 1;                     // one prediction per push, as published
  c.search_grasp = models::GraspConfig{};   // the decision's own grasp score as reward
  c.candidates.target_only_pushes = false;  // candidates on every object
  c.stop_when_solved = false;
  c.polish_clearance_m = 0.0;
  c.robust_pusher_friction = 0.0;
  return c;
}

MctsPlanner::MctsPlanner(const PlannerConfig& config, std::vector<ParamParticle> particles)
    : config_(config),
      particles_(std::move(particles)),
      grasps_(config.grasp),
      search_grasps_(config.search_grasp),
      polish_grasps_(PolishGrasp(config)),
      pool_(std::max(1, config.threads), config.worker_cpus) {
  if (config_.threads < 1 || config_.threads > kMaxThreads) {
    throw std::invalid_argument("planner: threads must be in [1, " + std::to_string(kMaxThreads) + "], got " +
                                std::to_string(config_.threads));
  }
  if (particles_.empty()) throw std::invalid_argument("planner: at least one parameter particle is needed");
  if (config_.max_depth < 1 || config_.max_depth > kMaxPlanDepth) {
    throw std::invalid_argument("planner: max_depth must be in [1, " + std::to_string(kMaxPlanDepth) + "]");
  }
  double total = 0.0;
  for (const ParamParticle& p : particles_) {
    if (!(p.weight > 0.0)) throw std::invalid_argument("planner: particle weights must be positive");
    particle_cdf_.push_back(total += p.weight);
    models_.push_back(
        std::make_unique<models::PushModel>(models::PlanarScene{}, p.params, models::PusherGeometry{}, config_.model));
    models_.back()->Reserve(models::kMaxObjects, 2048);
    if (config_.robust_pusher_friction > 0.0) {
      models::PushParams variant = p.params;
      variant.pusher_object_friction = config_.robust_pusher_friction;
      robust_models_.push_back(
          std::make_unique<models::PushModel>(models::PlanarScene{}, variant, models::PusherGeometry{}, config_.model));
      robust_models_.back()->Reserve(models::kMaxObjects, 2048);
    }
  }
  const int trees = config_.mode == ParallelMode::kRootParallel ? config_.threads : 1;
  for (int t = 0; t < trees; ++t) {
    trees_.push_back(
        std::make_unique<Tree>(node_capacity(), models::HashKeys(config_.seed, static_cast<std::uint64_t>(t))));
    // Touch the arenas now, so no page fault lands inside a timed search.
    std::memset(static_cast<void*>(trees_.back()->states.get()), 0,
                sizeof(models::PlanarState) * static_cast<std::size_t>(node_capacity()));
  }
}

MctsPlanner::~MctsPlanner() = default;

std::int64_t MctsPlanner::node_capacity() const {
  const int trees = config_.mode == ParallelMode::kRootParallel ? config_.threads : 1;
  const std::size_t per_node = sizeof(Node) + sizeof(models::PlanarState) + sizeof(Candidate);
  return std::max<std::int64_t>(
      16, static_cast<std::int64_t>(config_.memory_bytes / per_node / static_cast<std::size_t>(trees)));
}

Plan MctsPlanner::Plan(const models::PlanarWorld& world, const Budget& budget) {
  const Clock::time_point t0 = Now(budget.clock);
  if (!budget.time_ms && !budget.iterations && !budget.model_calls && !budget.thread_iterations) {
    throw std::invalid_argument(
        "planner: the budget sets no limit (time_ms, iterations, model_calls or thread_iterations)");
  }
  stop_.store(false, std::memory_order_relaxed);
  for (auto& m : models_) m->Reset(world.scene);
  for (auto& m : robust_models_) m->Reset(world.scene);
  anytime_mcts::Plan plan;
  plan.stats.threads = config_.threads;

  // Grasp now when the target is already free.
  const models::Grasp now = grasps_.Evaluate(world.scene, world.state);
  plan.grasp = now;
  plan.expected_value = now.score;
  auto finish = [&]() {
    plan.stats.time_used_ms = std::chrono::duration<double, std::milli>(Now(budget.clock) - t0).count();
    return plan;
  };
  if (now.score >= config_.grasp_threshold) return finish();

  SearchContext ctx;
  ctx.clock = budget.clock;
  ctx.config = &config_;
  ctx.scene = &models_.front()->scene();
  ctx.models = &models_;
  ctx.robust_models = &robust_models_;
  ctx.particle_cdf = &particle_cdf_;
  ctx.grasps = &search_grasps_;
  ctx.stop = &stop_;
  std::atomic<bool> solved{false};
  ctx.solved = &solved;
  if (budget.time_ms && !budget.thread_iterations) {
    ctx.has_deadline = true;
    ctx.deadline = t0 + std::chrono::duration_cast<Clock::duration>(
                            std::chrono::duration<double, std::milli>(*budget.time_ms - config_.safety_margin_ms));
  }
  if (budget.iterations && !budget.thread_iterations) ctx.max_iterations = *budget.iterations;
  if (budget.model_calls && !budget.thread_iterations) ctx.max_model_calls = *budget.model_calls;
  ctx.shared = config_.mode == ParallelMode::kSharedTree;
  std::atomic<std::int64_t> shared_calls{0};
  if (ctx.shared || trees_.size() > 1) ctx.shared_model_calls = &shared_calls;

  // Roots, and the fallback: the first root candidate in heuristic order.
  thread_local std::unique_ptr<CandidateList> scratch_main;
  if (!scratch_main) scratch_main = std::make_unique<CandidateList>();
  for (auto& tree : trees_) {
    tree->Reset();
    tree->node_count.store(1, std::memory_order_relaxed);
    tree->state_count.store(1, std::memory_order_relaxed);
    tree->nodes[0].Init(-1, 0, -1);
    tree->nodes[0].state = 0;
    tree->states[0] = world.state;
    tree->nodes[0].grasp = static_cast<float>(now.score);
    tree->nodes[0].ready.store(1, std::memory_order_relaxed);
    Expand(*tree, tree->nodes[0], ctx, scratch_main.get());
  }
  Tree& first_tree = *trees_.front();
  if (first_tree.nodes[0].num_children == 0) {  // no push possible: grasp anyway
    plan.stats.node_cap_reached = first_tree.full.load();
    return finish();
  }
  plan.kind = anytime_mcts::Plan::Kind::kPush;
  plan.pushes[0] = first_tree.candidates[static_cast<std::size_t>(first_tree.nodes[1].candidate)].push;
  plan.fallback_push = plan.pushes[0];
  plan.has_fallback = true;
  plan.num_pushes = 1;
  plan.expected_value = 0.0;
  plan.stats.used_fallback = true;

  // Search until a limit is hit; each thread works one tree (root-parallel) or all the shared one.
  const int threads = config_.threads;
  auto job = [&](int t) {
    thread_local std::unique_ptr<CandidateList> scratch;
    if (!scratch) scratch = std::make_unique<CandidateList>();
    Tree& tree = ctx.shared ? *trees_.front() : *trees_[static_cast<std::size_t>(t)];
    const auto began = std::chrono::steady_clock::now();
    std::int64_t mine = 0;
    // A replayed decision: exactly the recorded iterations, whatever the other threads found.
    if (budget.thread_iterations) {
      const std::int64_t recorded = (*budget.thread_iterations)[static_cast<std::size_t>(t)];
      for (; mine < recorded && !stop_.load(std::memory_order_relaxed); ++mine) {
        Iterate(tree, ctx, scratch.get(), tree.iterations.fetch_add(1, std::memory_order_relaxed));
      }
      plan.stats.per_thread_iterations[static_cast<std::size_t>(t)] = mine;
      plan.stats.per_thread_search_ns[static_cast<std::size_t>(t)] = (std::chrono::steady_clock::now() - began).count();
      return;
    }
    // Under a deadline, an iteration is started only if the slowest one of this search would
    // still end in time: a push with many contacts costs milliseconds, and cheap iterations in
    // between say nothing about the next expansion.
    Clock::duration peak{0};
    while (!OutOfBudget(tree, ctx)) {
      const Clock::time_point start = Now(ctx.clock);
      if (ctx.has_deadline && start + peak >= ctx.deadline) break;
      const std::int64_t it = tree.iterations.fetch_add(1, std::memory_order_relaxed);
      if (it >= ctx.max_iterations) break;
      Iterate(tree, ctx, scratch.get(), it);
      ++mine;
      if (ctx.has_deadline) peak = std::max(peak, Now(ctx.clock) - start);
    }
    plan.stats.per_thread_iterations[static_cast<std::size_t>(t)] = mine;
    plan.stats.per_thread_search_ns[static_cast<std::size_t>(t)] = (std::chrono::steady_clock::now() - began).count();
  };
  pool_.Run(threads, job);

  // A sure first push was found: rank the first pushes again by the wider margin.
  PolishResult polished;
  if (solved.load() && config_.polish_clearance_m > 0.0 && !stop_.load()) {
    // The margin score of a grasp just sure under the search's score.
    const double floor = models::GraspScoreAtClearance(polish_grasps_.config(), config_.search_grasp.sure_clearance_m);
    std::array<PolishResult, kMaxThreads> found;
    found.fill({floor - 1e-9, -1});
    auto polish = [&](int t) {
      PolishThread(first_tree, ctx, polish_grasps_, t, threads, &found[static_cast<std::size_t>(t)]);
    };
    pool_.Run(threads, polish);
    for (int t = 0; t < threads; ++t) {
      const PolishResult& f = found[static_cast<std::size_t>(t)];
      if (f.child >= 0 && (f.margin > polished.margin || (f.margin == polished.margin && f.child < polished.child)))
        polished = f;
    }
  }

  // Merge the trees' root children by action: visits and value sums add up.
  struct Merged {
    std::uint64_t key;
    std::int64_t visits;
    double value_sum;
    double best;  // best return found after this push
    int tree, child;
  };
  std::array<Merged, kMaxCandidates> merged;
  int num_merged = 0;
  for (int t = 0; t < static_cast<int>(trees_.size()); ++t) {
    const Tree& tree = *trees_[static_cast<std::size_t>(t)];
    const Node& root = tree.nodes[0];
    plan.stats.iterations += std::min(tree.iterations.load(), ctx.max_iterations);
    plan.stats.model_calls += tree.model_calls.load();
    plan.stats.nodes += tree.state_count.load();
    plan.stats.depth_reached = std::max(plan.stats.depth_reached, tree.depth_reached.load());
    plan.stats.node_cap_reached |= tree.full.load();
    for (int c = 0; c < root.admitted.load() && c < root.num_children; ++c) {
      const Node& child = tree.nodes[root.ChildIndex(c)];
      if (!child.ready.load() || child.visits.load() == 0) continue;
      const std::uint64_t key = ActionKey(tree.candidates[static_cast<std::size_t>(child.candidate)].push);
      int m = 0;
      while (m < num_merged && merged[static_cast<std::size_t>(m)].key != key) ++m;
      if (m == num_merged) merged[static_cast<std::size_t>(num_merged++)] = {key, 0, 0.0, 0.0, t, c};
      Merged& e = merged[static_cast<std::size_t>(m)];
      e.visits += child.visits.load();
      e.value_sum += static_cast<double>(child.value_fp.load()) / kFixedPoint;
      e.best = std::max(e.best, static_cast<double>(child.best_fp.load()) / kFixedPoint);
      // The continuation follows the tree that visited the action most.
      const Tree& held_tree = *trees_[static_cast<std::size_t>(e.tree)];
      const Node& held = held_tree.nodes[held_tree.nodes[0].ChildIndex(e.child)];
      if (child.visits.load() > held.visits.load()) e.tree = t, e.child = c;
    }
  }
  // The model is deterministic, so the push with the best return found wins; ties by visits,
  // then by first seen. The runners-up in the same order become the alternatives.
  const auto better = [&](int a, int b) {
    const Merged& e = merged[static_cast<std::size_t>(a)];
    const Merged& f = merged[static_cast<std::size_t>(b)];
    return e.best > f.best + 1e-12 || (std::abs(e.best - f.best) <= 1e-12 && e.visits > f.visits);
  };
  std::array<int, kMaxAlternatives + 2> ranked{};
  int num_ranked = 0;
  for (; num_ranked < static_cast<int>(ranked.size()); ++num_ranked) {
    int next = -1;
    for (int m = 0; m < num_merged; ++m) {
      if (std::find(ranked.begin(), ranked.begin() + num_ranked, m) != ranked.begin() + num_ranked) continue;
      if (next < 0 || better(m, next)) next = m;
    }
    if (next < 0) break;
    ranked[static_cast<std::size_t>(num_ranked)] = next;
  }
  const int best = num_ranked > 0 ? ranked[0] : -1;
  if (best >= 0) {
    const Merged& e = merged[static_cast<std::size_t>(best)];
    const Tree& tree = *trees_[static_cast<std::size_t>(e.tree)];
    plan.stats.used_fallback = false;
    plan.expected_value = config_.discount * e.best;
    // First push and the most visited continuation.
    const Node* n = &tree.nodes[tree.nodes[0].ChildIndex(e.child)];
    plan.num_pushes = 0;
    while (n != nullptr && plan.num_pushes < kMaxPlanDepth) {
      plan.pushes[static_cast<std::size_t>(plan.num_pushes++)] =
          tree.candidates[static_cast<std::size_t>(n->candidate)].push;
      if (n->terminal || n->expand.load() != 2) break;
      const Node* next = nullptr;
      for (int c = 0; c < n->admitted.load() && c < n->num_children; ++c) {
        const Node& child = tree.nodes[n->ChildIndex(c)];
        if (!child.ready.load() || child.visits.load() == 0) continue;
        if (next == nullptr || child.best_fp.load() > next->best_fp.load() ||
            (child.best_fp.load() == next->best_fp.load() && child.visits.load() > next->visits.load())) {
          next = &child;
        }
      }
      n = next;
    }
  }
  if (polished.child >= 0) {
    plan.stats.used_fallback = false;
    plan.expected_value = config_.discount;
    plan.pushes[0] = first_tree
                         .candidates[static_cast<std::size_t>(
                             first_tree.nodes[first_tree.nodes[0].ChildIndex(polished.child)].candidate)]
                         .push;
    plan.num_pushes = 1;
  }
  for (int r = 0; r < num_ranked && plan.num_alternatives < kMaxAlternatives; ++r) {
    const Merged& e = merged[static_cast<std::size_t>(ranked[static_cast<std::size_t>(r)])];
    if (e.key == ActionKey(plan.pushes[0])) continue;
    const Tree& tree = *trees_[static_cast<std::size_t>(e.tree)];
    const Node& child = tree.nodes[tree.nodes[0].ChildIndex(e.child)];
    plan.alternatives[static_cast<std::size_t>(plan.num_alternatives++)] =
        tree.candidates[static_cast<std::size_t>(child.candidate)].push;
  }
  return finish();
}

GraspOnlyPlanner::GraspOnlyPlanner(const models::GraspConfig& grasp) : grasps_(grasp) {}

Plan GraspOnlyPlanner::Plan(const models::PlanarWorld& world, const Budget& budget) {
  const Clock::time_point t0 = Now(budget.clock);
  anytime_mcts::Plan plan;
  plan.grasp = grasps_.Evaluate(world.scene, world.state);
  plan.expected_value = plan.grasp.score;
  plan.stats.time_used_ms = std::chrono::duration<double, std::milli>(Now(budget.clock) - t0).count();
  return plan;
}

PlannerConfig GreedyConfig(int threads) {
  PlannerConfig c;
  c.threads = threads;
  c.candidates.target_only_pushes = false;
  return c;
}

GreedyPlanner::GreedyPlanner(const PlannerConfig& config, const models::PushParams& params)
    : config_(config),
      model_(models::PlanarScene{}, params, models::PusherGeometry{}, config.model),
      grasps_(config.grasp),
      candidates_(std::make_unique<CandidateList>()),
      pool_(std::clamp(config.threads, 1, kMaxThreads), config.worker_cpus) {
  model_.Reserve(models::kMaxObjects, 2048);
}

namespace {

// A greedy thread's best candidate so far: higher score, then more clearance, then lower index.
struct GreedyBest {
  double score = -1.0, clearance_m = -std::numeric_limits<double>::infinity();
  int candidate = -1;
  bool Beats(const GreedyBest& o) const {
    if (candidate < 0 || o.candidate < 0) return o.candidate < 0 && candidate >= 0;
    if (score != o.score) return score > o.score;
    if (clearance_m != o.clearance_m) return clearance_m > o.clearance_m;
    return candidate < o.candidate;
  }
};

// The best few candidates, best first: the choice and the alternatives after it.
struct GreedyTop {
  std::array<GreedyBest, kMaxAlternatives + 1> items{};
  void Insert(const GreedyBest& c) {
    if (!c.Beats(items.back())) return;
    auto at = items.end() - 1;
    while (at != items.begin() && c.Beats(*(at - 1))) {
      *at = *(at - 1);
      --at;
    }
    *at = c;
  }
};

}  // namespace

Plan GreedyPlanner::Plan(const models::PlanarWorld& world, const Budget& budget) {
  const Clock::time_point t0 = Now(budget.clock);
  stop_.store(false, std::memory_order_relaxed);
  model_.Reset(world.scene);
  anytime_mcts::Plan plan;
  plan.stats.threads = pool_.size();
  plan.grasp = grasps_.Evaluate(world.scene, world.state);
  plan.expected_value = plan.grasp.score;
  auto finish = [&]() {
    plan.stats.time_used_ms = std::chrono::duration<double, std::milli>(Now(budget.clock) - t0).count();
    return plan;
  };
  if (plan.grasp.score >= config_.grasp_threshold) return finish();
  GenerateCandidates(model_, world.state, config_.candidates, nullptr, candidates_.get());

  // Every candidate once, interleaved over the threads; a model-call budget is shared by all.
  const int threads = pool_.size();
  const std::int64_t max_calls = budget.model_calls.value_or(std::numeric_limits<std::int64_t>::max());
  std::atomic<std::int64_t> calls{0};
  std::array<GreedyTop, kMaxThreads> found{};
  std::array<std::int64_t, kMaxThreads> evaluated{};
  std::array<std::int64_t, kMaxThreads> busy_ns{};
  auto job = [&](int t) {
    const auto began = std::chrono::steady_clock::now();
    GreedyTop& top = found[static_cast<std::size_t>(t)];
    for (int c = t; c < candidates_->size; c += threads) {
      if (stop_.load(std::memory_order_relaxed) || calls.fetch_add(1, std::memory_order_relaxed) >= max_calls) break;
      models::PlanarState after;
      const models::PushOutcome out =
          model_.Predict(world.state, candidates_->items[static_cast<std::size_t>(c)].push, &after);
      ++evaluated[static_cast<std::size_t>(t)];
      GreedyBest mine;
      mine.candidate = c;
      if ((out.left_mask >> world.scene.target) & 1u) {
        mine.score = 0.0;
      } else {
        const models::Grasp g = grasps_.Evaluate(world.scene, after);
        mine.score = g.score, mine.clearance_m = g.clearance_m;
      }
      top.Insert(mine);
    }
    busy_ns[static_cast<std::size_t>(t)] = (std::chrono::steady_clock::now() - began).count();
  };
  pool_.Run(threads, job);
  GreedyTop top;
  for (int t = 0; t < threads; ++t) {
    plan.stats.model_calls += evaluated[static_cast<std::size_t>(t)];
    plan.stats.per_thread_iterations[static_cast<std::size_t>(t)] = evaluated[static_cast<std::size_t>(t)];
    plan.stats.per_thread_search_ns[static_cast<std::size_t>(t)] = busy_ns[static_cast<std::size_t>(t)];
    for (const GreedyBest& f : found[static_cast<std::size_t>(t)].items) top.Insert(f);
  }
  plan.stats.iterations = plan.stats.nodes = plan.stats.model_calls;
  const GreedyBest& best = top.items[0];
  for (std::size_t r = 1; r < top.items.size() && top.items[r].candidate >= 0; ++r) {
    plan.alternatives[static_cast<std::size_t>(plan.num_alternatives++)] =
        candidates_->items[static_cast<std::size_t>(top.items[r].candidate)].push;
  }
  if (best.candidate >= 0) {
    plan.kind = anytime_mcts::Plan::Kind::kPush;
    plan.pushes[0] = candidates_->items[static_cast<std::size_t>(best.candidate)].push;
    plan.num_pushes = 1;
    plan.expected_value = config_.discount * best.score;
    plan.stats.depth_reached = 1;
  }
  return finish();
}

}  // namespace foresight::anytime_mcts
