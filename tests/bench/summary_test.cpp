#include "foresight/bench/summary.hpp"

#include <gtest/gtest.h>

#include <cmath>

namespace foresight::bench {
namespace {

nlohmann::json Record(const std::string& planner, const std::string& scene, int trial, int actions, bool success,
                      int grasp_attempts = 1, int grasp_successes = -1, const std::string& suite = "vft-hard",
                      double margin_mm = 1.0) {
  return {{"suite", suite},
          {"scene", scene},
          {"planner", planner},
          {"label", planner + " label"},
          {"settings", ""},
          {"observe", "ground-truth"},
          {"trial", trial},
          {"collision_margin_mm", margin_mm},
          {"budget_ms", 200.0},
          {"threads", 2},
          {"actions", actions},
          {"grasp_attempts", grasp_attempts},
          {"grasp_successes", grasp_successes < 0 ? (success ? 1 : 0) : grasp_successes},
          {"success", success},
          {"decision_ms", {10.0, 190.0, 210.0}}};
}

// Four MCTS episodes (2, 3, 2 actions, then a 15-action failure) and greedy on the same trials.
std::vector<nlohmann::json> Episodes() {
  return {Record("mcts", "a", 0, 2, true),      Record("mcts", "a", 1, 3, true),
          Record("mcts", "b", 0, 2, true),      Record("mcts", "b", 1, 15, false, 3),
          Record("greedy", "a", 0, 3, true),    Record("greedy", "a", 1, 3, true),
          Record("greedy", "b", 0, 4, true, 2), Record("greedy", "b", 1, 15, false, 2)};
}

TEST(Summarize, KnownEpisodesGiveKnownFigures) {
  std::string md;
  const nlohmann::json s = Summarize(Episodes(), &md);
  const nlohmann::json& m = s["suites"]["vft-hard@1mm"]["mcts"];
  EXPECT_EQ(m["episodes"], 4);
  EXPECT_DOUBLE_EQ(m["completion"].get<double>(), 0.75);
  // VFT's definition: all 22 actions over 3 successes; per episode 22 / 4; successes alone 7 / 3.
  EXPECT_DOUBLE_EQ(m["actions_mean"].get<double>(), 22.0 / 3.0);
  EXPECT_DOUBLE_EQ(m["actions_per_episode_mean"].get<double>(), 5.5);
  EXPECT_DOUBLE_EQ(m["actions_per_success_mean"].get<double>(), 7.0 / 3.0);
  EXPECT_GT(m["actions_mean_se"].get<double>(), 0.0);
  EXPECT_DOUBLE_EQ(m["grasp_success"].get<double>(), 3.0 / 6.0);
  EXPECT_EQ(m["grasp_attempts"], 6);
  EXPECT_EQ(m["decisions"], 12);
  EXPECT_EQ(m["decisions_over_budget_plus_5ms"], 4);
  EXPECT_DOUBLE_EQ(m["decision_ms_max"].get<double>(), 210.0);
  EXPECT_DOUBLE_EQ(m["collision_margin_mm"].get<double>(), 1.0);
  EXPECT_EQ(m["role"], "report");
  EXPECT_EQ(m["label"], "mcts label");
  const auto ci = m["completion_ci95"].get<std::vector<double>>();
  EXPECT_LT(ci[0], 0.75);
  EXPECT_GT(ci[1], 0.75);
  // Paired on the same four trials: differences -1, 0, -2, 0.
  const nlohmann::json& p = s["paired"]["vft-hard@1mm"]["mcts-greedy"];
  EXPECT_EQ(p["pairs"], 4);
  EXPECT_DOUBLE_EQ(p["actions_per_episode_diff"].get<double>(), -0.75);
  EXPECT_NEAR(p["actions_per_episode_diff_se"].get<double>(),
              std::sqrt((0.0625 + 0.5625 + 1.5625 + 0.5625) / 3.0 / 4.0), 1e-12);
  EXPECT_DOUBLE_EQ(p["actions_per_episode_ratio"].get<double>(), 22.0 / 25.0);
  EXPECT_DOUBLE_EQ(p["completion_diff"].get<double>(), 0.0);
  EXPECT_NE(md.find("### vft-hard, collision margin 1 mm (report suite)"), std::string::npos) << md;
  EXPECT_NE(md.find("| Foresight mcts label | 4 | 75.0%"), std::string::npos) << md;
  EXPECT_NE(md.find("mcts − greedy on the same 4 trials: actions per episode -0.750"), std::string::npos) << md;
  EXPECT_NE(md.find("VFT (published"), std::string::npos);
  // Only figure rows hold figure keys (readers find rows by them).
  ASSERT_TRUE(s["definitions"].is_array());
  EXPECT_EQ(s["definitions"][0][0], "actions_mean");
}

TEST(Summarize, ShardsMergeToTheWholeAndMarginsStayApart) {
  std::vector<nlohmann::json> all = Episodes(), reordered;
  for (std::size_t i = 1; i < all.size(); i += 2) reordered.push_back(all[i]);
  for (std::size_t i = 0; i < all.size(); i += 2) reordered.push_back(all[i]);
  EXPECT_EQ(Summarize(all, nullptr)["suites"], Summarize(reordered, nullptr)["suites"]);
  all.push_back(Record("mcts", "a", 0, 4, true, 1, 1, "vft-hard", 0.0));
  const nlohmann::json s = Summarize(all, nullptr);
  EXPECT_EQ(s["suites"]["vft-hard@0mm"]["mcts"]["episodes"], 1);
  EXPECT_EQ(s["suites"]["vft-hard@1mm"]["mcts"]["episodes"], 4);
}

TEST(Summarize, RefusesDuplicatesMixedConfigurationsAndBadRecords) {
  std::vector<nlohmann::json> dup = Episodes();
  dup.push_back(Record("mcts", "b", 1, 2, true));
  try {
    Summarize(dup, nullptr);
    FAIL();
  } catch (const std::runtime_error& e) {
    EXPECT_STREQ(e.what(), "summarize: mcts on vft-hard@1mm has scene b trial 1 twice (overlapping shards?)");
  }
  std::vector<nlohmann::json> mixed = Episodes();
  nlohmann::json other = Record("mcts", "c", 0, 2, true);
  other["label"] = "MCTS, 50 ms";
  mixed.push_back(other);
  try {
    Summarize(mixed, nullptr);
    FAIL();
  } catch (const std::runtime_error& e) {
    EXPECT_STREQ(
        e.what(),
        "summarize: mcts on vft-hard@1mm mixes configurations ('mcts label' and 'MCTS, 50 ms'); summarize them "
        "separately");
  }
  nlohmann::json old = Record("mcts", "a", 0, 2, true);
  old.erase("collision_margin_mm");
  try {
    EpisodeRowFromJson(old, "part0.jsonl:7");
    FAIL();
  } catch (const std::runtime_error& e) {
    EXPECT_STREQ(e.what(), "part0.jsonl:7: no 'collision_margin_mm' in the episode record");
  }
  nlohmann::json bad = Record("mcts", "a", 0, 2, true, 3, 1);
  EXPECT_THROW(EpisodeRowFromJson(bad, "x"), std::runtime_error);  // 3 grasp attempts in 2 actions
}

TEST(Summarize, ControllerRowsStandApartWithTheirOwnFigures) {
  std::vector<nlohmann::json> records;
  for (int trial = 0; trial < 2; ++trial) {
    records.push_back(Record("mcts", "a", trial, 2, true));
    nlohmann::json c = Record("mcts", "a", trial, trial == 0 ? 2 : 3, true);
    c["through"] = "controller";
    c["overruns"] = trial;
    c["safety_refusals"] = 1;
    c["discarded_plans"] = 0;
    c["cycle_compute_us_p99"] = trial == 0 ? 12.0 : 31.0;
    records.push_back(c);
  }
  const nlohmann::json out = Summarize(records, nullptr);
  const nlohmann::json& group = out["suites"]["vft-hard@1mm"];
  ASSERT_TRUE(group.contains("mcts") && group.contains("mcts@controller"));
  const nlohmann::json& c = group["mcts@controller"];
  EXPECT_EQ(c["through"], "controller");
  EXPECT_EQ(c["overruns"], 1);
  EXPECT_EQ(c["safety_refusals"], 2);
  EXPECT_EQ(c["cycle_compute_us_p99"], 31.0);
  EXPECT_DOUBLE_EQ(c["actions_mean"].get<double>(), 2.5);
  EXPECT_FALSE(group["mcts"].contains("overruns"));
  // The comparison with the harness on the same trials.
  EXPECT_DOUBLE_EQ(out["paired"]["vft-hard@1mm"]["mcts-mcts@controller"]["actions_per_episode_diff"].get<double>(),
                   -0.5);
  // A controller record without its figures is refused, naming the key.
  records.back().erase("overruns");
  EXPECT_THROW(Summarize(records, nullptr), std::runtime_error);
}

TEST(Summarize, ThePushModelsErrorIsTheMeanOverTheControllerEpisodesThatHaveOne) {
  std::vector<nlohmann::json> records;
  const double means[] = {4.0, 8.0, -1.0}, p90s[] = {9.0, 15.0, -1.0};  // the third: a grasp at once
  for (int trial = 0; trial < 3; ++trial) {
    nlohmann::json c = Record("mcts", "a", trial, 2, true);
    c["through"] = "controller";
    c["overruns"] = 0;
    c["safety_refusals"] = 0;
    c["discarded_plans"] = 0;
    c["cycle_compute_us_p99"] = 10.0;
    if (means[trial] >= 0.0) c["prediction_error_mm_mean"] = means[trial], c["prediction_error_mm_p90"] = p90s[trial];
    records.push_back(c);
  }
  records.push_back(Record("mcts", "a", 0, 2, true));  // a harness record: no prediction figures
  std::string md;
  const nlohmann::json out = Summarize(records, &md);
  const nlohmann::json& c = out["suites"]["vft-hard@1mm"]["mcts@controller"];
  EXPECT_EQ(c["prediction_episodes"], 2);
  EXPECT_DOUBLE_EQ(c["prediction_error_mm_mean"].get<double>(), 6.0);
  EXPECT_DOUBLE_EQ(c["prediction_error_mm_p90"].get<double>(), 12.0);
  EXPECT_FALSE(out["suites"]["vft-hard@1mm"]["mcts"].contains("prediction_error_mm_mean"));
  EXPECT_NE(md.find("push model against the world: error 6.0 mm mean, 12.0 mm p90, over 2 episode(s)"),
            std::string::npos)
      << md;
  bool defined = false;
  for (const nlohmann::json& d : out["definitions"]) defined = defined || d[0] == "prediction_error_mm_p90";
  EXPECT_TRUE(defined);
  // A mistyped figure is refused, naming the key.
  records[0]["prediction_error_mm_p90"] = "9";
  EXPECT_THROW(Summarize(records, nullptr), std::runtime_error);
}

TEST(ComputeFigures, NoSuccessLeavesTheActionsFigureUndefined) {
  const RetrievalFigures f = ComputeFigures({EpisodeRowFromJson(Record("mcts", "a", 0, 15, false, 2), "x")});
  EXPECT_EQ(f.completion, 0.0);
  EXPECT_TRUE(std::isnan(f.actions_mean));
  EXPECT_EQ(f.actions_per_episode_mean, 15.0);
}

}  // namespace
}  // namespace foresight::bench
