#include "foresight/bench/calibration.hpp"

#include "foresight/anytime_mcts/candidates.hpp"
#include "foresight/models/optimize.hpp"
#include "foresight/models/random.hpp"
#include "foresight/sim_hil/ground_truth.hpp"
#include "foresight/sim_hil/scene_generator.hpp"

#include <cmath>
#include <cstdio>
#include <sstream>

namespace foresight::bench {
namespace {

double Huber(double x) { return std::abs(x) <= 1.0 ? 0.5 * x * x : std::abs(x) - 0.5; }

sim_hil::Scenario SingleObject(models::ShapeClass shape, double yaw) {
  sim_hil::Scenario s;
  s.source = "calibration-single";
  sim_hil::SceneObject o;
  o.shape = shape;
  o.rgb = sim_hil::kTargetRgb;
  o.p_W = {0.5, 0.0, 0.5 * models::GetShape(shape).height_m + 0.001};
  o.rpy_rad = {0.0, 0.0, yaw};
  o.line = 1;
  s.objects.push_back(o);
  return s;
}

}  // namespace

CalibrationData CollectCalibrationData(const CalibrationOptions& opt) {
  CalibrationData data;
  models::RandomStream rng(models::HashKeys(opt.seed, 0xca11b));
  const EnsembleConfig single_ensemble{1};
  const EnsembleConfig multi_ensemble{opt.ensemble_runs};

  // Single objects: pushes from all around, at offsets across the contacted face.
  for (const models::ShapeDef& shape : models::BuiltinShapes()) {
    for (int k = 0; k < opt.singles_per_shape; ++k) {
      sim_hil::ReferenceWorld world(SingleObject(shape.shape_class, rng.Uniform(-models::kPi, models::kPi)));
      const sim_hil::WorldState start = world.Save();
      auto before = std::make_shared<const models::PlanarWorld>(sim_hil::ObservePlanar(world));
      const double dir = rng.Uniform(-models::kPi, models::kPi);
      const models::Vec2 d(std::cos(dir), std::sin(dir)), t(-d.y(), d.x());
      const models::Vec2 c = before->state.pose(0).Translation();
      const models::Push push{c - 0.07 * d + rng.Uniform(-0.03, 0.03) * t, dir, rng.Uniform(0.05, 0.12), 0.01};
      data.single.push_back(
          RunPushEnsemble(world, start, before, push, single_ensemble, opt.seed + static_cast<std::uint64_t>(k)));
    }
    if (opt.verbose)
      std::printf("  collected %d single pushes of %s\n", opt.singles_per_shape, std::string(shape.name).c_str());
  }

  // Packed scenes: candidate pushes the planner would consider.
  anytime_mcts::CandidateConfig cand;
  cand.lengths_m = {0.08, 0.0, 0.0, 0.0};
  for (int s = 0; s < opt.multi_scenes; ++s) {
    sim_hil::SceneGeneratorConfig gen;
    gen.min_objects = 3;
    gen.max_objects = 9;
    sim_hil::ReferenceWorld world(sim_hil::GeneratePackedScene(opt.seed + static_cast<std::uint64_t>(s), gen));
    const sim_hil::WorldState start = world.Save();
    auto before = std::make_shared<const models::PlanarWorld>(sim_hil::ObservePlanar(world));
    const models::PushModel model(before->scene, models::DefaultPushParams());
    auto candidates = std::make_unique<anytime_mcts::CandidateList>();
    anytime_mcts::GenerateCandidates(model, before->state, cand, nullptr, candidates.get());
    for (int k = 0; k < opt.pushes_per_multi_scene && candidates->size > 0; ++k) {
      const auto& c = candidates->items[rng.Below(static_cast<std::uint64_t>(candidates->size))];
      data.multi.push_back(RunPushEnsemble(world, start, before, c.push, multi_ensemble,
                                           opt.seed * 7 + static_cast<std::uint64_t>(s * 10 + k)));
    }
  }
  if (opt.verbose) std::printf("  collected %zu pushes in %d packed scenes\n", data.multi.size(), opt.multi_scenes);
  return data;
}

double DatasetLoss(const std::vector<PushSample>& samples, const models::PushParams& params,
                   const models::PushModelConfig& config) {
  double loss = 0.0;
  for (const PushSample& s : samples) {
    const models::PushModel model(s.before->scene, params, {}, config);
    models::PlanarState predicted;
    const models::PushOutcome out = model.Predict(s.before->state, s.push, &predicted);
    for (int i = 0; i < s.scene_objects; ++i) {
      const bool bullet_moved = ObjectStats(s, i).moved_fraction > 0.5;
      if (!bullet_moved && !(out.moved_mask & (1u << i))) continue;
      const ObjectError e = PredictionError(s, predicted, i);
      loss += Huber(e.pos_m / 0.002) + Huber(e.rot_rad / (2.0 * models::kRadPerDeg));
    }
  }
  return loss / static_cast<double>(std::max<std::size_t>(samples.size(), 1));
}

models::PushParams FitPushParams(const CalibrationData& data, const models::PushParams& start,
                                 const CalibrationOptions& opt, std::string* log) {
  models::PushParams p = start;
  std::ostringstream out;
  auto block = [&](const std::string& name, const std::vector<PushSample>& samples, std::vector<double*> vars,
                   const std::vector<double>& scale, const std::vector<double>& lo, const std::vector<double>& hi) {
    std::vector<double> x0;
    x0.reserve(vars.size());
    for (double* v : vars) x0.push_back(*v);
    const double before = DatasetLoss(samples, p);
    auto f = [&](const std::vector<double>& x) {
      for (std::size_t i = 0; i < vars.size(); ++i) *vars[i] = x[i];
      return DatasetLoss(samples, p);
    };
    models::MinimizeOptions mo;
    mo.max_evaluations = 60 * static_cast<int>(vars.size());
    mo.initial_step = 0.3;
    const models::MinimizeResult r = models::NelderMead(f, x0, scale, lo, hi, mo);
    for (std::size_t i = 0; i < vars.size(); ++i) *vars[i] = r.x[i];
    out << "  " << name << ": loss " << before << " -> " << r.value << " (" << r.evaluations << " evaluations)\n";
    if (opt.verbose) std::printf("  fit %-28s loss %.4f -> %.4f\n", name.c_str(), before, r.value);
  };
  for (int round = 0; round < opt.rounds; ++round) {
    block("global single-object", data.single, {&p.pusher_object_friction, &p.pusher_inflation_m, &p.post_push_slide_m},
          {0.2, 0.001, 0.001}, {0.05, 0.0, 0.0}, {1.5, 0.004, 0.01});
    for (const models::ShapeDef& shape : models::BuiltinShapes()) {
      std::vector<PushSample> mine;
      for (const PushSample& s : data.single) {
        if (s.before->scene.objects[0].shape_class == shape.shape_class) mine.push_back(s);
      }
      models::ShapeFriction& f = p.For(shape.shape_class);
      if (shape.symmetry_order == 1) {
        block(std::string(shape.name), mine, {&f.torsion_radius_m, &f.cop_offset_m.x(), &f.cop_offset_m.y()},
              {0.01, 0.003, 0.003}, {0.005, -0.02, -0.02}, {0.12, 0.02, 0.02});
      } else {
        block(std::string(shape.name), mine, {&f.torsion_radius_m}, {0.01}, {0.005}, {0.12});
      }
    }
    block("object-object friction", data.multi, {&p.object_object_friction}, {0.1}, {0.02}, {1.0});
  }
  if (log) *log += out.str();
  return p;
}

}  // namespace foresight::bench
