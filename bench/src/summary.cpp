#include "foresight/bench/summary.hpp"

#include "foresight/bench/stats.hpp"
#include "foresight/sim_hil/suites.hpp"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <map>
#include <set>
#include <sstream>
#include <stdexcept>

namespace foresight::bench {
namespace {

// The published figures (docs/benchmark-protocol.md) beside which ours are shown.
struct Published {
  const char* method;
  const char* simple;  // completion | grasp success | actions
  const char* hard;
};
constexpr Published kPublished[] = {
    {"DIPN greedy (published: learned push model, one step)", "100% | 100% | 2.30", "100% | 98.3% | 4.31"},
    {"VFT (published: learned model + MCTS on a GPU, ~2 min per decision)", "100% | 100% | 2.00",
     "100% | 98.8% | 2.45"},
};

// Planners in the order the tables list them; others follow alphabetically.
int PlannerRank(const std::string& key) {
  static const char* kOrder[] = {"mcts", "vft150", "greedy", "grasp-only"};
  const std::string base = key.substr(0, key.find_first_of("+[@"));
  for (int i = 0; i < 4; ++i) {
    if (base == kOrder[i]) return i;
  }
  return 4;
}

template <class T>
T Field(const nlohmann::json& j, const char* key, const std::string& where) {
  if (!j.contains(key)) throw std::runtime_error(where + ": no '" + key + "' in the episode record");
  try {
    return j.at(key).get<T>();
  } catch (const nlohmann::json::exception& e) {
    throw std::runtime_error(where + ": '" + key + "' has the wrong type: " + e.what());
  }
}

std::string MarginText(double mm) {
  char buf[32];
  std::snprintf(buf, sizeof buf, "%g", mm);
  return buf;
}

std::string GroupKey(const EpisodeRow& e) { return e.suite + "@" + MarginText(e.collision_margin_mm) + "mm"; }
std::string PlannerKey(const EpisodeRow& e) {
  const std::string base = e.settings.empty() ? e.planner : e.planner + "[" + e.settings + "]";
  const std::string observed = e.observe == "ground-truth" ? base : base + "+" + e.observe;
  return e.through == "harness" ? observed : observed + "@" + e.through;
}

nlohmann::json ToJson(const RetrievalFigures& f) {
  nlohmann::json j = {{"episodes", f.episodes},
                      {"successes", f.successes},
                      {"completion", f.completion},
                      {"completion_ci95", f.completion_ci95},
                      {"grasp_attempts", f.grasp_attempts},
                      {"grasp_successes", f.grasp_successes},
                      {"grasp_success", f.grasp_success},
                      {"grasp_success_ci95", f.grasp_success_ci95},
                      {"actions_mean", f.actions_mean},
                      {"actions_mean_se", f.actions_mean_se},
                      {"actions_per_episode_mean", f.actions_per_episode_mean},
                      {"actions_per_episode_se", f.actions_per_episode_se},
                      {"actions_per_success_mean", f.actions_per_success_mean},
                      {"decisions", f.decisions},
                      {"decisions_over_budget_plus_5ms", f.decisions_over_budget_plus_5ms},
                      {"decision_ms_p50", f.decision_ms_p50},
                      {"decision_ms_p99", f.decision_ms_p99},
                      {"decision_ms_max", f.decision_ms_max}};
  if (f.through_controller) {
    j["overruns"] = f.overruns;
    j["safety_refusals"] = f.safety_refusals;
    j["discarded_plans"] = f.discarded_plans;
    j["cycle_compute_us_p99"] = f.cycle_compute_us_p99;
  }
  if (f.prediction_episodes > 0) {
    j["prediction_episodes"] = f.prediction_episodes;
    j["prediction_error_mm_mean"] = f.prediction_error_mm_mean;
    j["prediction_error_mm_p90"] = f.prediction_error_mm_p90;
  }
  return j;
}

nlohmann::json ToJson(const PairedFigures& p) {
  return {{"pairs", p.pairs},
          {"actions_per_episode_diff", p.actions_per_episode_diff},
          {"actions_per_episode_diff_se", p.actions_per_episode_diff_se},
          {"actions_per_episode_ratio", p.actions_per_episode_ratio},
          {"actions_per_episode_ratio_se", p.actions_per_episode_ratio_se},
          {"completion_diff", p.completion_diff},
          {"completion_diff_se", p.completion_diff_se}};
}

// One group's episodes, checked to be one configuration and free of duplicates.
struct Group {
  std::vector<EpisodeRow> rows;
  std::set<std::pair<std::string, int>> trials;
};

void Add(Group* g, EpisodeRow row, const std::string& group, const std::string& planner) {
  if (!g->rows.empty()) {
    const EpisodeRow& first = g->rows.front();
    if (first.budget_ms != row.budget_ms || first.threads != row.threads || first.label != row.label) {
      throw std::runtime_error("summarize: " + planner + " on " + group + " mixes configurations ('" + first.label +
                               "' and '" + row.label + "'); summarize them separately");
    }
  }
  if (!g->trials.emplace(row.scene, row.trial).second) {
    throw std::runtime_error("summarize: " + planner + " on " + group + " has scene " + row.scene + " trial " +
                             std::to_string(row.trial) + " twice (overlapping shards?)");
  }
  g->rows.push_back(std::move(row));
}

std::string Row(const std::string& label, const RetrievalFigures& f) {
  char buf[512];
  std::snprintf(
      buf, sizeof buf, "| %s | %d | %.1f%% (%.1f–%.1f) | %.1f%% | %.2f ± %.2f | %.2f ± %.2f | %.1f / %.1f / %.1f |\n",
      label.c_str(), f.episodes, 100.0 * f.completion, 100.0 * f.completion_ci95[0], 100.0 * f.completion_ci95[1],
      100.0 * f.grasp_success, f.actions_mean, f.actions_mean_se, f.actions_per_episode_mean, f.actions_per_episode_se,
      f.decision_ms_p50, f.decision_ms_p99, f.decision_ms_max);
  return buf;
}

}  // namespace

EpisodeRow EpisodeRowFromJson(const nlohmann::json& j, const std::string& where) {
  if (!j.is_object()) throw std::runtime_error(where + ": not an episode record (a JSON object)");
  EpisodeRow e;
  e.suite = Field<std::string>(j, "suite", where);
  e.scene = Field<std::string>(j, "scene", where);
  e.planner = Field<std::string>(j, "planner", where);
  e.label = Field<std::string>(j, "label", where);
  e.settings = Field<std::string>(j, "settings", where);
  e.observe = Field<std::string>(j, "observe", where);
  if (j.contains("through")) e.through = Field<std::string>(j, "through", where);
  if (e.through == "controller") {
    e.overruns = Field<std::int64_t>(j, "overruns", where);
    e.safety_refusals = Field<int>(j, "safety_refusals", where);
    e.discarded_plans = Field<int>(j, "discarded_plans", where);
    e.cycle_compute_us_p99 = Field<double>(j, "cycle_compute_us_p99", where);
    if (j.contains("prediction_error_mm_mean")) {
      e.prediction_error_mm_mean = Field<double>(j, "prediction_error_mm_mean", where);
      e.prediction_error_mm_p90 = Field<double>(j, "prediction_error_mm_p90", where);
    }
  }
  if (e.through != "harness" && e.through != "controller") {
    throw std::runtime_error(where + ": through must be \"harness\" or \"controller\", got \"" + e.through + "\"");
  }
  e.trial = Field<int>(j, "trial", where);
  e.collision_margin_mm = Field<double>(j, "collision_margin_mm", where);
  e.budget_ms = Field<double>(j, "budget_ms", where);
  e.threads = Field<int>(j, "threads", where);
  e.actions = Field<int>(j, "actions", where);
  e.grasp_attempts = Field<int>(j, "grasp_attempts", where);
  e.grasp_successes = Field<int>(j, "grasp_successes", where);
  e.success = Field<bool>(j, "success", where);
  e.decision_ms = Field<std::vector<double>>(j, "decision_ms", where);
  if (e.actions < 0 || e.grasp_attempts < 0 || e.grasp_successes < 0 || e.grasp_successes > e.grasp_attempts ||
      e.grasp_attempts > e.actions) {
    throw std::runtime_error(where + ": inconsistent counts (actions " + std::to_string(e.actions) +
                             ", grasp attempts " + std::to_string(e.grasp_attempts) + ", grasp successes " +
                             std::to_string(e.grasp_successes) + ")");
  }
  return e;
}

RetrievalFigures ComputeFigures(const std::vector<EpisodeRow>& episodes) {
  RetrievalFigures f;
  std::vector<double> actions, success, success_actions, decision_ms, prediction_mean, prediction_p90;
  for (const EpisodeRow& e : episodes) {
    ++f.episodes;
    f.successes += e.success ? 1 : 0;
    f.grasp_attempts += e.grasp_attempts;
    f.grasp_successes += e.grasp_successes;
    actions.push_back(e.actions);
    success.push_back(e.success ? 1.0 : 0.0);
    if (e.success) success_actions.push_back(e.actions);
    for (double ms : e.decision_ms) {
      decision_ms.push_back(ms);
      f.decisions_over_budget_plus_5ms += ms > e.budget_ms + 5.0 ? 1 : 0;
    }
    if (e.through == "controller") {
      f.through_controller = true;
      f.overruns += e.overruns;
      f.safety_refusals += e.safety_refusals;
      f.discarded_plans += e.discarded_plans;
      f.cycle_compute_us_p99 = std::max(f.cycle_compute_us_p99, e.cycle_compute_us_p99);
    }
    if (e.prediction_error_mm_mean) {
      prediction_mean.push_back(*e.prediction_error_mm_mean);
      prediction_p90.push_back(*e.prediction_error_mm_p90);
    }
  }
  f.prediction_episodes = static_cast<int>(prediction_mean.size());
  if (f.prediction_episodes > 0)
    f.prediction_error_mm_mean = Mean(prediction_mean), f.prediction_error_mm_p90 = Mean(prediction_p90);
  f.completion = f.episodes ? static_cast<double>(f.successes) / f.episodes : 0.0;
  f.completion_ci95 = WilsonInterval95(f.successes, f.episodes);
  f.grasp_success = f.grasp_attempts ? static_cast<double>(f.grasp_successes) / f.grasp_attempts : 0.0;
  f.grasp_success_ci95 = WilsonInterval95(f.grasp_successes, f.grasp_attempts);
  const Ratio published = RatioOfSums(actions, success);
  f.actions_mean = published.value, f.actions_mean_se = published.se;
  f.actions_per_episode_mean = Mean(actions), f.actions_per_episode_se = StandardError(actions);
  f.actions_per_success_mean = Mean(success_actions);
  f.decisions = static_cast<int>(decision_ms.size());
  f.decision_ms_p50 = Median(decision_ms);
  f.decision_ms_p99 = Percentile(decision_ms, 99);
  f.decision_ms_max = Percentile(decision_ms, 100);
  return f;
}

PairedFigures ComparePaired(const std::vector<EpisodeRow>& a, const std::vector<EpisodeRow>& b) {
  std::map<std::pair<std::string, int>, const EpisodeRow*> by_trial;
  for (const EpisodeRow& e : b) by_trial[{e.scene, e.trial}] = &e;
  std::vector<double> actions_a, actions_b, actions_diff, completion_diff;
  for (const EpisodeRow& e : a) {
    const auto it = by_trial.find({e.scene, e.trial});
    if (it == by_trial.end()) continue;
    actions_a.push_back(e.actions), actions_b.push_back(it->second->actions);
    actions_diff.push_back(e.actions - it->second->actions);
    completion_diff.push_back((e.success ? 1.0 : 0.0) - (it->second->success ? 1.0 : 0.0));
  }
  PairedFigures p;
  p.pairs = static_cast<int>(actions_diff.size());
  p.actions_per_episode_diff = Mean(actions_diff), p.actions_per_episode_diff_se = StandardError(actions_diff);
  const Ratio r = RatioOfSums(actions_a, actions_b);
  p.actions_per_episode_ratio = r.value, p.actions_per_episode_ratio_se = r.se;
  p.completion_diff = Mean(completion_diff), p.completion_diff_se = StandardError(completion_diff);
  return p;
}

nlohmann::json Summarize(const std::vector<nlohmann::json>& records, std::string* markdown) {
  std::map<std::string, std::map<std::string, Group>> groups;
  for (std::size_t i = 0; i < records.size(); ++i) {
    EpisodeRow row = EpisodeRowFromJson(records[i], "record " + std::to_string(i + 1));
    const std::string group = GroupKey(row), planner = PlannerKey(row);
    Add(&groups[group][planner], std::move(row), group, planner);
  }
  nlohmann::json out = {{"suites", nlohmann::json::object()}, {"paired", nlohmann::json::object()}};
  // As [key, definition] pairs, so that no object but a figures row holds a figure's key.
  out["definitions"] = nlohmann::json::array(
      {{"actions_mean",
        "all episodes' actions / successful episodes (VFT's evaluation script); SE by the delta method"},
       {"actions_per_episode_mean", "all episodes' actions / episodes; SE of the mean"},
       {"completion", "successful episodes / episodes; 95% Wilson interval"},
       {"cycle_compute_us_p99",
        "through the controller: the largest per-episode 99th percentile of the control cycle's "
        "own work (Read to Write, wall clock)"},
       {"grasp_success", "grasps that lifted the target / grasp attempts"},
       {"paired", "a - b over the trials both planners ran (same scene, same trial seed)"},
       {"prediction_error_mm_mean",
        "through the controller: per episode, the mean distance (mm) in the table plane "
        "between where the planner's push model put an object after a push and where the "
        "next observation showed it, over every push of the episode and every object the "
        "model moved or that moved (more than 2 mm or 2 degrees), objects the observation "
        "lacked left out; the row's figure is the mean over the episodes that have one"},
       {"prediction_error_mm_p90",
        "the 90th percentile (linear interpolation) of the same distances per episode; the "
        "row's figure is the mean over the episodes that have one"},
       {"standard_errors", "over episodes, the scenes held fixed"}});
  std::ostringstream md;
  for (const auto& [group, planners] : groups) {
    std::vector<std::string> order;
    for (const auto& [name, g] : planners) order.push_back(name);
    std::stable_sort(order.begin(), order.end(),
                     [](const std::string& x, const std::string& y) { return PlannerRank(x) < PlannerRank(y); });
    const EpisodeRow& any = planners.begin()->second.rows.front();
    const std::string role(sim_hil::SuiteRoleName(sim_hil::RoleOf(any.suite)));
    md << "\n### " << any.suite << ", collision margin " << MarginText(any.collision_margin_mm) << " mm (" << role
       << " suite)\n\n"
       << "| method | episodes | completion (95% CI) | grasp success | actions ± SE | actions per episode ± SE | "
          "decision ms median / p99 / max |\n|---|---|---|---|---|---|---|\n";
    for (const std::string& name : order) {
      const Group& g = planners.at(name);
      const RetrievalFigures f = ComputeFigures(g.rows);
      const EpisodeRow& first = g.rows.front();
      nlohmann::json j = ToJson(f);
      j["label"] = first.label;
      j["role"] = role;
      j["collision_margin_mm"] = first.collision_margin_mm;
      j["budget_ms"] = first.budget_ms;
      j["threads"] = first.threads;
      j["observe"] = first.observe;
      j["through"] = first.through;
      out["suites"][group][name] = j;
      md << Row("Foresight " + first.label + (first.observe == "ground-truth" ? "" : ", observed by " + first.observe) +
                    (first.through == "controller" ? ", through the controller" : ""),
                f);
      if (f.through_controller) {
        char line[256];
        std::snprintf(line, sizeof line,
                      "| (through the controller: %lld overrun(s), %d safety refusal(s), %d discarded plan(s), "
                      "cycle compute p99 %.0f us at most) | | | | | | |\n",
                      static_cast<long long>(f.overruns), f.safety_refusals, f.discarded_plans, f.cycle_compute_us_p99);
        md << line;
      }
      if (f.prediction_episodes > 0) {
        char line[256];
        std::snprintf(
            line, sizeof line,
            "| (push model against the world: error %.1f mm mean, %.1f mm p90, over %d episode(s)) | | | | | | |\n",
            f.prediction_error_mm_mean, f.prediction_error_mm_p90, f.prediction_episodes);
        md << line;
      }
    }
    for (const Published& p : kPublished) {
      const bool hard = any.suite == "vft-hard", simple = any.suite == "vft-simple";
      if (hard || simple) md << "| " << p.method << " | | " << (hard ? p.hard : p.simple) << " | | |\n";
    }
    // Paired differences, each planner against every one listed after it.
    for (std::size_t x = 0; x < order.size(); ++x) {
      for (std::size_t y = x + 1; y < order.size(); ++y) {
        const PairedFigures p = ComparePaired(planners.at(order[x]).rows, planners.at(order[y]).rows);
        if (p.pairs == 0) continue;
        out["paired"][group][order[x] + "-" + order[y]] = ToJson(p);
        char line[512];
        std::snprintf(
            line, sizeof line,
            "\n%s − %s on the same %d trials: actions per episode %+.3f ± %.3f (ratio %.3f ± %.3f), completion "
            "%+.1f ± %.1f points\n",
            order[x].c_str(), order[y].c_str(), p.pairs, p.actions_per_episode_diff, p.actions_per_episode_diff_se,
            p.actions_per_episode_ratio, p.actions_per_episode_ratio_se, 100.0 * p.completion_diff,
            100.0 * p.completion_diff_se);
        md << line;
      }
    }
  }
  if (markdown) *markdown = md.str();
  return out;
}

}  // namespace foresight::bench
