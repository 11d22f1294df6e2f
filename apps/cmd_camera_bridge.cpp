// foresight camera-bridge: a camera bridge without a camera. Publishes frames into the shared
// memory segment the controller reads (docs/camera-bridge.md): a replay directory's frames, or a
// scene rendered by the reference camera, at a fixed rate, stamped when published.
#include "cli_util.hpp"
#include "commands.hpp"

#include "foresight/drivers/can_transport.hpp"
#include "foresight/perception/shm_camera.hpp"
#include "foresight/sim_hil/scene_view.hpp"

#include <atomic>
#include <chrono>
#include <csignal>
#include <cstdio>
#include <thread>

namespace foresight::apps {
namespace {

struct BridgeOptions {
  std::string replay, scenario;
  std::string segment = "/foresight-camera";
  double fps = 30.0;
  bool loop = false;
  std::optional<double> seconds;
};

std::atomic<bool> g_stop{false};
extern "C" void OnBridgeSignal(int) { g_stop.store(true); }

// The frames to publish, one per call; false when there are no more.
class FrameFeed {
 public:
  explicit FrameFeed(const BridgeOptions& opt) {
    if (!opt.replay.empty()) {
      replay_ = std::make_unique<perception::ReplayCameraSource>(opt.replay, perception::ReplayOptions{0, opt.loop});
      camera_ = replay_->camera();
      return;
    }
    // A rendered scene: the same frame each time (the scene does not move without an arm).
    const sim_hil::ReferenceWorld world(sim_hil::LoadScenario(opt.scenario), sim_hil::WorldConfig{}, std::nullopt);
    sim_hil::SceneRenderer renderer;
    const sim_hil::RgbdFrame f = renderer.RenderRgbd(sim_hil::RenderBodies(world));
    rendered_.input.depth = f.depth;
    rendered_.input.rgb = f.rgb;
    camera_ = renderer.camera().model;
  }
  const models::CameraModel& camera() const { return camera_; }
  std::string name(const BridgeOptions& opt) const { return replay_ ? replay_->name() : "rendered:" + opt.scenario; }
  bool Next(perception::CameraFrame* frame) {
    if (!replay_) {
      *frame = rendered_;
      return true;
    }
    return replay_->Grab(frame);
  }

 private:
  std::unique_ptr<perception::ReplayCameraSource> replay_;
  perception::CameraFrame rendered_;
  models::CameraModel camera_;
};

void RunBridge(const BridgeOptions& opt) {
  if (opt.replay.empty() == opt.scenario.empty())
    throw CommandError("camera-bridge: give --replay DIR or --scenario FILE");
  try {
    FrameFeed feed(opt);
    perception::CameraFrame frame;
    if (!feed.Next(&frame)) throw CommandError("camera-bridge: no frame to publish");
    perception::ShmCameraWriter writer(opt.segment, feed.camera(), !frame.input.rgb.empty());
    std::printf("camera-bridge: %s -> shm:%s at %g Hz (Ctrl-C stops)\n", feed.name(opt).c_str(), opt.segment.c_str(),
                opt.fps);
    std::fflush(stdout);
    for (int s : {SIGINT, SIGTERM}) std::signal(s, OnBridgeSignal);
    const auto period = std::chrono::nanoseconds(static_cast<std::int64_t>(1e9 / opt.fps));
    const auto start = std::chrono::steady_clock::now();
    auto next = start;
    do {
      writer.Write(frame.input.depth, frame.input.rgb, drivers::MonotonicNowNs());
      next += period;
      std::this_thread::sleep_until(next);
      if (opt.seconds && std::chrono::steady_clock::now() - start >= std::chrono::duration<double>(*opt.seconds)) break;
    } while (!g_stop.load() && feed.Next(&frame));
    for (int s : {SIGINT, SIGTERM}) std::signal(s, SIG_DFL);
    std::printf("camera-bridge: %llu frame(s) published\n", static_cast<unsigned long long>(writer.frames_written()));
  } catch (const perception::CameraError& e) {
    throw CommandError(std::string("camera-bridge: ") + e.what());
  }
}

}  // namespace

void RegisterCameraBridge(CLI::App& app) {
  auto opt = std::make_shared<BridgeOptions>();
  CLI::App* sub = app.add_subcommand("camera-bridge",
                                     "Publish frames into the controller's camera segment (shared "
                                     "memory): a replay directory, or a rendered scene");
  sub->add_option("--replay", opt->replay, "A directory with camera.json and <stem>_depth.png / <stem>_rgb.png")
      ->check(CLI::ExistingDirectory);
  sub->add_option("--scenario", opt->scenario, "Render this scene (settled) and publish it")->check(CLI::ExistingFile);
  sub->add_option("--shm", opt->segment, "The segment's name")->capture_default_str();
  sub->add_option("--fps", opt->fps, "Frames per second")->check(CLI::Range(0.1, 1000.0))->capture_default_str();
  sub->add_flag("--loop", opt->loop, "With --replay: start again after the last frame");
  sub->add_option("--seconds", opt->seconds, "Stop after this long")->check(CLI::Range(0.0, 1e6));
  sub->callback([opt]() { RunBridge(*opt); });
}

}  // namespace foresight::apps
