#include "foresight/bench/retrieval.hpp"

#include "foresight/bench/perception_bench.hpp"
#include "foresight/bench/stats.hpp"
#include "foresight/models/random.hpp"
#include "foresight/perception/pipeline.hpp"
#include "foresight/rt/decision.hpp"
#include "foresight/sim_hil/ground_truth.hpp"
#include "foresight/sim_hil/rgbd_camera.hpp"
#include "foresight/sim_hil/scene_view.hpp"

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <map>
#include <sstream>
#include <stdexcept>

namespace foresight::bench {
namespace {

using Clock = std::chrono::steady_clock;

}  // namespace

const sim_hil::ReferenceWorld& HarnessObserver::world() const {
  if (world_ == nullptr) throw std::logic_error("harness observer: no reference world attached (Watch)");
  return *world_;
}

GroundTruthObservation::GroundTruthObservation(double position_sigma_m, double yaw_sigma_rad, std::uint64_t seed)
    : position_sigma_m_(position_sigma_m), yaw_sigma_rad_(yaw_sigma_rad), seed_(seed) {}

rt::Observation GroundTruthObservation::Observe(std::int64_t not_before_ns) {
  rt::Observation o;
  o.capture_ns = not_before_ns;
  o.world = sim_hil::ObservePlanar(world());
  models::PlanarWorld& w = o.world;
  if (position_sigma_m_ > 0.0 || yaw_sigma_rad_ > 0.0) {
    models::RandomStream rng(models::HashKeys(seed_, 0x0b5e, calls_));
    for (int i = 0; i < w.state.num_objects; ++i) {
      w.state.pose(i).x_m += position_sigma_m_ * rng.Normal();
      w.state.pose(i).y_m += position_sigma_m_ * rng.Normal();
      w.state.pose(i).yaw_rad = models::WrapAngle(w.state.pose(i).yaw_rad + yaw_sigma_rad_ * rng.Normal());
    }
  }
  ++calls_;
  o.target_found = w.scene.target >= 0 && w.scene.target < w.state.num_objects;
  return o;
}

struct PerceptionObservation::Impl {
  Impl(bool noise, std::uint64_t seed, double margin_m) : collision_margin_m(margin_m) {
    camera.noise.enabled = noise;
    camera.noise.seed = seed;
  }
  sim_hil::CameraConfig camera;
  perception::PerceptionObserver observer;
  std::uint64_t frames = 0;
  double collision_margin_m;
};

PerceptionObservation::PerceptionObservation(bool depth_noise, std::uint64_t seed, double collision_margin_m)
    : impl_(std::make_unique<Impl>(depth_noise, seed, collision_margin_m)) {}

PerceptionObservation::~PerceptionObservation() = default;

rt::Observation PerceptionObservation::Observe(std::int64_t not_before_ns) {
  // A fresh noise draw per frame, deterministic in (seed, frame).
  sim_hil::CameraConfig camera = impl_->camera;
  camera.noise.seed = models::HashKeys(impl_->camera.noise.seed, impl_->frames++);
  sim_hil::SceneRenderer renderer(camera);
  const sim_hil::RgbdFrame frame = renderer.RenderRgbd(sim_hil::RenderBodies(world()));
  const perception::Observation& obs = impl_->observer.Observe(PerceptionInput(frame));
  rt::Observation o;
  o.capture_ns = not_before_ns;
  o.world = obs.world;
  for (models::ObjectModel& m : o.world.scene.objects) m = models::WithCollisionMargin(m, impl_->collision_margin_m);
  const int target = o.world.scene.target;
  o.target_found = obs.status != perception::FrameStatus::kInvalidInput &&
                   obs.target_status == perception::TargetStatus::kFound && target >= 0 &&
                   target < o.world.state.num_objects;
  if (!o.target_found) o.problem = obs.message.empty() ? "target not found" : std::string(obs.message.view());
  for (int i = 0; i < obs.num_objects; ++i) o.object_ids.push_back(obs.objects[static_cast<std::size_t>(i)].track_id);
  return o;
}

const std::vector<std::string> kSettingNames = {
    "robust_samples",   "robust_pusher_friction",   "polish_clearance_mm", "sure_clearance_mm",
    "prefer_pads_flat", "search_sure_clearance_mm", "near_target_mm",      "root_widening_k"};

SettingOverride ParseSettingOverride(const std::string& text) {
  const std::size_t eq = text.find('=');
  const std::string name = text.substr(0, eq);
  std::string known;
  for (const std::string& n : kSettingNames) known += (known.empty() ? "" : ", ") + n;
  if (eq == std::string::npos || std::find(kSettingNames.begin(), kSettingNames.end(), name) == kSettingNames.end()) {
    throw std::invalid_argument("'" + text + "': expected NAME=VALUE with NAME one of " + known);
  }
  const std::string value = text.substr(eq + 1);
  std::size_t used = 0;
  double v = 0.0;
  try {
    v = std::stod(value, &used);
  } catch (const std::exception&) {
    used = 0;
  }
  if (used == 0 || used != value.size() || !std::isfinite(v)) {
    throw std::invalid_argument("'" + text + "': the value '" + value + "' is not a finite number");
  }
  return {name, v};
}

namespace {

// Applies development-sweep overrides to a planner configuration (the decision's and the search's
// grasp settings included).
void ApplyOverrides(const std::vector<SettingOverride>& overrides, anytime_mcts::PlannerConfig* c) {
  for (const SettingOverride& o : overrides) {
    if (o.name == "robust_samples") c->robust_samples = static_cast<int>(o.value);
    if (o.name == "robust_pusher_friction") c->robust_pusher_friction = o.value;
    if (o.name == "polish_clearance_mm") c->polish_clearance_m = o.value / 1000.0;
    if (o.name == "sure_clearance_mm") c->grasp.sure_clearance_m = o.value / 1000.0;
    if (o.name == "prefer_pads_flat") c->grasp.prefer_pads_flat = c->search_grasp.prefer_pads_flat = o.value != 0.0;
    if (o.name == "search_sure_clearance_mm")
      c->search_grasp.sure_clearance_m = c->search_grasp.narrow_below_clearance_m = o.value / 1000.0;
    if (o.name == "near_target_mm") {
      c->candidates.target_only_pushes = o.value > 0.0;
      c->candidates.near_target_m = o.value / 1000.0;
    }
    if (o.name == "root_widening_k") c->root_widening_k = o.value;
  }
}

std::string OverridesText(const std::vector<SettingOverride>& overrides) {
  const std::string s = SettingsText(overrides);
  return s.empty() ? s : " [" + s + "]";
}

}  // namespace

std::string SettingsText(const std::vector<SettingOverride>& overrides) {
  std::string s;
  for (const SettingOverride& o : overrides) {
    char buf[96];
    std::snprintf(buf, sizeof buf, "%s%s=%g", s.empty() ? "" : ", ", o.name.c_str(), o.value);
    s += buf;
  }
  return s;
}

std::string PlannerLabel(const EpisodeConfig& config) {
  char buf[160];
  switch (config.planner) {
    case PlannerKind::kMcts:
      if (config.iteration_budget) {
        std::snprintf(buf, sizeof buf, "MCTS, %lld iterations per decision, %d thread(s)",
                      static_cast<long long>(*config.iteration_budget), config.threads);
      } else if (config.model_call_budget) {
        std::snprintf(buf, sizeof buf, "MCTS, %lld model calls per decision, %d thread(s)",
                      static_cast<long long>(*config.model_call_budget), config.threads);
      } else {
        std::snprintf(buf, sizeof buf, "MCTS, %g ms per decision, %d thread(s)", config.budget_ms, config.threads);
      }
      return buf + OverridesText(config.overrides);
    case PlannerKind::kGreedy:
      std::snprintf(buf, sizeof buf, "greedy: every first push on every object, %d thread(s), no deadline",
                    config.threads);
      return buf + OverridesText(config.overrides);
    case PlannerKind::kVft150:
      return "published configuration: 150 iterations, depth 4, 1 thread, no deadline";
    case PlannerKind::kGraspOnly:
      return "grasp-only: grasps at once";
  }
  return "?";
}

std::unique_ptr<anytime_mcts::PushPlanner> MakeEpisodePlanner(const EpisodeConfig& config, std::uint64_t seed) {
  anytime_mcts::PlannerConfig pc;
  pc.threads = config.threads;
  pc.worker_cpus = config.worker_cpus;
  pc.grasp_threshold = config.grasp_threshold;
  pc.seed = seed;
  pc.memory_bytes = 64u << 20;
  ApplyOverrides(config.overrides, &pc);
  return anytime_mcts::MakePlanner(config.planner, pc, config.params);
}

EpisodeResult EpisodeHeader(const sim_hil::Scenario& scenario, const std::string& suite, int trial,
                            const EpisodeConfig& config) {
  EpisodeResult r;
  r.scene = std::filesystem::path(scenario.source).filename().string();  // unique within a suite
  r.suite = suite;
  r.trial = trial;
  r.planner = anytime_mcts::PlannerName(config.planner);
  r.label = PlannerLabel(config);
  r.settings = SettingsText(config.overrides);
  r.budget_ms = config.budget_ms;
  r.threads = config.planner == PlannerKind::kVft150 ? 1 : config.threads;
  r.collision_margin_mm = 1000.0 * config.collision_margin_m;
  return r;
}

sim_hil::WorldConfig TrialWorldConfig(const EpisodeConfig& config, int trial) {
  // The trial's world: start poses perturbed with its seed, optionally other physics.
  sim_hil::WorldConfig wc;
  wc.collision_margin_m = config.collision_margin_m;
  models::RandomStream rng(models::HashKeys(static_cast<std::uint64_t>(trial), 0x7e1a1));
  wc.block_friction_scale = 1.0 + config.friction_perturbation * rng.Uniform(-1.0, 1.0);
  wc.block_mass_scale = 1.0 + config.mass_perturbation * rng.Uniform(-1.0, 1.0);
  return wc;
}

EpisodeResult RunEpisode(const sim_hil::Scenario& scenario, const std::string& suite, int trial,
                         const EpisodeConfig& config, HarnessObserver* source, const ActionHook& hook,
                         anytime_mcts::PushPlanner* planner_override) {
  EpisodeResult r = EpisodeHeader(scenario, suite, trial, config);
  sim_hil::ReferenceWorld world(scenario, TrialWorldConfig(config, trial),
                                sim_hil::Perturbation{static_cast<std::uint64_t>(trial)});
  GroundTruthObservation truth(config.observation_position_sigma_m, config.observation_yaw_sigma_rad,
                               static_cast<std::uint64_t>(trial));
  HarnessObserver& observe = source != nullptr ? *source : truth;
  observe.Watch(world);
  if (dynamic_cast<PerceptionObservation*>(source) != nullptr) r.observe = "perception";
  std::unique_ptr<anytime_mcts::PushPlanner> owned;
  if (planner_override == nullptr) owned = MakeEpisodePlanner(config, static_cast<std::uint64_t>(trial));
  anytime_mcts::PushPlanner* planner = planner_override != nullptr ? planner_override : owned.get();
  models::PushModel model(models::PlanarScene{}, config.params);

  const anytime_mcts::Budget budget =
      anytime_mcts::DecisionBudget(config.planner, config.budget_ms, config.iteration_budget, config.model_call_budget);

  r.reason = "max_actions";
  while (r.actions < config.max_actions) {
    const int target = world.target_index();
    if (!world.config().workspace.Contains(world.Pose(target).p_W.head<2>())) {
      r.reason = "target_left_workspace";
      break;
    }
    const rt::Observation observed = observe.Observe(0);
    if (!observed.target_found) {
      r.reason = "target_not_found";
      break;
    }
    const models::PlanarWorld& seen = observed.world;
    // The controller's decision rule, late plans included (rt::Decide).
    const rt::Decision decision = rt::Decide(*planner, seen, budget);
    const anytime_mcts::Plan& plan = decision.plan;
    r.decision_ms.push_back(decision.decision_ms);
    r.discarded_plans += decision.discarded ? 1 : 0;
    r.decision_iterations.push_back(plan.stats.iterations);
    r.decision_model_calls.push_back(plan.stats.model_calls);
    if (hook) hook(world, plan, r.actions);
    ++r.actions;
    if (plan.kind == anytime_mcts::Plan::Kind::kGraspNow) {
      ++r.grasp_attempts;
      const sim_hil::GraspReport g =
          world.Grasp({plan.grasp.pose_W.Translation(), plan.grasp.pose_W.yaw_rad, plan.grasp.opening_m});
      r.grasp_records.push_back({plan.grasp.pose_W, plan.grasp.score,
                                 g.status == sim_hil::ActionStatus::kBlockedOnDescent, g.success, g.target_lifted,
                                 static_cast<int>(g.contact_left) + static_cast<int>(g.contact_right), g.opening_m});
      if (g.success) {
        r.lift_poses = g.lifted_poses;
        r.lift_pads = g.lifted_pads;
        ++r.grasp_successes;
        r.success = true;
        r.reason = "success";
        break;
      }
      continue;
    }
    // Execute the first push; record what the model predicted beside what happened.
    const models::Push& push = plan.pushes[0];
    PushRecord record;
    record.push = push;
    model.Reset(seen.scene);
    models::PlanarState predicted;
    model.Predict(seen.state, push, &predicted);
    const sim_hil::ActionReport report = world.Push(push);
    record.blocked = report.status == sim_hil::ActionStatus::kBlockedOnDescent;
    const models::PlanarWorld after = sim_hil::ObservePlanar(world);
    for (int i = 0; i < seen.state.num_objects; ++i) {
      record.predicted.push_back(predicted.pose(i));
      record.observed.push_back(after.state.pose(i));
    }
    r.push_records.push_back(std::move(record));
    ++r.pushes;
  }
  if (r.reason == "max_actions" && !world.config().workspace.Contains(world.Pose(world.target_index()).p_W.head<2>())) {
    r.reason = "target_left_workspace";
  }
  return r;
}

nlohmann::json ToJson(const EpisodeResult& r) {
  nlohmann::json pushes = nlohmann::json::array();
  for (const PushRecord& p : r.push_records) {
    nlohmann::json pred = nlohmann::json::array(), obs = nlohmann::json::array();
    for (const models::Pose2& q : p.predicted) pred.push_back({q.x_m, q.y_m, q.yaw_rad});
    for (const models::Pose2& q : p.observed) obs.push_back({q.x_m, q.y_m, q.yaw_rad});
    pushes.push_back({{"start", {p.push.start_W.x(), p.push.start_W.y()}},
                      {"direction_rad", p.push.direction_rad},
                      {"length_m", p.push.length_m},
                      {"blocked", p.blocked},
                      {"predicted", pred},
                      {"observed", obs}});
  }
  nlohmann::json grasps = nlohmann::json::array();
  for (const GraspRecord& g : r.grasp_records) {
    grasps.push_back({{"pose", {g.pose.x_m, g.pose.y_m, g.pose.yaw_rad}},
                      {"score", g.score},
                      {"blocked", g.blocked},
                      {"success", g.success},
                      {"target_lifted", g.target_lifted},
                      {"pad_contacts", g.pad_contacts},
                      {"opening_m", g.opening_m}});
  }
  nlohmann::json j = {{"scene", r.scene},
                      {"suite", r.suite},
                      {"trial", r.trial},
                      {"planner", r.planner},
                      {"label", r.label},
                      {"settings", r.settings},
                      {"budget_ms", r.budget_ms},
                      {"threads", r.threads},
                      {"collision_margin_mm", r.collision_margin_mm},
                      {"actions", r.actions},
                      {"pushes", r.pushes},
                      {"grasp_attempts", r.grasp_attempts},
                      {"grasp_successes", r.grasp_successes},
                      {"success", r.success},
                      {"reason", r.reason},
                      {"observe", r.observe},
                      {"decision_ms", r.decision_ms},
                      {"decision_iterations", r.decision_iterations},
                      {"decision_model_calls", r.decision_model_calls},
                      {"push_records", pushes},
                      {"grasp_records", grasps},
                      {"through", r.through},
                      {"discarded_plans", r.discarded_plans}};
  if (r.through == "controller") {
    j["cycles"] = r.cycles;
    j["overruns"] = r.overruns;
    j["motion_s"] = r.motion_s;
    j["plan_latency_ms"] = r.decision_ms;
    j["cycle_compute_us_p99"] = r.cycle_compute_us_p99;
    j["safety_refusals"] = r.safety_refusals;
    j["refusals"] = r.refusals;
    // Absent when no push was checked against an observation (summarize leaves such records out).
    if (!r.prediction_error_mm.empty()) {
      j["prediction_error_mm_mean"] = Mean(r.prediction_error_mm);
      j["prediction_error_mm_p90"] = Percentile(r.prediction_error_mm, 90.0);
    }
    j["prediction_objects"] = r.prediction_error_mm.size();
    j["prediction_unobserved"] = r.prediction_unobserved;
    char hash[17];
    std::snprintf(hash, sizeof hash, "%016llx", static_cast<unsigned long long>(r.frames_hash));
    j["can_frames_hash"] = hash;
  }
  return j;
}

}  // namespace foresight::bench
