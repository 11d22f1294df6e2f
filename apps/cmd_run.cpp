// foresight run: the controller process. On the robot: SocketCAN, the wall clock and the camera
// source of robot.yaml. With --sim the simulated robot (reference world, drive emulators on a
// virtual CAN bus) runs in the same process, in lockstep on a virtual clock.
#include "cli_util.hpp"
#include "commands.hpp"
#include "latency_plot.hpp"
#include "run_setup.hpp"

#include "foresight/anytime_mcts/planner_factory.hpp"
#include "foresight/bench/hil_simulator.hpp"
#include "foresight/bench/retrieval.hpp"
#include "foresight/bench/sim_robot.hpp"
#include "foresight/drivers/fault_transport.hpp"
#include "foresight/drivers/socketcan_transport.hpp"
#include "foresight/drivers/udp_can_transport.hpp"
#include "foresight/perception/shm_camera.hpp"
#include "foresight/rt/camera_observer.hpp"
#include "foresight/rt/robot_config.hpp"
#include "foresight/rt/run_recorder.hpp"
#include "foresight/rt/service_supervisor.hpp"
#include "foresight/rt/sim_link.hpp"
#include "foresight/rt/system_check.hpp"
#include "foresight/sim_hil/scenario.hpp"

#include <nlohmann/json.hpp>

#include <unistd.h>
#include <algorithm>
#include <atomic>
#include <chrono>
#include <csignal>
#include <cstdio>
#include <functional>
#include <thread>

namespace foresight::apps {
namespace {

struct RunOptions {
  std::string config;  // empty: robot.yaml in the data folder
  std::optional<double> budget_ms;
  std::optional<int> threads;
  std::optional<std::int64_t> iterations;
  bool sim = false;
  bool check_system = false;
  bool go = false;  // on the robot: go on after bring-up without waiting for the operator
  std::string scenario;
  int trial = 0;
  std::optional<double> collision_margin_mm;
  bool ground_truth = false;
  bool clean_depth = false;
  std::string json;
  std::string record;   // an MCAP run log (rt/run_recorder.hpp)
  std::string profile;  // a folder for latency.json, trace.json, latency.png
  bool record_every_frame = false;
  std::string can;        // overrides robot.yaml's can.interface: an interface, "udp" or "udp:L:HOST:R"
  bool lockstep = false;  // with --can udp: in lockstep with foresight sim-hil
  std::string clock_segment = "/foresight-sim-clock";
  std::string camera_segment;       // overrides robot.yaml's camera.segment
  double wait_s = 10.0;             // how long to wait for the simulator
  std::string sim_config;           // with --sim: the streaming simulator of sim-hil, in this process
  std::vector<std::string> faults;  // with --lockstep: bus_off / tx_full on the controller's side
};

std::vector<drivers::CanFault> ControllerFaults(const RunOptions& opt) {
  std::vector<drivers::CanFault> faults;
  for (const std::string& text : opt.faults) {
    try {
      faults.push_back(drivers::ParseCanFault(text, 0));
    } catch (const std::invalid_argument& e) {
      throw CommandError(std::string("run --fault: ") + e.what());
    }
    if (faults.back().kind != drivers::CanFaultKind::kBusOff && faults.back().kind != drivers::CanFaultKind::kTxFull) {
      throw CommandError("run --fault " + text +
                         ": the controller injects bus_off and tx_full; the wire's faults are sim-hil --fault");
    }
  }
  return faults;
}

// --profile: the controller's trace rings drained into one trace while it runs (a ring that
// fills between drains drops records, counted in the trace), then the three files.
class Profiling {
 public:
  Profiling(rt::Controller& controller, const std::string& dir) : controller_(controller), dir_(dir) {
    if (dir_.empty()) return;
    std::error_code e;
    std::filesystem::create_directories(dir_, e);
    if (e) throw CommandError("run --profile: cannot make " + dir_.string() + ": " + e.message());
    rt::ControllerProfile& p = controller.profile();
    trace_.Register(*p.cycle_ring, "control cycle", 1);
    trace_.Register(*p.mission_ring, "mission", 2);
    trace_.Register(*p.perception_ring, "perception", 3);
    for (int t = 0; t < rt::ControllerProfile::kPlannerRings; ++t) {
      trace_.Register(*p.planner_rings[static_cast<std::size_t>(t)], "planner worker " + std::to_string(t), 10 + t);
    }
    drain_ = std::thread([this] {
      while (!stop_.load(std::memory_order_acquire)) {
        trace_.Drain();
        std::this_thread::sleep_for(std::chrono::milliseconds(20));
      }
    });
  }
  ~Profiling() { StopDrain(); }

  // After the run: latency.json, trace.json, latency.png, and the table on stdout.
  void Write() {
    if (dir_.empty()) return;
    StopDrain();
    const rt::LatencyReport report = controller_.profile().Report();
    try {
      rt::WriteLatencyJson(report, dir_ / "latency.json");
      trace_.WriteChromeJson(dir_ / "trace.json");
    } catch (const std::runtime_error& e) {
      throw CommandError(std::string("run --profile: ") + e.what());
    }
    WriteLatencyPlot(report, dir_ / "latency.png");
    std::printf("%s", rt::LatencyMarkdown(report).c_str());
    std::printf("profile: %s (latency.json, trace.json with %zu events, %llu dropped, latency.png)\n",
                dir_.string().c_str(), trace_.event_count(), static_cast<unsigned long long>(trace_.dropped()));
  }

 private:
  void StopDrain() {
    stop_.store(true, std::memory_order_release);
    if (drain_.joinable()) drain_.join();
  }
  rt::Controller& controller_;
  std::filesystem::path dir_;
  rt::TraceWriter trace_;
  std::atomic<bool> stop_{false};
  std::thread drain_;
};

// SIGINT / SIGTERM / SIGUSR1: an e-stop request (latched; the mission then ends with a fault).
std::atomic<rt::Controller*> g_controller{nullptr};
extern "C" void OnStopSignal(int) {
  if (rt::Controller* c = g_controller.load()) c->RequestEStop();
}

// The operator's go (SIGUSR2) for a controller holding after bring-up.
std::atomic<bool> g_operator_go{false};
extern "C" void OnGoSignal(int) { g_operator_go.store(true); }

nlohmann::json PoseJson(const models::Pose2& p) { return {p.x_m, p.y_m, p.yaw_rad}; }

// Per object of the push's world: where the push model put it and where the next look found it.
nlohmann::json PredictionJson(const rt::PushPrediction& p) {
  nlohmann::json objects = nlohmann::json::array();
  for (const rt::ObjectPrediction& o : p.objects) {
    nlohmann::json j = {
        {"id", o.object_id}, {"predicted_W", PoseJson(o.predicted_W)}, {"moved", o.Moved()}, {"observed", o.observed}};
    if (o.observed) {
      j["observed_W"] = PoseJson(o.observed_W);
      j["error_mm"] = 1000.0 * o.error_m;
      j["error_deg"] = o.error_rad * 180.0 / models::kPi;
    }
    objects.push_back(j);
  }
  return {{"checked", p.checked}, {"objects", objects}};
}

// "planner threads: ...": where the planner's worker threads run beside the cycle, and why.
std::string PlannerPlacement(const anytime_mcts::WorkerAffinity& a, int cycle_cpu) {
  if (!a.warning.empty()) return "planner threads: not pinned (refused)";
  if (a.asked.empty()) {
    const int online = rt::OnlineCpus();
    const std::string why = cycle_cpu < 0 ? std::string("the cycle is not pinned")
                            : online <= 2 ? std::to_string(online) + " CPUs online: the cycle preempts them"
                                          : std::string("no CPU this process may use beside the cycle's");
    return "planner threads: not pinned (" + why + ")";
  }
  return "planner threads: " + std::to_string(a.pinned) + " worker(s) pinned to CPUs " +
         anytime_mcts::CpuList(a.asked) + ", off the cycle's CPU " + std::to_string(cycle_cpu);
}

nlohmann::json Summary(const rt::ControllerReport& r, const std::string& scenario,
                       const anytime_mcts::WorkerAffinity& planner) {
  nlohmann::json actions = nlohmann::json::array();
  for (const rt::MissionAction& a : r.mission.log) {
    nlohmann::json j = {{"kind", a.grasp ? "grasp" : "push"},
                        {"decision_ms", a.decision_ms},
                        {"iterations", a.iterations},
                        {"observed_ns", a.observed_ns},
                        {"done_ns", a.done_ns}};
    if (a.grasp) {
      j["pose_W"] = PoseJson(a.planned.pose_W);
      j["opening_m"] = a.planned.opening_m;
      j["held"] = a.held;
    } else {
      j["start_W"] = {a.push.start_W.x(), a.push.start_W.y()};
      j["direction_rad"] = a.push.direction_rad;
      j["length_m"] = a.push.length_m;
      j["prediction"] = PredictionJson(a.prediction);
    }
    actions.push_back(j);
  }
  return {{"scenario", scenario},
          {"success", r.mission.success},
          {"reason", r.mission.reason},
          {"actions", r.mission.actions},
          {"pushes", r.mission.pushes},
          {"grasp_attempts", r.mission.grasp_attempts},
          {"grasp_successes", r.mission.grasp_successes},
          {"log", actions},
          {"stale_observations", r.mission.stale_observations},
          {"recoveries", r.mission.recoveries},
          {"faults", r.mission.faults},
          {"discarded_plans", r.mission.discarded_plans},
          {"fallbacks_used", r.mission.fallbacks_used},
          {"starved_plans", r.mission.starved_plans},
          {"safety_refusals", r.mission.safety_refusals},
          {"bus",
           {{"tpdo_received", r.bus.tpdo_received},
            {"heartbeats", r.bus.heartbeats},
            {"emergencies", r.bus.emergencies},
            {"unknown_id", r.bus.unknown_id},
            {"bad_length", r.bus.bad_length},
            {"error_frames", r.bus.error_frames},
            {"send_failures", r.bus.send_failures},
            {"sdo_retries", r.bus.sdo_retries},
            {"tpdo_missed", r.bus.tpdo_missed},
            {"tx_rejected", r.transport.tx_rejected},
            {"rx_dropped", r.transport.rx_dropped},
            {"bus_off_events", r.transport.bus_off_events},
            {"encoder_samples_set_aside", r.encoder_samples_set_aside}}},
          {"cycles", r.cycle.cycles},
          {"overruns", r.cycle.overruns},
          {"skipped_periods", r.cycle.skipped_periods},
          {"longest_overrun_run", r.cycle.longest_overrun_run},
          {"controller_time_s", 1e-9 * static_cast<double>(r.end_ns - r.start_ns)},
          {"realtime",
           {{"fifo", r.realtime.fifo}, {"pinned", r.realtime.pinned}, {"memory_locked", r.realtime.memory_locked}}},
          {"planner_threads", {{"cpus", planner.asked}, {"pinned", planner.pinned}, {"warning", planner.warning}}}};
}

// With --record: the run log, its metadata (what replay needs to build the same controller) and
// the controller's taps pointed at it.
std::unique_ptr<rt::RunRecorder> StartRecording(rt::Controller& controller, const RunOptions& opt,
                                                const rt::RobotConfig& config) {
  if (opt.record.empty()) return nullptr;
  std::unique_ptr<rt::RunRecorder> recorder;
  try {
    rt::RunRecorderOptions options;
    options.every_frame = opt.record_every_frame;
    recorder = std::make_unique<rt::RunRecorder>(opt.record, options);
  } catch (const rt::McapError& e) {
    throw CommandError(std::string("run --record: ") + e.what());
  }
  auto optional_text = [](const auto& v) { return v ? std::to_string(*v) : std::string(); };
  recorder->WriteMetadata("foresight",
                          {{"version", "foresight " FORESIGHT_VERSION},
                           {"sim", opt.sim ? "1" : "0"},
                           {"scenario", opt.scenario},
                           {"trial", std::to_string(opt.trial)},
                           {"budget_ms", optional_text(opt.budget_ms)},
                           {"threads", optional_text(opt.threads)},
                           {"iterations", optional_text(opt.iterations)},
                           {"ground_truth", opt.ground_truth ? "1" : "0"},
                           {"clock_start_ns", std::to_string(controller.clock().Now().time_since_epoch().count())},
                           {"lockstep", controller.lockstep() ? "1" : "0"}});
  recorder->WriteMetadata("config", ConfigFiles(opt.config, config));
  controller.SetRunSink(recorder.get());
  return recorder;
}

// Runs the controller to the end of the mission, printing as it goes; a failed retrieval is an
// error (exit status 1), the last line says what happened.
void Execute(rt::Controller& controller, const anytime_mcts::PushPlanner& planner, int cycle_cpu, const RunOptions& opt,
             const std::string& what, const rt::RobotConfig& config, rt::CameraObserver* camera,
             const std::function<void(nlohmann::json*)>& amend = {}) {
  const anytime_mcts::WorkerAffinity placement = planner.worker_affinity();
  if (!placement.warning.empty()) std::fprintf(stderr, "warning: %s\n", placement.warning.c_str());
  std::printf("%s\n", PlannerPlacement(placement, cycle_cpu).c_str());
  std::unique_ptr<rt::RunRecorder> recorder = StartRecording(controller, opt, config);
  // The frame of each observation goes into the log too.
  if (recorder && camera != nullptr) camera->SetFrameTap(recorder.get());
  Profiling profiling(controller, opt.profile);
  controller.SetLog([&recorder, &controller](const std::string& line) {
    std::printf("%s\n", line.c_str());
    std::fflush(stdout);
    if (recorder) recorder->OnLog(controller.clock().Now().time_since_epoch().count(), line);
  });
  g_controller.store(&controller);
  for (int s : {SIGINT, SIGTERM, SIGUSR1}) std::signal(s, OnStopSignal);
  const rt::ControllerReport report = controller.Run();
  g_controller.store(nullptr);
  for (int s : {SIGINT, SIGTERM, SIGUSR1}) std::signal(s, SIG_DFL);

  std::printf("%lld control cycles, %lld overrun(s); %.1f s on the controller's clock\n",
              static_cast<long long>(report.cycle.cycles), static_cast<long long>(report.cycle.overruns),
              1e-9 * static_cast<double>(report.end_ns - report.start_ns));
  profiling.Write();
  nlohmann::json summary = Summary(report, what, placement);
  if (camera != nullptr) {
    const rt::CameraObserverStats c = camera->stats();
    summary["camera"] = {{"frames", c.frames},
                         {"invalid_frames", c.invalid_frames},
                         {"source_errors", c.source_errors},
                         {"stale_answers", c.stale_answers},
                         {"old_frames", c.old_frames},
                         {"oldest_frame_ms", 1e-6 * static_cast<double>(c.oldest_frame_ns)}};
  }
  if (amend) amend(&summary);
  if (!opt.json.empty()) WriteJson(opt.json, summary);
  if (recorder) {
    controller.SetRunSink(nullptr);
    if (camera != nullptr) camera->SetFrameTap(nullptr);
    recorder->Finish(summary);
    std::printf("recorded %s%s\n", opt.record.c_str(),
                recorder->can_entries_dropped() > 0 ? (" (" + std::to_string(recorder->can_entries_dropped()) +
                                                       " CAN entries dropped: it cannot replay)")
                                                          .c_str()
                                                    : "");
  }
  std::fflush(stdout);
  if (!report.mission.success) {
    throw CommandError("not retrieved after " + std::to_string(report.mission.actions) +
                       " action(s): " + report.mission.reason);
  }
  std::printf("retrieved after %d action(s)\n", report.mission.actions);
}

std::string BudgetText(const RunOptions& opt, double budget_ms) {
  char budget[64];
  if (opt.iterations) {
    std::snprintf(budget, sizeof budget, "%lld iterations", static_cast<long long>(*opt.iterations));
  } else {
    std::snprintf(budget, sizeof budget, "%g ms", budget_ms);
  }
  return budget;
}

std::unique_ptr<perception::CameraSource> OpenCamera(const rt::CameraSourceConfig& c) {
  try {
    if (c.kind == rt::CameraSourceConfig::Kind::kShm) return std::make_unique<perception::ShmCameraSource>(c.segment);
    return std::make_unique<perception::ReplayCameraSource>(c.directory);
  } catch (const perception::CameraError& e) {
    throw CommandError(std::string("run: camera: ") + e.what());
  }
}

// The controller's CAN link: SocketCAN on the configured (or --can) interface, or CAN over UDP
// (a simulator process, or cannelloni to a bus elsewhere).
bench::CanLink OpenCan(const rt::RobotConfig& config, const RunOptions& opt) {
  const std::string can = opt.can.empty() ? (opt.lockstep ? std::string("udp") : config.can_interface) : opt.can;
  try {
    return bench::OpenCanLink(can, 20001, "127.0.0.1", 20000);
  } catch (const std::invalid_argument& e) {
    throw CommandError(std::string("run --can: ") + e.what());
  } catch (const std::runtime_error& e) {
    throw CommandError(std::string("run: ") + e.what() + " (is the interface up? see docs/controller.md)");
  }
}

// On the robot: the camera source, the CAN link and the wall clock; the cycle thread asks for its
// real-time settings and warns once for each one refused.
void RunOnRobot(rt::RobotConfig config, const RunOptions& opt, anytime_mcts::PushPlanner& planner,
                anytime_mcts::PlannerKind kind) {
  if (!opt.camera_segment.empty()) config.camera.segment = opt.camera_segment;
  const std::unique_ptr<perception::CameraSource> camera = OpenCamera(config.camera);
  rt::CameraObserver observer(
      *camera, rt::CameraObserverSettings(config.camera, CollisionMargin_m(opt.collision_margin_mm, 0.0)));
  const bench::CanLink bus = OpenCan(config, opt);
  rt::WallClock clock;
  rt::ControllerConfig cc = config.controller;
  cc.trace = !opt.profile.empty();
  rt::Controller controller(cc, *bus.transport, clock, observer, planner);
  observer.SetProfile(&controller.profile(), /*capture_on_monotonic_clock=*/true);
  // Any start holds for the operator's go (a restarted service never resumes motion by itself).
  if (!opt.go) {
    controller.SetOperatorGo(&g_operator_go);
    std::signal(SIGUSR2, OnGoSignal);
    std::printf(
        "run: after bring-up the arm holds until the operator's go: kill -USR2 %d (as a service: systemctl kill "
        "-s USR2 foresight)\n",
        static_cast<int>(getpid()));
  }
  // Under systemd (Type=notify): READY=1 once the cycle runs, the watchdog petted while it progresses.
  const rt::ServiceNotifier notifier;
  rt::ServiceSupervisor supervisor(notifier, [&controller] { return controller.cycle_stats().cycles; });
  supervisor.Start();
  std::printf("run: robot on %s, camera %s, %s, %s per decision, %d thread(s)\n", bus.where.c_str(),
              camera->name().c_str(), anytime_mcts::PlannerName(kind).c_str(),
              BudgetText(opt, config.budget_ms).c_str(), config.threads);
  Execute(controller, planner, config.controller.realtime.cpu, opt, camera->name(), config, &observer);
}

// In lockstep with foresight sim-hil in another process: CAN over UDP, the clock segment, the
// simulator's camera ring (rt/sim_link.hpp). Real-time scheduling is off: lockstep buys nothing.
void RunLockstepHil(const rt::RobotConfig& config, const RunOptions& opt, anytime_mcts::PushPlanner& planner,
                    anytime_mcts::PlannerKind kind) {
  rt::ControllerConfig cc = config.controller;
  cc.realtime.fifo_priority = 0;
  cc.realtime.lock_memory = false;
  cc.trace = !opt.profile.empty();
  const std::string segment = opt.camera_segment.empty() ? config.camera.segment : opt.camera_segment;
  try {
    const bench::CanLink bus = OpenCan(config, opt);
    rt::VirtualClock clock{rt::TimePoint(rt::Nanoseconds(0))};
    std::printf("run: waiting up to %g s for the simulator on %s\n", opt.wait_s, opt.clock_segment.c_str());
    std::fflush(stdout);
    rt::SimLink link(opt.clock_segment, *bus.counted, cc.devices.bus.CyclePeriodNs(),
                     static_cast<std::int64_t>(opt.wait_s * 1e9));
    drivers::FaultTransport faulty(*bus.counted, ControllerFaults(opt), 0x5EEDu);
    bench::FaultTicker ticker(faulty, link);
    perception::ShmCameraSource source(segment);
    rt::LockstepCamera camera(source, ticker, clock);
    rt::CameraObserverConfig seeing =
        rt::CameraObserverSettings(config.camera, CollisionMargin_m(opt.collision_margin_mm, 0.001));
    seeing.clock = &clock;  // frames and the watchdog on the virtual clock
    rt::CameraObserver observer(camera, seeing);
    rt::Controller controller(cc, faulty, clock, observer, planner, &camera, &clock);
    observer.SetProfile(&controller.profile(), /*capture_on_monotonic_clock=*/false);
    std::printf("run: simulator process in lockstep, %s, camera %s, %s, %s per decision, %d thread(s)\n",
                bus.where.c_str(), source.name().c_str(), anytime_mcts::PlannerName(kind).c_str(),
                BudgetText(opt, config.budget_ms).c_str(), config.threads);
    Execute(controller, planner, config.controller.realtime.cpu, opt, source.name(), config, &observer);
    const rt::SimLinkStats s = link.stats();
    std::printf("simulator link: %llu period(s), %llu unanswered, %llu frame(s) missing\n",
                static_cast<unsigned long long>(s.periods), static_cast<unsigned long long>(s.lost_answers),
                static_cast<unsigned long long>(s.missing_frames));
  } catch (const perception::CameraError& e) {
    throw CommandError(std::string("run --lockstep: camera: ") + e.what());
  } catch (const CommandError&) {
    throw;
  } catch (const std::runtime_error& e) {
    throw CommandError(std::string("run --lockstep: ") + e.what());
  }
}

// --sim --sim-config: foresight sim-hil's simulated robot, streaming camera ring included, in this
// process (the in-process twin of a two-process HIL run).
void RunStreamingTwin(const rt::RobotConfig& config, const RunOptions& opt, anytime_mcts::PushPlanner& planner,
                      anytime_mcts::PlannerKind kind) {
  const sim_hil::Scenario scenario = sim_hil::LoadScenario(opt.scenario);
  bench::HilConfig hil = [&] {
    try {
      return bench::LoadHilConfig(opt.sim_config);
    } catch (const bench::HilConfigError& e) {
      throw CommandError(e.what());
    }
  }();
  if (opt.collision_margin_mm) hil.collision_margin_m = 1e-3 * *opt.collision_margin_mm;
  sim_hil::WorldConfig wc;
  wc.collision_margin_m = hil.collision_margin_m;
  sim_hil::ReferenceWorld world(scenario, wc, sim_hil::Perturbation{static_cast<std::uint64_t>(opt.trial)});
  rt::ControllerConfig cc = config.controller;
  cc.trace = !opt.profile.empty();
  const std::string segment = "/foresight-twin-" + std::to_string(::getpid());
  bench::StreamingCell cell(world, cc, planner, hil, static_cast<std::uint64_t>(opt.trial),
                            rt::CameraObserverSettings(config.camera, wc.collision_margin_m), segment);
  cell.camera().SetProfile(&cell.controller().profile(), /*capture_on_monotonic_clock=*/false);
  std::printf(
      "run: %s, simulated robot of %s in this process (lockstep), streaming camera %g Hz, %s, %s per decision, %d "
      "thread(s)\n",
      opt.scenario.c_str(), opt.sim_config.c_str(), hil.camera_rate_hz, anytime_mcts::PlannerName(kind).c_str(),
      BudgetText(opt, config.budget_ms).c_str(), config.threads);
  Execute(cell.controller(), planner, config.controller.realtime.cpu, opt, opt.scenario, config, &cell.camera(),
          [&cell](nlohmann::json* j) {
            (*j)["can_hash"] = std::to_string(cell.robot().frames_hash());
            (*j)["camera_frames"] = cell.robot().frames_streamed();
          });
}

void RunSimulated(const rt::RobotConfig& config, const RunOptions& opt, anytime_mcts::PushPlanner& planner,
                  anytime_mcts::PlannerKind kind) {
  if (!opt.sim_config.empty()) {
    RunStreamingTwin(config, opt, planner, kind);
    return;
  }
  const sim_hil::Scenario scenario = sim_hil::LoadScenario(opt.scenario);
  sim_hil::WorldConfig wc;
  wc.collision_margin_m = CollisionMargin_m(opt.collision_margin_mm, 0.001);
  sim_hil::ReferenceWorld world(scenario, wc, sim_hil::Perturbation{static_cast<std::uint64_t>(opt.trial)});
  // The controller sees rendered frames through its perception thread, as on the robot (objects
  // planned with the world's collision margin), or the ground truth.
  std::optional<rt::CameraObserverConfig> seeing;
  sim_hil::CameraConfig frames;
  if (!opt.ground_truth) {
    seeing = rt::CameraObserverSettings(config.camera, wc.collision_margin_m);
    frames.noise.enabled = !opt.clean_depth;
    frames.noise.seed = static_cast<std::uint64_t>(opt.trial);
  }
  rt::ControllerConfig cc = config.controller;
  cc.trace = !opt.profile.empty();
  bench::SimulatedCell cell(world, cc, planner, static_cast<std::uint64_t>(opt.trial) + 1, seeing, frames);
  if (cell.camera() != nullptr)
    cell.camera()->SetProfile(&cell.controller().profile(), /*capture_on_monotonic_clock=*/false);

  std::printf(
      "run: %s, simulated robot (lockstep), %s, %s, %s per decision, %d thread(s)\n", opt.scenario.c_str(),
      opt.ground_truth ? "ground truth" : (opt.clean_depth ? "rendered frames" : "rendered frames with depth noise"),
      anytime_mcts::PlannerName(kind).c_str(), BudgetText(opt, config.budget_ms).c_str(), config.threads);
  Execute(cell.controller(), planner, config.controller.realtime.cpu, opt, opt.scenario, config, cell.camera());
}

// --check-system: what this machine gives the configured controller, one row a fact.
void CheckSystem(const rt::RobotConfig& config, const std::string& config_path) {
  const rt::RealtimeOptions& realtime = config.controller.realtime;
  const std::vector<rt::CheckRow> rows =
      rt::JudgeSystem(rt::GatherSystemFacts(realtime.fifo_priority), realtime, config.can_interface);
  std::printf("foresight run --check-system, for %s\n%s", config_path.c_str(), rt::FormatCheckTable(rows).c_str());
  const auto failed = std::count_if(rows.begin(), rows.end(),
                                    [](const rt::CheckRow& r) { return r.verdict == rt::CheckRow::Verdict::kFail; });
  if (failed > 0) throw CommandError("check-system: " + std::to_string(failed) + " check(s) failed (FAIL rows above)");
}

void Run(const RunOptions& opt) {
  rt::RobotConfig config = [&] {
    try {
      return rt::LoadRobotConfig(opt.config);
    } catch (const rt::RobotConfigError& e) {
      throw CommandError(e.what());
    }
  }();
  if (opt.check_system) return CheckSystem(config, opt.config);
  if (opt.sim && opt.scenario.empty()) throw CommandError("run --sim: --scenario FILE is required");
  if (opt.record_every_frame && opt.record.empty())
    throw CommandError("run: --record-every-frame needs --record FILE.mcap");
  if (!opt.sim && !opt.scenario.empty())
    throw CommandError("run: --scenario needs --sim (on the robot the camera shows the scene)");
  // The episode's planner, as bench retrieval makes it (threads, grasp threshold, seed = trial).
  const RunPlanner run = PrepareRun(&config, {opt.budget_ms, opt.threads, opt.iterations, opt.trial});
  if (!opt.faults.empty() && !opt.lockstep)
    throw CommandError("run: --fault needs --lockstep (a simulator in another process)");
  if (opt.lockstep && opt.sim)
    throw CommandError("run: --lockstep is for a simulator in another process; --sim runs it in this one");
  if (opt.sim) {
    RunSimulated(config, opt, *run.planner, run.kind);
  } else if (opt.lockstep) {
    RunLockstepHil(config, opt, *run.planner, run.kind);
  } else {
    RunOnRobot(config, opt, *run.planner, run.kind);
  }
}

}  // namespace

void RegisterRun(CLI::App& app) {
  auto opt = std::make_shared<RunOptions>();
  CLI::App* sub = app.add_subcommand("run",
                                     "The controller: retrieve the target (on a robot: SocketCAN and the "
                                     "camera source of the configuration; or --sim with the simulated robot "
                                     "over a virtual CAN bus)");
  sub->add_option("--config", opt->config, "The robot configuration")
      ->check(CLI::ExistingFile)
      ->default_str(DataDefault("robot.yaml"));
  sub->add_option("--budget-ms", opt->budget_ms, "Per-decision budget (overrides planner.budget_ms)")
      ->check(CLI::Range(1.0, 600000.0));
  sub->add_option("--threads", opt->threads, "Planner threads (overrides planner.threads)")->check(CLI::Range(1, 64));
  sub->add_option("--iterations", opt->iterations,
                  "Per-decision iteration budget instead of the clock (bit-identical runs)")
      ->check(CLI::Range(1, 100000000));
  sub->add_flag("--sim", opt->sim, "Run the simulated robot in this process, in lockstep");
  sub->add_flag("--go", opt->go,
                "On the robot: move on after bring-up at once instead of holding for the operator's "
                "go (SIGUSR2)");
  sub->add_flag("--check-system", opt->check_system,
                "Report what the controller would get on this machine (SCHED_FIFO, RT throttling, preemption, memlock, "
                "CPUs, isolation, clock source, CAN) and exit: 1 when a check fails");
  sub->add_option("--scenario", opt->scenario, "With --sim: the scene file")->check(CLI::ExistingFile);
  sub->add_option("--trial", opt->trial, "With --sim: the trial seed (start-pose perturbation, planner seed)")
      ->capture_default_str();
  AddCollisionMarginOption(sub, &opt->collision_margin_mm);
  sub->add_flag("--ground-truth", opt->ground_truth,
                "With --sim: the controller sees the simulator's ground truth, not camera frames");
  sub->add_flag("--clean-depth", opt->clean_depth, "With --sim: rendered frames without the depth noise model");
  sub->add_option("--json", opt->json, "Write a JSON summary here");
  sub->add_option("--profile", opt->profile,
                  "Write latency.json, trace.json (Perfetto) and latency.png to this folder");
  sub->add_option("--record", opt->record,
                  "Record the run (every input, decision and CAN frame) to this MCAP file; "
                  "foresight replay re-runs it");
  sub->add_flag("--record-every-frame", opt->record_every_frame,
                "With --record: every perceived camera frame, not only those the mission decided on");
  sub->add_option("--can", opt->can,
                  "The CAN link instead of robot.yaml's can.interface: a SocketCAN interface, "
                  "udp (CAN over UDP, :20001 -> 127.0.0.1:20000) or udp:LOCAL_PORT:HOST:REMOTE_PORT");
  sub->add_flag("--lockstep", opt->lockstep,
                "In lockstep with foresight sim-hil in another process (CAN over UDP, virtual clock)");
  sub->add_option("--clock-segment", opt->clock_segment, "With --lockstep: the simulator's clock segment")
      ->capture_default_str();
  sub->add_option("--camera-segment", opt->camera_segment, "The camera ring instead of robot.yaml's camera.segment");
  sub->add_option("--fault", opt->faults,
                  "With --lockstep: bus_off@START_S[+DURATION_S] or tx_full@START_S[+DURATION_S] "
                  "on the controller's side of the bus (its clock); repeatable");
  sub->add_option("--sim-config", opt->sim_config,
                  "With --sim: run foresight sim-hil's simulated robot (streaming camera) "
                  "from this configuration in this process")
      ->check(CLI::ExistingFile);
  sub->add_option("--wait-s", opt->wait_s, "With --lockstep: how long to wait for the simulator")
      ->check(CLI::Range(0.0, 3600.0))
      ->capture_default_str();
  sub->callback([opt]() {
    opt->config = ConfigFileOr(opt->config, "robot.yaml");
    Run(*opt);
  });
}

}  // namespace foresight::apps
