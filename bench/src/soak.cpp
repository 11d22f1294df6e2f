#include "foresight/bench/soak.hpp"

#include "foresight/anytime_mcts/planner_factory.hpp"
#include "foresight/bench/hil_simulator.hpp"
#include "foresight/bench/retrieval.hpp"
#include "foresight/models/push_params.hpp"
#include "foresight/models/random.hpp"
#include "foresight/rt/realtime.hpp"
#include "foresight/rt/robot_config.hpp"
#include "foresight/sim_hil/reference_world.hpp"
#include "foresight/sim_hil/scene_generator.hpp"

// Under ASan or TSan mallinfo2 says 0 (FORESIGHT_SANITIZER_ALLOCATOR: cmake/ForesightCompileOptions.cmake):
// ask the sanitizer's allocator instead.
#ifdef FORESIGHT_SANITIZER_ALLOCATOR
// The sanitizers' public allocator interface (<sanitizer/allocator_interface.h>, which GCC's
// packages do not ship); libasan and libtsan export it.
extern "C" std::size_t __sanitizer_get_current_allocated_bytes();  // NOLINT(bugprone-reserved-identifier)
#endif

#include <malloc.h>
#include <unistd.h>

#include <algorithm>
#include <chrono>
#include <cstddef>
#include <cstdio>
#include <fstream>
#include <string>
#include <thread>
#include <vector>

namespace foresight::bench {
namespace {

using Seconds = std::chrono::duration<double>;

// The fault campaign's kinds (docs/hil.md), as sim-hil --fault / run --fault texts.
std::string FaultText(models::RandomStream& r, bool* controller_side) {
  char at[48], window[64];
  std::snprintf(at, sizeof at, "%.3f", r.Uniform(0.5, 10.0));
  std::snprintf(window, sizeof window, "%s+%.3f", at, r.Uniform(0.2, 3.0));
  const std::string t = at, w = window, axis = std::to_string(r.Below(6));
  const std::vector<std::pair<std::string, bool>> kinds = {{"can_loss@" + w + ":0.01", false},
                                                           {"can_delay@" + w + ":6ms", false},
                                                           {"can_reorder@" + w + ":0.05", false},
                                                           {"can_corrupt@" + w + ":0.01", false},
                                                           {"drive_emcy@" + t + ":" + axis, false},
                                                           {"heartbeat_loss@" + w + ":" + axis, false},
                                                           {"encoder_jump@" + t + ":" + axis, false},
                                                           {"gripper_stall@" + w, false},
                                                           {"gripper_slip@" + w, false},
                                                           {"camera_dropout@" + w, false},
                                                           {"camera_frozen@" + w, false},
                                                           {"camera_latency@" + w + ":200", false},
                                                           {"bus_off@" + w, true},
                                                           {"tx_full@" + w, true}};
  const auto& kind = kinds[r.Below(kinds.size())];
  *controller_side = kind.second;
  return kind.first;
}

// One episode's pieces that do not change between episodes.
struct SoakSetup {
  HilConfig hil;
  drivers::DeviceConfig devices;
  rt::RobotConfig robot;
  models::PushParams params;
};

SoakSetup LoadSetup(const SoakOptions& o) {
  SoakSetup s;
  s.hil = LoadHilConfig(o.sim_config);
  const std::string tag = std::to_string(getpid()) + "-" + std::to_string(o.port_base);
  s.hil.camera_segment = "/foresight-soak-camera-" + tag;
  s.hil.clock_segment = "/foresight-soak-clock-" + tag;
  s.hil.lockstep = true;
  s.hil.collision_margin_m = 0.0;  // generated scenes are placed at true dimensions
  s.devices = drivers::LoadDeviceConfig(s.hil.devices_path);
  s.robot = rt::LoadRobotConfig(o.robot_config);
  s.robot.controller.realtime.fifo_priority = 0;  // lockstep buys nothing from real time
  s.robot.controller.realtime.lock_memory = false;
  s.params = models::LoadPushParams(s.robot.push_params_path);
  s.robot.controller.mission.push_params = s.params;
  s.robot.controller.mission.budget =
      anytime_mcts::DecisionBudget(anytime_mcts::PlannerKind::kMcts, s.robot.budget_ms, o.iterations, std::nullopt);
  return s;
}

// The controller's side, as `foresight run --lockstep` builds it, until its mission ends.
rt::MissionResult RunController(const SoakSetup& s, const SoakOptions& o, const std::vector<drivers::CanFault>& faults,
                                std::uint64_t seed) {
  const CanLink bus =
      OpenCanLink("udp:" + std::to_string(o.port_base + 1) + ":127.0.0.1:" + std::to_string(o.port_base), 0, "", 0);
  rt::VirtualClock clock{rt::TimePoint(rt::Nanoseconds(0))};
  rt::SimLink link(s.hil.clock_segment, *bus.counted, s.devices.bus.CyclePeriodNs(), 30'000'000'000);
  drivers::FaultTransport faulty(*bus.counted, faults, seed);
  FaultTicker ticker(faulty, link);
  perception::ShmCameraSource source(s.hil.camera_segment);
  rt::LockstepCamera camera(source, ticker, clock);
  rt::CameraObserverConfig seeing = rt::CameraObserverSettings(s.robot.camera, 0.0);
  seeing.clock = &clock;
  rt::CameraObserver observer(camera, seeing);
  EpisodeConfig episode;
  episode.threads = 1;
  episode.grasp_threshold = s.robot.grasp_threshold;
  episode.params = s.params;
  const std::unique_ptr<anytime_mcts::PushPlanner> planner = MakeEpisodePlanner(episode, seed);
  rt::Controller controller(s.robot.controller, faulty, clock, observer, *planner, &camera, &clock);
  return controller.Run().mission;
}

// One episode: the simulator on a thread, the controller here.
SoakEpisode RunEpisode(const SoakSetup& s, const SoakOptions& o, int index) {
  const auto started = std::chrono::steady_clock::now();
  SoakEpisode e;
  e.index = index;
  e.scene_seed = models::HashKeys(o.seed, static_cast<std::uint64_t>(index), 0x50A4);
  const sim_hil::Scenario scene = sim_hil::GeneratePackedScene(e.scene_seed);
  e.objects = static_cast<int>(scene.objects.size());
  bool controller_side = false;
  e.fault = DrawSoakFault(o.seed, index, o.fault_probability, &controller_side);
  std::vector<SimFault> sim_faults;
  std::vector<drivers::CanFault> controller_faults;
  if (!e.fault.empty() && controller_side) controller_faults.push_back(drivers::ParseCanFault(e.fault, 0));
  if (!e.fault.empty() && !controller_side) sim_faults.push_back(ParseSimFault(e.fault));

  sim_hil::WorldConfig wc;
  wc.collision_margin_m = s.hil.collision_margin_m;
  sim_hil::ReferenceWorld world(scene, wc, sim_hil::Perturbation{e.scene_seed});
  const CanLink sim_link =
      OpenCanLink("udp:" + std::to_string(o.port_base) + ":127.0.0.1:" + std::to_string(o.port_base + 1), 0, "", 0);
  HilSimulator sim(world, s.hil, s.devices, *sim_link.counted, e.scene_seed);
  sim.SetFaults(sim_faults);
  const std::atomic<bool> never{false};
  std::thread simulator([&] { sim.Run(never, false, 0.0); });
  rt::MissionResult result;
  try {
    result = RunController(s, o, controller_faults, e.scene_seed);
  } catch (...) {
    simulator.join();  // the simulator ends on the controller's silence
    throw;
  }
  simulator.join();
  e.retrieved = result.success;
  e.reason = result.reason;
  e.actions = result.actions;
  e.wall_s = Seconds(std::chrono::steady_clock::now() - started).count();
  return e;
}

}  // namespace

std::string DrawSoakFault(std::uint64_t seed, int episode, double probability, bool* controller_side) {
  models::RandomStream r(models::HashKeys(seed, static_cast<std::uint64_t>(episode), 0xFA17));
  *controller_side = false;
  if (r.Uniform() >= probability) return "";
  return FaultText(r, controller_side);
}

std::int64_t ResidentKib() {
  std::ifstream in("/proc/self/statm");
  std::int64_t size_pages = 0, resident_pages = 0;
  in >> size_pages >> resident_pages;
  return resident_pages * (sysconf(_SC_PAGESIZE) / 1024);
}

std::int64_t HeapInUseKib() {
#ifdef FORESIGHT_SANITIZER_ALLOCATOR
  return static_cast<std::int64_t>(__sanitizer_get_current_allocated_bytes() / 1024);
#else
  const struct mallinfo2 m = mallinfo2();
  return static_cast<std::int64_t>((m.uordblks + m.hblkhd) / 1024);
#endif
}

// Median of the samples in [begin, end) for one field.
std::int64_t MedianOf(std::vector<RssSample>::const_iterator begin, std::vector<RssSample>::const_iterator end,
                      std::int64_t RssSample::*field) {
  std::vector<std::int64_t> values;
  for (auto it = begin; it != end; ++it) values.push_back((*it).*field);
  if (values.empty()) return 0;
  std::nth_element(values.begin(), values.begin() + static_cast<std::ptrdiff_t>(values.size() / 2), values.end());
  return values[values.size() / 2];
}

// Growth after the warm-up: from the first sample at or after it to the last, and between the
// medians of the per-episode samples in the first and the last window of sample_every episodes.
void JudgeGrowth(const SoakOptions& o, const std::vector<RssSample>& every, SoakReport* report) {
  for (const RssSample& r : report->rss) {
    if (r.episodes_done < o.warmup_episodes) continue;
    report->rss_growth_after_warmup_kib = report->rss.back().rss_kib - r.rss_kib;
    report->heap_growth_after_warmup_kib = report->rss.back().heap_in_use_kib - r.heap_in_use_kib;
    break;
  }
  // every[k] is the sample after k + 1 episodes: the first window starts at the warm-up's end.
  const auto warm = std::min(every.size(), static_cast<std::size_t>(std::max(0, o.warmup_episodes - 1)));
  const std::size_t window = std::min(every.size() - warm, static_cast<std::size_t>(o.sample_every));
  if (window == 0) return;
  const auto first = every.begin() + static_cast<std::ptrdiff_t>(warm);
  const auto last = every.end() - static_cast<std::ptrdiff_t>(window);
  const auto first_end = first + static_cast<std::ptrdiff_t>(window);
  report->rss_median_growth_kib =
      MedianOf(last, every.end(), &RssSample::rss_kib) - MedianOf(first, first_end, &RssSample::rss_kib);
  report->heap_median_growth_kib = MedianOf(last, every.end(), &RssSample::heap_in_use_kib) -
                                   MedianOf(first, first_end, &RssSample::heap_in_use_kib);
}

SoakReport RunSoak(const SoakOptions& o, const std::function<void(const SoakEpisode&)>& on_episode) {
  const SoakSetup setup = LoadSetup(o);
  // The deployed controller's malloc policy (rt::LockProcessMemory applies it on the robot): the
  // memory measured is the memory a long deployment would hold.
  SoakReport report;
  report.warnings = rt::KeepFreedMemoryInProcess();
  const auto started = std::chrono::steady_clock::now();
  std::vector<RssSample> every;  // one sample after each episode
  for (int i = 0; i < o.episodes; ++i) {
    const SoakEpisode e = RunEpisode(setup, o, i);
    ++report.episodes;
    report.retrieved += e.retrieved ? 1 : 0;
    report.with_fault += e.fault.empty() ? 0 : 1;
    ++report.reasons[e.reason.substr(0, e.reason.find(':'))];
    if (on_episode) on_episode(e);
    every.push_back({i + 1, ResidentKib(), HeapInUseKib()});
    // Reported: after the first episode, every sample_every, and after the last.
    if (i == 0 || (i + 1) % o.sample_every == 0 || i + 1 == o.episodes) report.rss.push_back(every.back());
  }
  JudgeGrowth(o, every, &report);
  report.wall_s = Seconds(std::chrono::steady_clock::now() - started).count();
  return report;
}

}  // namespace foresight::bench
