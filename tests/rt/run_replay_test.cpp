// Record and replay: an episode through the controller in lockstep (the simulated robot, an
// iteration budget), recorded to MCAP, then run again on the log alone.
#include "foresight/rt/run_replay.hpp"

#include "foresight/bench/replay_bench.hpp"
#include "foresight/bench/retrieval.hpp"
#include "foresight/bench/sim_robot.hpp"
#include "foresight/drivers/device_config.hpp"
#include "foresight/rt/run_recorder.hpp"
#include "foresight/sim_hil/suites.hpp"

#include <gtest/gtest.h>
#include <nlohmann/json.hpp>
#include <opencv2/core.hpp>

#include <fstream>
#include <iterator>
#include <map>
#include <optional>
#include <set>

namespace foresight::rt {
namespace {

bench::EpisodeConfig Deterministic(std::uint64_t) {
  bench::EpisodeConfig c;
  c.planner = anytime_mcts::PlannerKind::kMcts;
  c.iteration_budget = 40;
  c.threads = 1;
  c.collision_margin_m = 0.001;
  return c;
}

ControllerConfig ControllerFor(const bench::EpisodeConfig& e) { return bench::EpisodeControllerConfig(e); }

// One episode of the first simple scene through the controller, recorded once for the tests of
// this process (the binary runs as one ctest test) and removed when they have run.
class RecordedEpisode : public ::testing::Test {
 protected:
  static const bench::RecordedRun& Recorded() {
    if (!run_) {
      const sim_hil::Scenario scene = sim_hil::LoadScenario(sim_hil::SuiteFiles("vft-simple")[0]);
      run_ = bench::RecordControllerEpisode(scene, 0, Deterministic(0), std::nullopt,
                                            std::filesystem::temp_directory_path() / "foresight-replay-test.mcap");
    }
    return *run_;
  }
  static void TearDownTestSuite() {
    if (run_) std::filesystem::remove(run_->path);
    run_.reset();
  }

 private:
  static inline std::optional<bench::RecordedRun> run_;
};

TEST_F(RecordedEpisode, ReplaysBitIdentically) {
  const bench::RecordedRun& rec = Recorded();
  ASSERT_TRUE(rec.mission.success) << rec.mission.reason;
  EXPECT_EQ(rec.can_entries_dropped, 0u);
  const RunLog log = ReadRunLog(rec.path);
  EXPECT_FALSE(log.damage);
  EXPECT_GT(log.sent.size(), 1000u);
  EXPECT_EQ(log.decisions.size(), static_cast<std::size_t>(rec.mission.actions));
  // A fresh planner of the same seed plans every decision again.
  const bench::EpisodeConfig e = Deterministic(0);
  const auto planner = bench::MakeEpisodePlanner(e, 0);
  const ReplayResult r = Replay(log, ControllerFor(e), planner.get());
  EXPECT_TRUE(r.identical()) << (r.divergence ? r.divergence->channel + ": " + r.divergence->expected + " / " +
                                                    r.divergence->actual
                                              : r.stopped + r.unused);
  EXPECT_EQ(r.frames_checked, log.sent.size());
  EXPECT_EQ(r.plans_checked, log.decisions.size());
}

TEST_F(RecordedEpisode, AnotherPlannerOrAChangedFrameIsReportedAtItsFirstDifference) {
  RunLog log = ReadRunLog(Recorded().path);
  const bench::EpisodeConfig e = Deterministic(0);
  // A planner of another seed: its first plan is not the recorded one.
  const auto other = bench::MakeEpisodePlanner(e, 5);
  const ReplayResult planned = Replay(log, ControllerFor(e), other.get());
  ASSERT_TRUE(planned.divergence);
  EXPECT_EQ(planned.divergence->channel, kTopicDecisions);
  // One recorded frame sent changed: the replay stops at that frame, naming both versions.
  const auto same = bench::MakeEpisodePlanner(e, 0);
  const std::size_t k = log.sent.size() / 2;
  log.sent[k].frame.data[0] ^= 0x01;
  if (log.sent[k].frame.dlc == 0) log.sent[k].frame.dlc = 1;
  const ReplayResult r = Replay(log, ControllerFor(e), same.get());
  ASSERT_TRUE(r.divergence);
  EXPECT_EQ(r.divergence->channel, kTopicCanTx);
  EXPECT_EQ(r.divergence->t_ns, log.sent[k].t_ns);
  EXPECT_NE(r.divergence->expected, r.divergence->actual);
}

TEST_F(RecordedEpisode, ALogCutShortOrDamagedReplaysWhatPrecedesTheDamage) {
  std::ifstream in(Recorded().path, std::ios::binary);
  std::vector<char> bytes((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());
  in.close();
  // Cut in the middle: the log of a run whose machine lost power.
  const std::filesystem::path cut = std::filesystem::temp_directory_path() / "foresight-replay-test-cut.mcap";
  std::ofstream(cut, std::ios::binary).write(bytes.data(), static_cast<std::streamsize>(bytes.size() / 2));
  const RunLog log = ReadRunLog(cut);
  ASSERT_TRUE(log.damage);
  EXPECT_NE(log.damage->message.find("foresight-replay-test-cut.mcap"), std::string::npos) << log.damage->message;
  EXPECT_GT(log.sent.size(), 100u);
  const bench::EpisodeConfig e = Deterministic(0);
  const auto planner = bench::MakeEpisodePlanner(e, 0);
  const ReplayResult r = Replay(log, ControllerFor(e), planner.get());
  EXPECT_TRUE(r.identical()) << (r.divergence ? r.divergence->channel + ": " + r.divergence->expected + " / " +
                                                    r.divergence->actual
                                              : "");
  EXPECT_TRUE(r.damaged_log);
  EXPECT_EQ(r.frames_checked, log.sent.size());
  std::filesystem::remove(cut);
}

TEST(ControllerProfile, SeesEachDecisionEachMotionAndTheMissionsPhases) {
  const bench::EpisodeConfig e = Deterministic(0);
  const sim_hil::Scenario scene = sim_hil::LoadScenario(sim_hil::SuiteFiles("vft-simple")[0]);
  sim_hil::ReferenceWorld world(scene, bench::TrialWorldConfig(e, 0), sim_hil::Perturbation{0});
  const auto planner = bench::MakeEpisodePlanner(e, 0);
  ControllerConfig cc = ControllerFor(e);
  cc.trace = true;
  bench::SimulatedCell cell(world, cc, *planner, 1);
  const MissionResult m = cell.controller().Run().mission;
  ASSERT_TRUE(m.success) << m.reason;
  // Each decision, and each action's motion from the frame it was planned on.
  const ControllerProfile& p = cell.controller().profile();
  const auto actions = static_cast<std::uint64_t>(m.actions);
  EXPECT_EQ(p.decision.Snapshot().count, actions);
  EXPECT_EQ(p.data_age.Snapshot().count, actions);
  EXPECT_EQ(p.end_to_end.Snapshot().count, actions);
  EXPECT_GT(p.cycle_compute.Snapshot().count, 1000u);
  EXPECT_EQ(p.cycle_wakeup.Snapshot().count, 0u);  // lockstep: a virtual clock wakes exactly
  std::vector<TraceRecord> mission;
  p.mission_ring->DrainInto(mission);
  std::set<std::string> phases;
  for (const TraceRecord& t : mission) phases.insert(t.name);
  EXPECT_TRUE(phases.count("observe") && phases.count("decide") && phases.count("grasp") && phases.count("return"))
      << mission.size();
  std::vector<TraceRecord> worker;
  p.planner_rings[0]->DrainInto(worker);
  EXPECT_EQ(worker.size(), actions);
}

TEST(RunRecorder, EveryFrameOnRequestAndAFrameThatCameTooSoonIsCounted) {
  const std::filesystem::path path = std::filesystem::temp_directory_path() / "foresight-recorder-frames.mcap";
  RunRecorderOptions options;
  options.every_frame = true;
  options.drain_period = std::chrono::milliseconds(500);  // the writer stays away while the frames come
  perception::CameraFrame frame;
  frame.input.depth = cv::Mat(4, 6, CV_16UC1, cv::Scalar(700));
  frame.input.rgb = cv::Mat(4, 6, CV_8UC3, cv::Scalar(10, 20, 30));
  {
    RunRecorder recorder(path, options);
    recorder.WriteMetadata("foresight", {{"lockstep", "1"}});
    frame.capture_ns = 1000;
    recorder.OnFrame(frame);  // kept until the writer takes it
    frame.capture_ns = 2000;
    recorder.OnFrame(frame);  // the first one still waits: dropped
    recorder.Finish(nlohmann::json::object());
  }
  const McapContents log = ReadMcap(path);
  std::map<std::uint16_t, std::string> topics;
  for (const McapChannel& c : log.channels) topics[c.id] = c.topic;
  int depth = 0, color = 0;
  nlohmann::json summary;
  for (const McapMessage& m : log.messages) {
    depth += topics[m.channel_id] == "/camera/depth" ? 1 : 0;
    color += topics[m.channel_id] == "/camera/color" ? 1 : 0;
    if (topics[m.channel_id] == kTopicSummary) summary = nlohmann::json::parse(m.data.begin(), m.data.end());
    if (topics[m.channel_id] == "/camera/depth") {
      const nlohmann::json image = nlohmann::json::parse(m.data.begin(), m.data.end());
      EXPECT_EQ(image["format"], "png");
      EXPECT_EQ(image["timestamp"]["nsec"], 1000);
    }
  }
  EXPECT_EQ(depth, 1);
  EXPECT_EQ(color, 1);
  EXPECT_EQ(summary["camera_frames_written"], 1);
  EXPECT_EQ(summary["camera_frames_dropped"], 1);
  std::filesystem::remove(path);
}

TEST(RunReplay, AFileThatIsNotARunLogIsAnErrorNamingIt) {
  const std::filesystem::path path = std::filesystem::temp_directory_path() / "foresight-replay-test-empty.mcap";
  {
    McapWriter w(path);
    w.Close();
  }
  try {
    ReadRunLog(path);
    FAIL();
  } catch (const std::runtime_error& e) {
    EXPECT_EQ(std::string(e.what()),
              path.string() + ": no 'foresight' and 'config' metadata: not a run recorded by foresight run --record");
  }
  std::filesystem::remove(path);
}

}  // namespace
}  // namespace foresight::rt
