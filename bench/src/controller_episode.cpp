#include "foresight/bench/retrieval.hpp"
#include "foresight/bench/sim_robot.hpp"
#include "foresight/models/data_files.hpp"
#include "foresight/rt/controller.hpp"
#include "foresight/rt/robot_config.hpp"

#include <filesystem>

namespace foresight::bench {
namespace {

// The moved objects' prediction errors of one checked push (rt::ObjectPrediction::Moved).
void AddPredictionErrors(const rt::PushPrediction& prediction, EpisodeResult* r) {
  if (!prediction.checked) return;
  for (const rt::ObjectPrediction& o : prediction.objects) {
    if (!o.Moved()) continue;
    if (o.observed) r->prediction_error_mm.push_back(1000.0 * o.error_m);
    if (!o.observed) ++r->prediction_unobserved;
  }
}

}  // namespace

rt::ControllerConfig EpisodeControllerConfig(const EpisodeConfig& config) {
  rt::ControllerConfig cc;
  cc.devices = drivers::LoadDeviceConfig(models::DataConfigFile("drives.yaml"));
  cc.mission.max_actions = config.max_actions;
  cc.mission.budget =
      anytime_mcts::DecisionBudget(config.planner, config.budget_ms, config.iteration_budget, config.model_call_budget);
  cc.mission.push_params = config.params;  // the planner's model predicts each push
  return cc;
}

EpisodeResult RunControllerEpisode(const sim_hil::Scenario& scenario, const std::string& suite, int trial,
                                   const EpisodeConfig& config, const std::optional<sim_hil::CameraConfig>& camera) {
  EpisodeResult r = EpisodeHeader(scenario, suite, trial, config);
  r.through = "controller";
  if (camera) r.observe = "perception";
  sim_hil::ReferenceWorld world(scenario, TrialWorldConfig(config, trial),
                                sim_hil::Perturbation{static_cast<std::uint64_t>(trial)});
  const std::unique_ptr<anytime_mcts::PushPlanner> planner =
      MakeEpisodePlanner(config, static_cast<std::uint64_t>(trial));

  const rt::ControllerConfig cc = EpisodeControllerConfig(config);
  // Perceived objects are planned with the world's collision margin, as the harness plans them.
  std::optional<rt::CameraObserverConfig> seeing;
  if (camera) seeing = rt::CameraObserverSettings(rt::CameraSourceConfig{}, config.collision_margin_m);
  SimulatedCell cell(world, cc, *planner, static_cast<std::uint64_t>(trial) + 1, seeing,
                     camera.value_or(sim_hil::CameraConfig{}));
  const rt::ControllerReport report = cell.controller().Run();
  const SimRobot& robot = cell.robot();

  const rt::MissionResult& m = report.mission;
  r.actions = m.actions;
  r.pushes = m.pushes;
  r.grasp_attempts = m.grasp_attempts;
  r.grasp_successes = m.grasp_successes;
  r.success = m.success;
  r.reason = m.reason;
  for (const rt::MissionAction& a : m.log) {
    r.decision_ms.push_back(a.decision_ms);
    r.action_done_ns.push_back(a.done_ns);
    if (!a.refused.empty()) r.refusals.push_back(a.refused);
    r.action_observed_ns.push_back(a.observed_ns);
    r.decision_iterations.push_back(a.iterations);
    r.decision_model_calls.push_back(a.model_calls);
    if (a.grasp) {
      GraspRecord g;
      g.pose = a.planned.pose_W;
      g.score = a.planned.score;
      g.success = a.held;
      g.opening_m = a.planned.opening_m;
      r.grasp_records.push_back(g);
    } else {
      PushRecord p;
      p.push = a.push;
      r.push_records.push_back(p);
      AddPredictionErrors(a.prediction, &r);
    }
  }
  r.discarded_plans = m.discarded_plans;
  r.safety_refusals = m.safety_refusals;
  const std::string refused = "safety_refused: ";
  if (m.reason.rfind(refused, 0) == 0) r.refusals.push_back(m.reason.substr(refused.size()));
  r.cycles = report.cycle.cycles;
  r.overruns = report.cycle.overruns;
  r.motion_s = robot.motion_s();
  r.cycle_compute_us_p99 = report.cycle_compute_us_p99;
  r.frames_hash = robot.frames_hash();
  return r;
}

}  // namespace foresight::bench
