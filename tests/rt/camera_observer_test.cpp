// The camera observer: the perception thread between a camera source and the mission, with its
// freshness watchdog (frames through shared memory, rendered by the reference camera).
#include "foresight/rt/camera_observer.hpp"

#include "foresight/perception/shm_camera.hpp"
#include "foresight/sim_hil/rgbd_camera.hpp"
#include "foresight/sim_hil/scenario.hpp"

#include "alloc_counter.hpp"

#include <gtest/gtest.h>
#include <unistd.h>

#include <chrono>
#include <thread>

namespace foresight::rt {
namespace {

sim_hil::RenderBody Cube(double x, double y, double lift_m, const Eigen::Vector3d& rgb) {
  const models::ShapeDef& def = models::GetShape(models::ShapeClass::kCube);
  sim_hil::RenderBody b;
  b.cross_section_B = def.cross_section_B;
  b.height_m = def.height_m;
  b.X_WB.translation() = Eigen::Vector3d(x, y, 0.5 * def.height_m + lift_m);
  b.rgb = rgb;
  return b;
}

// The target (blue) at (0.45, 0) lifted by `target_lift_m`, and an orange cube beside it.
sim_hil::RgbdFrame Scene(double target_lift_m) {
  const sim_hil::RenderBody bodies[] = {Cube(0.45, 0.0, target_lift_m, sim_hil::kTargetRgb),
                                        Cube(0.55, 0.08, 0.0, Eigen::Vector3d(242 / 255.0, 142 / 255.0, 43 / 255.0))};
  sim_hil::SceneRenderer renderer;
  return renderer.RenderRgbd(bodies);
}

std::string Segment(const char* what) {
  return "/foresight-observer-" + std::string(what) + "-" + std::to_string(getpid());
}

// Answers come as soon as a frame is perceived; the watchdog only bounds a wait for silence, so
// the tests that expect an answer give it room (sanitizer builds perceive slowly).
CameraObserverConfig Watchdog(std::int64_t max_wait_ns) {
  CameraObserverConfig c;
  c.max_wait_ns = max_wait_ns;
  c.poll_period_ns = 1'000'000;
  return c;
}
constexpr std::int64_t kPatient_ns = 30'000'000'000;

TEST(CameraObserver, GivesTheFirstFrameTakenAfterTheMoment) {
  const sim_hil::RgbdFrame frame = Scene(0.0);
  perception::ShmCameraWriter bridge(Segment("fresh"), frame.camera.model, true);
  perception::ShmCameraSource source(Segment("fresh"));
  CameraObserver observer(source, Watchdog(kPatient_ns));
  bridge.Write(frame.depth, frame.rgb, 5'000);

  const Observation seen = observer.Observe(1'000);
  EXPECT_EQ(seen.capture_ns, 5'000);
  ASSERT_TRUE(seen.target_found) << seen.problem;
  EXPECT_EQ(seen.world.state.num_objects, 2);
  const models::Pose2& target = seen.world.state.pose(seen.world.scene.target);
  EXPECT_NEAR(target.x_m, 0.45, 0.003);
  EXPECT_NEAR(target.y_m, 0.0, 0.003);
  EXPECT_FALSE(seen.target_held);  // on the table
  EXPECT_EQ(observer.stats().stale_answers, 0u);
  // Objects are named by perception's track ids, the same in the next frame.
  ASSERT_EQ(seen.object_ids.size(), 2u);
  EXPECT_NE(seen.object_ids[0], seen.object_ids[1]);
  bridge.Write(frame.depth, frame.rgb, 6'000);
  const Observation next = observer.Observe(6'000);
  EXPECT_EQ(next.object_ids, seen.object_ids);
}

TEST(CameraObserver, SilenceIsAnsweredByTheWatchdogAsStaleNamingTheSource) {
  const sim_hil::RgbdFrame frame = Scene(0.0);
  perception::ShmCameraWriter bridge(Segment("silent"), frame.camera.model, true);  // writes nothing
  perception::ShmCameraSource source(Segment("silent"));
  CameraObserver observer(source, Watchdog(100'000'000));
  const Observation late = observer.Observe(6'000);
  EXPECT_LT(late.capture_ns, 6'000);
  EXPECT_FALSE(late.target_found);
  EXPECT_NE(late.problem.find("no new frame from shm:" + Segment("silent") + " for "), std::string::npos)
      << late.problem;
  EXPECT_EQ(observer.stats().stale_answers, 1u);
}

TEST(CameraObserver, TheTargetSeenLiftedCountsAsHeld) {
  const sim_hil::RgbdFrame frame = Scene(0.10);
  perception::ShmCameraWriter bridge(Segment("held"), frame.camera.model, true);
  perception::ShmCameraSource source(Segment("held"));
  CameraObserver observer(source, Watchdog(kPatient_ns));
  bridge.Write(frame.depth, frame.rgb, 5'000);
  const Observation seen = observer.Observe(5'000);
  ASSERT_TRUE(seen.target_found) << seen.problem;
  EXPECT_TRUE(seen.target_held);
}

TEST(CameraObserver, TheTargetCutIntoPiecesByTheFingersStillCountsAsHeld) {
  // The lifted target seen past a grey bar across its middle, as between two fingers: two pieces
  // in the target colour, neither the target alone.
  const sim_hil::RenderBody bar = sim_hil::BoxBody(
      {0.004, 0.05, 0.03}, Eigen::Isometry3d(Eigen::Translation3d(0.45, 0.0, 0.19)), Eigen::Vector3d::Constant(0.3));
  const sim_hil::RenderBody bodies[] = {Cube(0.45, 0.0, 0.10, sim_hil::kTargetRgb), bar};
  const sim_hil::RgbdFrame frame = sim_hil::SceneRenderer().RenderRgbd(bodies);
  perception::ShmCameraWriter bridge(Segment("pieces"), frame.camera.model, true);
  perception::ShmCameraSource source(Segment("pieces"));
  CameraObserver observer(source, Watchdog(kPatient_ns));
  bridge.Write(frame.depth, frame.rgb, 5'000);
  const Observation seen = observer.Observe(5'000);
  EXPECT_FALSE(seen.target_found) << "expected the pieces to leave no single target";
  EXPECT_TRUE(seen.target_held) << seen.problem;
}

// A source that breaks on every grab, as a camera unplugged would.
class BrokenSource final : public perception::CameraSource {
 public:
  const std::string& name() const override { return name_; }
  const models::CameraModel& camera() const override { return camera_; }
  bool Grab(perception::CameraFrame*) override { throw perception::CameraError("usb:0: the camera is gone"); }

 private:
  std::string name_ = "usb:0";
  models::CameraModel camera_ = sim_hil::CameraConfig{}.model;
};

TEST(CameraObserver, ABrokenSourceIsReportedNotHidden) {
  BrokenSource source;
  CameraObserver observer(source, Watchdog(kPatient_ns));
  const Observation seen = observer.Observe(0);
  EXPECT_FALSE(seen.target_found);
  EXPECT_LT(seen.capture_ns, 0);
  EXPECT_EQ(seen.problem, "usb:0: the camera is gone");
  EXPECT_GT(observer.stats().source_errors, 0u);
}

TEST(CameraObserver, ThePerceptionThreadAllocatesNothingAfterWarmUp) {
  const sim_hil::RgbdFrame frame = Scene(0.0);
  perception::ShmCameraWriter bridge(Segment("alloc"), frame.camera.model, true);
  perception::ShmCameraSource source(Segment("alloc"));
  CameraObserver observer(source, Watchdog(kPatient_ns));
  // Every slot of the latest-value buffer perceived into at least once, then counted.
  // False when a frame is not perceived within a generous deadline (a stuck perception thread).
  auto feed = [&](int frames, std::int64_t t0) {
    for (int i = 0; i < frames; ++i) {
      const std::uint64_t want = observer.stats().frames + 1;
      bridge.Write(frame.depth, frame.rgb, t0 + i);
      const auto deadline = std::chrono::steady_clock::now() + std::chrono::seconds(30);
      while (observer.stats().frames < want) {
        if (std::chrono::steady_clock::now() > deadline) return false;
        std::this_thread::sleep_for(std::chrono::milliseconds(1));
      }
    }
    return true;
  };
  ASSERT_TRUE(feed(6, 1));
  const testing::ProcessAllocationGuard guard;
  ASSERT_TRUE(feed(6, 100));
  EXPECT_EQ(guard.count(), 0u);
}

}  // namespace
}  // namespace foresight::rt
