// End-to-end retrieval in the reference world (the project's headline): observe, plan within the
// budget, push or grasp, repeat; and the benchmark sweep over suites with sharding and merging.
#pragma once

#include "foresight/rt/controller.hpp"
#include "foresight/rt/observer.hpp"
#include "foresight/sim_hil/rgbd_camera.hpp"

#include "foresight/anytime_mcts/planner.hpp"
#include "foresight/anytime_mcts/planner_factory.hpp"
#include "foresight/sim_hil/reference_world.hpp"

#include <nlohmann/json.hpp>

#include <cstdint>
#include <functional>
#include <memory>
#include <optional>
#include <string>
#include <vector>

namespace foresight::bench {

// Where the harness's view of the world comes from: an rt::Observer, the interface the
// controller's mission observes through, looking at the episode's reference world (the runner
// attaches it before the first look). The harness has no clock: every look is of the world as it
// stands, stamped with the asked time.
class HarnessObserver : public rt::Observer {
 public:
  void Watch(const sim_hil::ReferenceWorld& world) { world_ = &world; }

 protected:
  const sim_hil::ReferenceWorld& world() const;  // throws std::logic_error before Watch

 private:
  const sim_hil::ReferenceWorld* world_ = nullptr;
};

// The reference world's true poses, optionally with Gaussian pose noise (seeded).
class GroundTruthObservation final : public HarnessObserver {
 public:
  explicit GroundTruthObservation(double position_sigma_m = 0.0, double yaw_sigma_rad = 0.0, std::uint64_t seed = 0);
  rt::Observation Observe(std::int64_t not_before_ns) override;

 private:
  double position_sigma_m_, yaw_sigma_rad_;
  std::uint64_t seed_;
  std::uint64_t calls_ = 0;
};

// The camera -> perception -> planar world path: renders the reference world's RGB-D frame (with
// the D435-like noise when asked) and runs the perception pipeline on it. Tracks are kept across
// an episode's frames. The camera sees true dimensions; the perceived footprints are grown by
// the world's collision margin, which the planner must know as it knows the gripper's size.
// Observation::problem says why a frame gave no usable target.
class PerceptionObservation final : public HarnessObserver {
 public:
  explicit PerceptionObservation(bool depth_noise = true, std::uint64_t seed = 0, double collision_margin_m = 0.0);
  ~PerceptionObservation() override;
  rt::Observation Observe(std::int64_t not_before_ns) override;

 private:
  struct Impl;
  std::unique_ptr<Impl> impl_;
};

using anytime_mcts::PlannerKind;

// A planner or grasp setting changed from its default for a development sweep, by name.
struct SettingOverride {
  std::string name;
  double value = 0.0;
};
// Parses "NAME=VALUE" for one of kSettingNames; throws std::invalid_argument naming the text and
// the known names.
SettingOverride ParseSettingOverride(const std::string& text);
// "name=value, ..." in the order given; empty for none.
std::string SettingsText(const std::vector<SettingOverride>& overrides);
// robust_samples, robust_pusher_friction, polish_clearance_mm, sure_clearance_mm,
// prefer_pads_flat (0 or 1), search_sure_clearance_mm, near_target_mm (0: every object),
// root_widening_k.
extern const std::vector<std::string> kSettingNames;

struct EpisodeConfig {
  PlannerKind planner = PlannerKind::kMcts;
  double budget_ms = 200.0;
  std::optional<std::int64_t> iteration_budget;   // deterministic episodes (no wall clock)
  std::optional<std::int64_t> model_call_budget;  // deterministic too: model calls per decision
  std::vector<SettingOverride> overrides;         // applied in MakeEpisodePlanner; named in the label
  int threads = 2;
  std::vector<int> worker_cpus;  // the planner's worker threads' CPUs (PlannerConfig::worker_cpus)
  int max_actions = 15;
  double grasp_threshold = 0.8;
  models::PushParams params;  // the planner's model
  // Robustness knobs, drawn per trial: block friction x U(1 - f, 1 + f), mass x U(1 - m, 1 + m).
  double friction_perturbation = 0.0;
  double mass_perturbation = 0.0;
  double observation_position_sigma_m = 0.0;
  double observation_yaw_sigma_rad = 0.0;
  double collision_margin_m = 0.0;  // the reference world's (sim_hil::WorldConfig)
};

// What ran, in words: "MCTS, 200 ms per decision, 2 threads", "greedy: every first push on every
// object, 2 threads, no deadline", "published configuration: 150 iterations, depth 4, 1 thread".
std::string PlannerLabel(const EpisodeConfig& config);

struct PushRecord {
  models::Push push;
  bool blocked = false;                  // the gripper could not descend in the reference world
  std::vector<models::Pose2> predicted;  // the planner's model, from the observed state
  std::vector<models::Pose2> observed;   // the reference world after the push
};

struct GraspRecord {
  models::Pose2 pose;
  double score = 0.0;    // the evaluator's
  bool blocked = false;  // an open finger would land on an object
  bool success = false;
  bool target_lifted = false;
  int pad_contacts = 0;  // target touching 0, 1 or 2 pads after the lift
  double opening_m = 0.0;
};

struct EpisodeResult {
  std::string scene;  // scene file name, e.g. "test01.txt"
  std::string suite;
  int trial = 0;
  std::string planner;
  double budget_ms = 0.0;
  int threads = 0;
  double collision_margin_mm = 0.0;
  std::string label;     // PlannerLabel
  std::string settings;  // SettingsText of the overrides
  int actions = 0, pushes = 0, grasp_attempts = 0, grasp_successes = 0;
  bool success = false;
  std::string reason;  // "success", "max_actions", "target_left_workspace", "target_not_found"
  std::string observe = "ground-truth";
  std::string through = "harness";  // or "controller": rt::Controller moved the emulated arm
  // Through the controller only: control cycles run, overrunning cycles (wall-clock runs), time the
  // wrist moved, the hash of every CAN frame on the bus (bit-identical episodes have equal hashes).
  std::int64_t cycles = 0, overruns = 0;
  int discarded_plans = 0;                       // both paths: later than budget + 5 ms, the fallback push ran instead
  std::vector<std::int64_t> action_done_ns;      // when each action's motion finished (controller clock)
  std::vector<std::int64_t> action_observed_ns;  // when the frame each action was decided on was taken
  int safety_refusals = 0;                       // planned motions the safety check refused
  std::vector<std::string> refusals;             // what each refused motion would have hit or failed on
  double motion_s = 0.0;
  double cycle_compute_us_p99 = 0.0;  // the cycle's Read..Write on the wall clock
  std::uint64_t frames_hash = 0;
  // Through the controller: per push and per object the planner's push model moved or that moved
  // (rt::ObjectPrediction::Moved), the distance between its predicted and observed position (mm);
  // and how many such objects the observation after the push lacked.
  std::vector<double> prediction_error_mm;
  int prediction_unobserved = 0;
  std::vector<double> decision_ms;
  std::vector<std::int64_t> decision_iterations;   // PlanStats::iterations (per tree when root-parallel)
  std::vector<std::int64_t> decision_model_calls;  // all threads together
  std::vector<PushRecord> push_records;
  std::vector<GraspRecord> grasp_records;
  // The successful grasp at the top of its lift (for pictures).
  std::vector<sim_hil::ObjectPose> lift_poses;
  std::array<sim_hil::PadPose, 2> lift_pads{};
};

// Called before each action with the world, the plan about to run and the action's index.
using ActionHook = std::function<void(const sim_hil::ReferenceWorld&, const anytime_mcts::Plan&, int action)>;

// One episode of `scenario` with trial `trial`: start poses perturbed with seed `trial`, the
// planner seeded with it. `source` may be null (ground truth with the configured noise);
// `planner` may be null (MakeEpisodePlanner(config, trial)). Every push and every grasp attempt is an
// action, a blocked one too; the episode ends when the target is lifted ("success"), after
// config.max_actions actions ("max_actions"), when the target's centre is outside the workspace
// ("target_left_workspace") or when the observation has no target ("target_not_found").
EpisodeResult RunEpisode(const sim_hil::Scenario& scenario, const std::string& suite, int trial,
                         const EpisodeConfig& config, HarnessObserver* source = nullptr, const ActionHook& hook = {},
                         anytime_mcts::PushPlanner* planner = nullptr);

// The same episode through the controller: rt::Controller in lockstep (virtual time) with
// bench::SimRobot, so that every push and grasp happens because the controller moved the emulated
// arm over the virtual CAN bus. The same planner, budget and trial world as RunEpisode; ground
// truth of the settled scene, or with `camera` frames rendered by it through the controller's
// perception thread. Reasons as RunEpisode's, or the mission's fault / timeout reasons.
EpisodeResult RunControllerEpisode(const sim_hil::Scenario& scenario, const std::string& suite, int trial,
                                   const EpisodeConfig& config,
                                   const std::optional<sim_hil::CameraConfig>& camera = std::nullopt);
// The controller configuration such an episode runs (the default drives, the episode's action
// cap, decision budget and push model); a replay of its log runs the same.
rt::ControllerConfig EpisodeControllerConfig(const EpisodeConfig& config);

// The planner an episode uses: anytime_mcts::MakePlanner with the episode's threads, grasp
// threshold, seed and development overrides.
std::unique_ptr<anytime_mcts::PushPlanner> MakeEpisodePlanner(const EpisodeConfig& config, std::uint64_t seed);

// What every episode of `scenario` trial `trial` under `config` starts with: its names and settings.
EpisodeResult EpisodeHeader(const sim_hil::Scenario& scenario, const std::string& suite, int trial,
                            const EpisodeConfig& config);
// The trial's world settings (collision margin, perturbed physics); start poses: Perturbation{trial}.
sim_hil::WorldConfig TrialWorldConfig(const EpisodeConfig& config, int trial);

nlohmann::json ToJson(const EpisodeResult& result);

}  // namespace foresight::bench
