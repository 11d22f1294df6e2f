#include "foresight/bench/rt_bench.hpp"

#include "foresight/rt/controller_profile.hpp"

#include "foresight/anytime_mcts/planner_factory.hpp"
#include "foresight/bench/retrieval.hpp"
#include "foresight/bench/sim_robot.hpp"
#include "foresight/bench/stats.hpp"
#include "foresight/drivers/motion.hpp"
#include "foresight/drivers/robot_hardware.hpp"
#include "foresight/drivers/virtual_can_bus.hpp"
#include "foresight/models/geometry.hpp"
#include "foresight/models/random.hpp"
#include "foresight/rt/clock.hpp"
#include "foresight/rt/control_cycle.hpp"
#include "foresight/rt/cycle_thread.hpp"
#include "foresight/rt/decision.hpp"
#include "foresight/rt/realtime.hpp"
#include "foresight/sim_hil/drive_emulator.hpp"
#include "foresight/sim_hil/ground_truth.hpp"
#include "foresight/sim_hil/reference_world.hpp"
#include "foresight/sim_hil/scenario.hpp"
#include "foresight/sim_hil/suites.hpp"

#include <fcntl.h>
#include <pthread.h>
#include <sched.h>
#include <signal.h>
#include <sys/prctl.h>
#include <sys/wait.h>
#include <unistd.h>

#include <algorithm>
#include <atomic>
#include <cerrno>
#include <charconv>
#include <chrono>
#include <cmath>
#include <cstdlib>
#include <cstring>
#include <exception>
#include <fstream>
#include <limits>
#include <memory>
#include <sstream>
#include <stdexcept>
#include <thread>

namespace foresight::bench {
namespace {

using Clock = std::chrono::steady_clock;

std::string Errno() { return std::strerror(errno); }

// ---------------------------------------------------------------------------------------------
// Child processes

// `name` as execv wants it: as given when it holds a '/', else the first executable on PATH.
std::string FindProgram(const std::string& name) {
  if (name.find('/') != std::string::npos) return access(name.c_str(), X_OK) == 0 ? name : std::string();
  const char* path = std::getenv("PATH");
  std::string_view dirs = path != nullptr ? path : "/usr/local/bin:/usr/bin:/bin";
  while (!dirs.empty()) {
    const std::size_t colon = dirs.find(':');
    const std::string_view dir = dirs.substr(0, colon);
    std::string candidate = std::string(dir.empty() ? "." : dir) + "/" + name;
    if (access(candidate.c_str(), X_OK) == 0) return candidate;
    dirs = colon == std::string_view::npos ? std::string_view() : dirs.substr(colon + 1);
  }
  return {};
}

std::string RequireProgram(const std::string& name, const char* package) {
  std::string found = FindProgram(name);
  if (found.empty()) {
    throw std::runtime_error("bench rt: " + name + " not found on PATH: install the " + package +
                             " package (apt-get install " + package + ", or scripts/install-deps)");
  }
  return found;
}

std::string ReadText(const std::filesystem::path& path) {
  std::ifstream in(path, std::ios::binary);
  std::ostringstream text;
  text << in.rdbuf();
  return text.str();
}

// The end of a child's log, for an error message.
std::string LogTail(const std::filesystem::path& log) {
  std::string text = ReadText(log);
  if (text.size() > 1500) text = "..." + text.substr(text.size() - 1500);
  while (!text.empty() && (text.back() == '\n' || text.back() == ' ')) text.pop_back();
  return text.empty() ? std::string("(no output)") : text;
}

std::string CommandLine(const std::vector<std::string>& argv) {
  std::string line;
  for (const std::string& a : argv) line += (line.empty() ? "" : " ") + a;
  return line;
}

// What the child side of a spawn needs, prepared before it starts.
struct SpawnRequest {
  char** argv = nullptr;
  int log_fd = -1, null_fd = -1;
  bool own_group = false;
  pid_t parent = 0;
  sigset_t mask{};  // the parent thread's signal mask, restored just before exec
};

// The child, on its own stack in the parent's memory until exec: syscalls only, as posix_spawn's.
int SpawnedChild(void* request) {
  const SpawnRequest& r = *static_cast<const SpawnRequest*>(request);
  if (r.own_group) setpgid(0, 0);
  prctl(PR_SET_PDEATHSIG, SIGKILL);
  if (getppid() != r.parent) _exit(127);  // the bench died before the line above
  dup2(r.null_fd, 0);
  dup2(r.log_fd, 1);
  dup2(r.log_fd, 2);
  sigprocmask(SIG_SETMASK, &r.mask, nullptr);
  execv(r.argv[0], r.argv);
  _exit(127);
}

// A program run beside the bench, stdout and stderr into a log. It is sent SIGKILL when the thread
// that started it ends (PR_SET_PDEATHSIG), so it dies with the bench however the bench ends; the
// destructor kills and reaps it. With own_group it leads a process group, and the group is
// signalled (stress-ng's workers with it). Started as posix_spawn starts a child (CLONE_VM |
// CLONE_VFORK), not by fork: a fork would share this process's locked pages copy-on-write, and
// the cycle and the planner would then take a page fault on the first write to each of them.
class ChildProcess {
 public:
  ChildProcess(const std::vector<std::string>& argv, const std::filesystem::path& log, bool own_group)
      : log_(log), name_(argv.at(0)) {
    std::vector<char*> args;
    args.reserve(argv.size() + 1);
    for (const std::string& a : argv) args.push_back(const_cast<char*>(a.c_str()));
    args.push_back(nullptr);
    SpawnRequest r;
    r.argv = args.data();
    r.own_group = own_group;
    r.parent = getpid();
    r.log_fd = open(log.c_str(), O_WRONLY | O_CREAT | O_TRUNC | O_CLOEXEC, 0644);
    if (r.log_fd < 0) throw std::runtime_error("bench rt: cannot write " + log.string() + ": " + Errno());
    r.null_fd = open("/dev/null", O_RDONLY | O_CLOEXEC);
    // No signal handler may run in the child while it shares this memory.
    sigset_t all;
    sigfillset(&all);
    pthread_sigmask(SIG_SETMASK, &all, &r.mask);
    std::vector<char> stack(64 * 1024);
    pid_ = clone(SpawnedChild, stack.data() + stack.size(), CLONE_VM | CLONE_VFORK | SIGCHLD, &r);
    const int spawn_errno = errno;
    pthread_sigmask(SIG_SETMASK, &r.mask, nullptr);
    close(r.log_fd);
    if (r.null_fd >= 0) close(r.null_fd);
    if (pid_ < 0) {
      throw std::runtime_error("bench rt: cannot start " + name_ + ": clone: " + std::strerror(spawn_errno));
    }
    if (own_group) {
      setpgid(pid_, pid_);  // either side may win the race; both ask for the same
      group_id_ = pid_;
    }
  }
  ~ChildProcess() { End(std::chrono::milliseconds(0)); }
  ChildProcess(const ChildProcess&) = delete;
  ChildProcess& operator=(const ChildProcess&) = delete;

  // The exit status once it has ended (128 + signal when killed).
  int Wait() {
    int status = 0;
    while (waitpid(pid_, &status, 0) < 0 && errno == EINTR) {
    }
    pid_ = -1;
    return WIFEXITED(status) ? WEXITSTATUS(status) : 128 + WTERMSIG(status);
  }
  bool Running() {
    int status = 0;
    if (pid_ <= 0 || waitpid(pid_, &status, WNOHANG) != 0) {
      pid_ = -1;
      return false;
    }
    return true;
  }
  // SIGTERM, SIGKILL after `grace`, reaped; then the group, for workers their leader left behind.
  void End(std::chrono::milliseconds grace) {
    if (pid_ > 0) {
      Signal(grace.count() > 0 ? SIGTERM : SIGKILL);
      const auto deadline = Clock::now() + grace;
      int status = 0;
      while (waitpid(pid_, &status, WNOHANG) == 0) {
        if (Clock::now() >= deadline) {
          Signal(SIGKILL);
          waitpid(pid_, &status, 0);
          break;
        }
        std::this_thread::sleep_for(std::chrono::milliseconds(20));
      }
      pid_ = -1;
    }
    if (group_id_ > 0) kill(-group_id_, SIGKILL);
    group_id_ = -1;
  }
  const std::filesystem::path& log() const { return log_; }
  const std::string& name() const { return name_; }

 private:
  void Signal(int sig) const { kill(group_id_ > 0 ? -group_id_ : pid_, sig); }

  pid_t pid_ = -1, group_id_ = -1;
  std::filesystem::path log_;
  std::string name_;
};

// A private temporary folder for the children's logs and histograms, removed at the end.
class TempDir {
 public:
  TempDir() {
    std::string pattern = (std::filesystem::temp_directory_path() / "foresight-bench-rt-XXXXXX").string();
    if (mkdtemp(pattern.data()) == nullptr) {
      throw std::runtime_error("bench rt: cannot create " + pattern + ": " + Errno());
    }
    path_ = pattern;
  }
  ~TempDir() {
    std::error_code ec;
    std::filesystem::remove_all(path_, ec);
  }
  TempDir(const TempDir&) = delete;
  TempDir& operator=(const TempDir&) = delete;
  const std::filesystem::path& path() const { return path_; }

 private:
  std::filesystem::path path_;
};

// ---------------------------------------------------------------------------------------------
// The cycle under test

// The controller's cycle on the wall clock against the drive emulators: the hardware interface,
// motion generator and ControlCycle of rt::Controller on a CycleThread, the emulators advanced at
// the end of each cycle as in lockstep. Each wake-up latency goes into a sample array allocated
// here. One CycleThread per block, at the block's phase; between blocks no thread runs, and the
// bus's time counts the periods run, so a pause is no silence on the bus (no heartbeat timeout).
class CycleUnderTest final : public rt::CycleTask, public rt::LockstepPlant {
 public:
  CycleUnderTest(const RtBenchOptions& o, const rt::RealtimeOptions& realtime, std::size_t capacity)
      : config_(o.devices),
        period_ns_(config_.bus.CyclePeriodNs()),
        realtime_(realtime),
        bus_({.bitrate_bps = config_.bus.bitrate_bps}),
        master_(bus_.AddPort()),
        drive_port_(bus_.AddPort()),
        hardware_(config_, master_),
        drives_(config_, drive_port_, HomeEmulatorOptions(config_, o.home_B_m)),
        kinematics_(config_.arm.tool_length_m),
        motion_(kinematics_, drivers::MotionLimitsFromConfig(config_), 1.0 / config_.bus.cycle_rate_hz),
        commands_(16),
        cycle_(hardware_, motion_, kinematics_, commands_, state_, rt::ControlConfig{}, this),
        samples_ns_(capacity, 0) {}
  ~CycleUnderTest() override {
    if (thread_) thread_->Stop();
  }
  CycleUnderTest(const CycleUnderTest&) = delete;
  CycleUnderTest& operator=(const CycleUnderTest&) = delete;

  // Cycle thread: the wake-up recorded before any work, then the controller's cycle on the bus's
  // time; after Write, the drives' side of the bus (AdvanceTo).
  void Cycle(const rt::CycleTiming& t) override {
    const std::size_t n = count_.load(std::memory_order_relaxed);
    if (n < record_end_) {
      samples_ns_[n] = (t.woke - t.scheduled).count();
      count_.store(n + 1, std::memory_order_release);
    }
    const std::int64_t index = first_index_ + t.index;
    last_index_ = index;
    // Every other cycle writes the trace (foresight run --profile): profiling on against off,
    // interleaved, so both see the same phases, load and drift.
    cycle_.SetProfile((index & 1) != 0 ? traced_.get() : plain_.get(), nullptr);
    cycle_.Cycle({index, rt::TimePoint(rt::Nanoseconds(index * period_ns_)), t.woke});
  }
  void AdvanceTo(std::int64_t now_ns) override {
    bus_.AdvanceTo(now_ns);
    drives_.Step(now_ns);
  }

  // Configures and enables the drives; nothing of this is measured.
  void BringUp() {
    Send(rt::ControlCommand::Kind::kConfigure);
    AwaitLifecycle(drivers::LifecycleState::kInactive, "configure");
    Send(rt::ControlCommand::Kind::kActivate);
    AwaitLifecycle(drivers::LifecycleState::kActive, "activate");
    // From here the cycle's compute counts: without a trace and with one (foresight run --profile).
    plain_ = std::make_unique<rt::ControllerProfile>(period_ns_, 0.0, false);
    traced_ = std::make_unique<rt::ControllerProfile>(period_ns_, 0.0, true);
  }

  // One measured block: `cycles` wake-ups with the deadlines at `phase`, the arm moving throughout.
  void MeasuredBlock(std::size_t cycles, rt::Nanoseconds phase) {
    const std::size_t first = count_.load(std::memory_order_relaxed);
    record_end_ = std::min(first + cycles, samples_ns_.size());
    KeepMoving(state_.Read());
    StartThread(phase);
    // One sleep for the block (a motion command outlasts it), so that this thread's wake-ups
    // do not fall among the cycle's; then short ones until the last wake-up is in.
    const rt::Nanoseconds block(static_cast<std::int64_t>(cycles + 2) * period_ns_);
    std::this_thread::sleep_for(block);
    const auto give_up = Clock::now() + block + std::chrono::seconds(2);
    while (count_.load(std::memory_order_acquire) < record_end_ && Clock::now() < give_up) {
      std::this_thread::sleep_for(std::chrono::milliseconds(5));
    }
    StopThread(true);
    // The block's trace records, drained off the cycle as --profile's writer thread does.
    rt::TraceRecord record;
    while (traced_->cycle_ring->TryPop(&record)) {
    }
    const std::size_t end = count_.load(std::memory_order_acquire);
    if (end - first != cycles) {
      throw std::runtime_error("bench rt: the cycle ran " + std::to_string(end - first) + " of " +
                               std::to_string(cycles) + " cycles of a block in twice its time");
    }
    blocks_.emplace_back(first, end);
  }

  // After the last block: throws if the arm faulted, stopped or refused its motion.
  void CheckHealthy() {
    const rt::RobotState& s = state_.Read();
    if (s.fault.reason != drivers::FaultReason::kNone || s.arm_stopped || s.arm != drivers::LifecycleState::kActive) {
      throw std::runtime_error("bench rt: the emulated arm stopped during the run: " +
                               hardware_.DescribeFault(hardware_.first_fault()));
    }
    if (s.motion_error != drivers::MotionError::kNone || s.setpoint_refused || s.commands_dropped > 0) {
      throw std::runtime_error("bench rt: the arm's motion was refused during the run (motion error " +
                               std::to_string(static_cast<int>(s.motion_error)) + ")");
    }
  }

  // Block k's latencies in whole microseconds, truncated and capped as cyclictest's.
  std::vector<std::int32_t> BlockUs(std::size_t k) const {
    std::vector<std::int32_t> us;
    for (std::size_t i = blocks_[k].first; i < blocks_[k].second; ++i) {
      us.push_back(static_cast<std::int32_t>(std::clamp<std::int64_t>(samples_ns_[i] / 1000, 0, kHistogramUs)));
    }
    return us;
  }
  std::size_t blocks() const { return blocks_.size(); }
  // The cycle's compute over every block, and over the blocks with or without the trace.
  rt::LatencySummary Compute() const {
    rt::LatencyHistogram all(period_ns_);
    all.Merge(plain_->cycle_compute);
    all.Merge(traced_->cycle_compute);
    return all.Snapshot();
  }
  rt::LatencySummary Compute(bool trace) const { return (trace ? traced_ : plain_)->cycle_compute.Snapshot(); }
  const rt::CycleStats& measured_stats() const { return measured_; }

 private:
  // A thread for this block, checked to be granted what the probe was (the sample bounds are
  // written before it starts and read only by it while it runs).
  void StartThread(rt::Nanoseconds phase) {
    thread_ = std::make_unique<rt::CycleThread>(clock_, rt::CycleConfig{rt::Nanoseconds(period_ns_), phase, realtime_});
    const rt::RealtimeReport r = thread_->Start(*this);
    if (r.fifo != (realtime_.fifo_priority > 0) || !r.pinned) {
      thread_->Stop();
      throw std::runtime_error("bench rt: the cycle thread was not granted the settings probed at start (" +
                               (r.warnings.empty() ? std::string("scheduling changed") : r.warnings.front()) + ")");
    }
  }
  // The next block's bus time goes on one period after this one's last cycle.
  void StopThread(bool measured) {
    thread_->Stop();
    if (measured) {
      const rt::CycleStats s = thread_->stats();
      measured_.cycles += s.cycles;
      measured_.overruns += s.overruns;
      measured_.skipped_periods += s.skipped_periods;
      measured_.longest_overrun_run = std::max(measured_.longest_overrun_run, s.longest_overrun_run);
      measured_.max_wake_latency_ns = std::max(measured_.max_wake_latency_ns, s.max_wake_latency_ns);
      measured_.max_compute_ns = std::max(measured_.max_compute_ns, s.max_compute_ns);
    }
    thread_.reset();
    first_index_ = last_index_ + 1;
  }

  void Send(rt::ControlCommand::Kind kind) {
    rt::ControlCommand c;
    c.kind = kind;
    commands_.TryPush(c);
  }

  // Runs the cycle until both devices reach `wanted` (or an error), within 10 s.
  void AwaitLifecycle(drivers::LifecycleState wanted, const char* what) {
    bool failed = false, reached = false;
    record_end_ = 0;
    StartThread(rt::Nanoseconds(-1));
    const auto end = Clock::now() + std::chrono::seconds(10);
    while (!failed && !reached && Clock::now() < end) {
      const rt::RobotState& s = state_.Read();
      failed = s.arm == drivers::LifecycleState::kError || s.gripper_state == drivers::LifecycleState::kError;
      reached = s.arm == wanted && s.gripper_state == wanted;
      std::this_thread::sleep_for(std::chrono::milliseconds(5));
    }
    StopThread(false);
    if (!reached) {
      throw std::runtime_error(
          std::string("bench rt: the emulated drives did not ") + what + ": " +
          (failed ? hardware_.DescribeFault(hardware_.first_fault()) : std::string("no answer within 10 s")));
    }
  }

  // A slow motion while measuring: over to the line's start, then straight lines back and forth
  // at the push speed (about 30 s), queued again once done.
  void KeepMoving(const rt::RobotState& s) {
    if (s.command_done != sent_id_) return;
    constexpr double kX_m = 0.45, kY_m = 0.10, kZ_m = 0.30;
    rt::ControlCommand c;
    c.kind = rt::ControlCommand::Kind::kMotion;
    c.id = sent_id_ + 1;
    c.primitives[0] = drivers::Primitive::MoveAbove(kX_m, -kY_m, kZ_m, 0.0);
    for (int i = 1; i < rt::ControlCommand::kMaxPrimitives; ++i) {
      c.primitives[static_cast<std::size_t>(i)] = drivers::Primitive::PushLine(kX_m, i % 2 == 1 ? kY_m : -kY_m);
    }
    c.count = rt::ControlCommand::kMaxPrimitives;
    if (commands_.TryPush(c)) sent_id_ = c.id;
  }

  drivers::DeviceConfig config_;
  std::int64_t period_ns_;
  rt::RealtimeOptions realtime_;
  drivers::VirtualCanBus bus_;
  drivers::VirtualCanPort& master_;
  drivers::VirtualCanPort& drive_port_;
  drivers::RobotHardware hardware_;
  sim_hil::DriveEmulatorSet drives_;
  drivers::Ur5eKinematics kinematics_;
  drivers::MotionGenerator motion_;
  rt::SpscQueue<rt::ControlCommand> commands_;
  rt::TripleBuffer<rt::RobotState> state_;
  rt::ControlCycle cycle_;
  std::unique_ptr<rt::ControllerProfile> plain_, traced_;
  rt::WallClock clock_;
  std::unique_ptr<rt::CycleThread> thread_;
  std::uint64_t sent_id_ = 0;
  rt::CycleStats measured_{};
  std::vector<std::pair<std::size_t, std::size_t>> blocks_;  // [first, end) sample of each block
  // The cycle thread's, while it runs.
  std::vector<std::int64_t> samples_ns_;
  std::size_t record_end_ = 0;
  std::atomic<std::size_t> count_{0};
  std::int64_t first_index_ = 1, last_index_ = 0;
};

// ---------------------------------------------------------------------------------------------
// The planner's load

// An MCTS planner as the controller makes it, deciding again and again on one scene on a
// normal-priority thread (its workers beside it), for the whole run.
class PlannerLoad {
 public:
  PlannerLoad(const RtBenchOptions& o, int cycle_cpu) {
    const sim_hil::Scenario scenario = sim_hil::LoadScenario(o.scene);
    sim_hil::WorldConfig wc;
    wc.collision_margin_m = sim_hil::DefaultCollisionMarginForFile_m(o.scene);
    world_ = sim_hil::ObservePlanar(sim_hil::ReferenceWorld(scenario, wc));
    EpisodeConfig episode;
    episode.planner = anytime_mcts::PlannerKind::kMcts;
    episode.threads = o.planner_threads;
    episode.grasp_threshold = o.grasp_threshold;
    episode.params = o.params;
    episode.worker_cpus = rt::PlannerCpus(cycle_cpu);
    planner_ = MakeEpisodePlanner(episode, 0);
    budget_ = anytime_mcts::DecisionBudget(anytime_mcts::PlannerKind::kMcts, o.budget_ms, std::nullopt, std::nullopt);
    decision_ms_.reserve(static_cast<std::size_t>(o.seconds * 1000.0 / std::max(1.0, o.budget_ms) * 4.0 + 1000.0));
    rt::Decide(*planner_, world_, budget_);  // a scene the model cannot take fails here, not on the thread
  }
  ~PlannerLoad() { Join(); }
  PlannerLoad(const PlannerLoad&) = delete;
  PlannerLoad& operator=(const PlannerLoad&) = delete;

  void Start() {
    thread_ = std::thread([this] {
      try {
        // A decision cut short by Stop() is not counted.
        while (!stop_.load(std::memory_order_relaxed)) {
          const double ms = rt::Decide(*planner_, world_, budget_).decision_ms;
          if (!stop_.load(std::memory_order_relaxed)) decision_ms_.push_back(ms);
        }
      } catch (...) {
        error_ = std::current_exception();
      }
    });
  }
  // Stops the loop; rethrows what ended it early.
  void Stop() {
    Join();
    if (error_) std::rethrow_exception(error_);
  }
  const std::vector<double>& decision_ms() const { return decision_ms_; }
  std::string workers() const {
    const anytime_mcts::WorkerAffinity a = planner_->worker_affinity();
    return a.asked.empty() ? std::string("any CPU") : "CPUs " + anytime_mcts::CpuList(a.asked);
  }

 private:
  void Join() {
    if (!thread_.joinable()) return;
    stop_.store(true, std::memory_order_relaxed);
    planner_->Stop();
    thread_.join();
  }

  models::PlanarWorld world_;
  std::unique_ptr<anytime_mcts::PushPlanner> planner_;
  anytime_mcts::Budget budget_;
  std::thread thread_;
  std::atomic<bool> stop_{false};
  std::vector<double> decision_ms_;
  std::exception_ptr error_;
};

// ---------------------------------------------------------------------------------------------
// cyclictest

struct CyclictestSetup {
  std::string program;
  int cpu = 0, online = 1, priority = 0, period_us = 0;
  std::size_t loops = 0;
  bool fifo = false, lock_memory = true;
};

// The command for one block: `loops` wake-ups, the first at the next full second plus `phase_us`
// plus a period (so at the phase the cycle's block of the pair has). Its main thread may run on
// any CPU, as the bench's. -p implies SCHED_FIFO (and overrides an earlier --policy), so the
// normal policy is asked for without it. --default-system: no /dev/cpu_dma_latency request (the
// controller makes none); on a VM with haltpoll it would make the guest poll when idle and
// flatter whichever side ran under it.
std::vector<std::string> CyclictestArgs(const CyclictestSetup& s, const std::filesystem::path& histfile, int phase_us) {
  std::vector<std::string> a = {s.program,
                                "-q",
                                "-t1",
                                "-a",
                                std::to_string(s.cpu),
                                "--mainaffinity=0-" + std::to_string(s.online - 1),
                                "-i",
                                std::to_string(s.period_us),
                                "-l",
                                std::to_string(s.loops),
                                "--secaligned=" + std::to_string(phase_us),
                                "-h",
                                std::to_string(kHistogramUs),
                                "--histfile=" + histfile.string(),
                                "--default-system"};
  if (s.fifo) {
    a.insert(a.end(), {"-p", std::to_string(s.priority), "--policy=fifo"});
  } else {
    a.push_back("--policy=other");
  }
  if (s.lock_memory) a.push_back("-m");
  return a;
}

std::vector<std::int32_t> RunCyclictestBlock(const CyclictestSetup& s, const std::filesystem::path& dir,
                                             std::size_t block, int phase_us) {
  const std::filesystem::path histfile = dir / ("cyclictest-" + std::to_string(block) + ".hist");
  const std::vector<std::string> args = CyclictestArgs(s, histfile, phase_us);
  ChildProcess child(args, dir / ("cyclictest-" + std::to_string(block) + ".log"), false);
  const int status = child.Wait();
  // cyclictest exits 0 on a bad option too: the histogram is what tells.
  if (status != 0 || !std::filesystem::exists(histfile)) {
    throw std::runtime_error(
        "bench rt: cyclictest " +
        std::string(status != 0 ? "exited with status " + std::to_string(status) : "wrote no histogram") + " (" +
        CommandLine(args) + "): " + LogTail(child.log()));
  }
  std::vector<std::int32_t> samples = HistogramSamples(ParseCyclictestHistogram(ReadText(histfile), histfile.string()));
  if (samples.size() != s.loops) {
    throw std::runtime_error("bench rt: cyclictest recorded " + std::to_string(samples.size()) + " samples of " +
                             std::to_string(s.loops) + " in " + histfile.string());
  }
  return samples;
}

// stress-ng's load, bounded by its own timeout too.
std::vector<std::string> StressArgs(const std::string& program, int cpus, int seconds) {
  return {
      program, "--cpu",     std::to_string(cpus),          "--cpu-load", "50", "--io", "1", "--vm", "1", "--vm-bytes",
      "128M",  "--timeout", std::to_string(seconds) + "s", "--quiet"};
}

// ---------------------------------------------------------------------------------------------
// The report

std::vector<std::int32_t> Concat(const std::vector<std::vector<std::int32_t>>& blocks) {
  std::vector<std::int32_t> all;
  for (const auto& b : blocks) all.insert(all.end(), b.begin(), b.end());
  return all;
}

nlohmann::json LatencyFigures(std::vector<std::int32_t> all, const std::string& prefix) {
  nlohmann::json j;
  j[prefix + "_p50"] = NearestRankPercentile(all, 50.0);
  j[prefix + "_p99"] = NearestRankPercentile(all, 99.0);
  j[prefix + "_p999"] = NearestRankPercentile(all, 99.9);
  j[prefix + "_max"] = NearestRankPercentile(all, 100.0);
  return j;
}

nlohmann::json BlockP999(const std::vector<std::vector<std::int32_t>>& blocks) {
  nlohmann::json j = nlohmann::json::array();
  for (std::vector<std::int32_t> b : blocks) j.push_back(NearestRankPercentile(b, 99.9));
  return j;
}

void Validate(const RtBenchOptions& o) {
  if (o.block_seconds < 1) {
    throw std::invalid_argument("bench rt: block_seconds must be at least 1, got " + std::to_string(o.block_seconds));
  }
  if (o.seconds < 2 * o.block_seconds) {
    throw std::invalid_argument("bench rt: seconds (" + std::to_string(o.seconds) +
                                ") must hold at least one block of each kind (2 x " + std::to_string(o.block_seconds) +
                                " s)");
  }
  const std::int64_t period_ns = o.devices.bus.CyclePeriodNs();
  if (period_ns % 1000 != 0) {
    throw std::invalid_argument("bench rt: the bus cycle (" + std::to_string(period_ns) +
                                " ns) must be whole microseconds for cyclictest -i");
  }
  if (o.bootstrap_resamples < 10) throw std::invalid_argument("bench rt: bootstrap_resamples must be at least 10");
  rt::ValidateRealtimeOptions({.fifo_priority = o.fifo_priority, .cpu = o.cpu});
}

// Applies the cycle's settings to a short-lived thread: what the cycle thread will be granted.
rt::RealtimeReport Probe(const rt::RealtimeOptions& options) {
  rt::RealtimeReport r;
  std::thread([&] { r = rt::ApplyToThisThread(options); }).join();
  return r;
}

}  // namespace

// ---------------------------------------------------------------------------------------------
// Pure parts

CyclictestHistogram ParseCyclictestHistogram(std::string_view text, std::string_view source) {
  CyclictestHistogram h;
  std::int64_t total = -1;
  int line_no = 0, total_line = 0;
  auto fail = [&](const std::string& what) {
    throw std::runtime_error(std::string(source) + ":" + std::to_string(line_no) + ": " + what);
  };
  // "<key> <number>" in a comment line, e.g. "# Total: 000000750": one thread's figure.
  auto number_after = [&](std::string_view line, std::string_view key) {
    const std::string_view rest = line.substr(line.find(key) + key.size());
    const char* p = rest.data();
    const char* end = rest.data() + rest.size();
    while (p != end && *p == ' ') ++p;
    std::int64_t v = 0;
    const auto parsed = std::from_chars(p, end, v);
    p = parsed.ptr;
    while (p != end && *p == ' ') ++p;
    if (parsed.ec != std::errc() || p != end) {
      fail("expected one number after '" + std::string(key) + "' (one thread: cyclictest -t1), got '" +
           std::string(line) + "'");
    }
    return v;
  };
  while (!text.empty()) {
    ++line_no;
    const std::size_t eol = text.find('\n');
    std::string_view line = text.substr(0, eol);
    text = eol == std::string_view::npos ? std::string_view() : text.substr(eol + 1);
    if (!line.empty() && line.back() == '\r') line.remove_suffix(1);
    if (line.empty()) continue;
    if (line.front() == '#') {
      if (line.find("Total:") != std::string_view::npos) {
        total = number_after(line, "Total:");
        total_line = line_no;
      }
      if (line.find("Histogram Overflows:") != std::string_view::npos)
        h.overflows = number_after(line, "Histogram Overflows:");
      continue;
    }
    // "<bin> <count>": bins consecutive from 0.
    std::int64_t bin = 0, count = 0;
    const char* p = line.data();
    const char* end = line.data() + line.size();
    auto r1 = std::from_chars(p, end, bin);
    const char* q = r1.ptr;
    while (q != end && (*q == ' ' || *q == '\t')) ++q;
    auto r2 = std::from_chars(q, end, count);
    const char* tail = r2.ptr;
    while (tail != end && (*tail == ' ' || *tail == '\t')) ++tail;
    if (r1.ec != std::errc() || r2.ec != std::errc() || q == r1.ptr || tail != end || count < 0) {
      fail("expected '<latency us> <count>' (one thread: cyclictest -t1), got '" + std::string(line) + "'");
    }
    if (bin != static_cast<std::int64_t>(h.counts.size())) {
      fail("expected bin " + std::to_string(h.counts.size()) + ", got " + std::to_string(bin));
    }
    h.counts.push_back(count);
  }
  if (h.counts.empty()) fail("no histogram lines (was cyclictest run with -h and --histfile?)");
  std::int64_t sum = 0;
  for (std::int64_t c : h.counts) sum += c;
  if (total >= 0 && total != sum) {
    line_no = total_line;
    fail("'# Total: " + std::to_string(total) + "' does not match the " + std::to_string(sum) + " samples in the bins");
  }
  return h;
}

std::vector<std::int32_t> HistogramSamples(const CyclictestHistogram& h) {
  std::vector<std::int32_t> samples;
  for (std::size_t us = 0; us < h.counts.size(); ++us)
    samples.insert(samples.end(), static_cast<std::size_t>(h.counts[us]), static_cast<std::int32_t>(us));
  samples.insert(samples.end(), static_cast<std::size_t>(h.overflows), static_cast<std::int32_t>(h.counts.size()));
  return samples;
}

std::int32_t NearestRankPercentile(std::span<std::int32_t> samples, double q) {
  if (samples.empty()) throw std::invalid_argument("percentile: no samples");
  if (!(q > 0.0 && q <= 100.0)) {
    throw std::invalid_argument("percentile: q must be in (0, 100], got " + std::to_string(q));
  }
  // Rank ceil(q n / 100), 1-based; the small tolerance keeps 99.9 % of 1000 at rank 999.
  const double n = static_cast<double>(samples.size());
  const auto rank = static_cast<std::size_t>(std::clamp(std::ceil(q / 100.0 * n - 1e-9), 1.0, n));
  const auto nth = samples.begin() + static_cast<std::ptrdiff_t>(rank - 1);
  std::nth_element(samples.begin(), nth, samples.end());
  return *nth;
}

RatioInterval PairedBlockBootstrap(const std::vector<std::vector<std::int32_t>>& ours,
                                   const std::vector<std::vector<std::int32_t>>& theirs, double q, int resamples,
                                   std::uint64_t seed) {
  if (ours.empty() || ours.size() != theirs.size()) {
    throw std::invalid_argument("block bootstrap: expected equal, non-zero numbers of blocks, got " +
                                std::to_string(ours.size()) + " and " + std::to_string(theirs.size()));
  }
  if (resamples < 1) throw std::invalid_argument("block bootstrap: resamples must be positive");
  std::size_t most = 0;
  for (std::size_t k = 0; k < ours.size(); ++k) {
    if (ours[k].empty() || theirs[k].empty()) {
      throw std::invalid_argument("block bootstrap: block " + std::to_string(k) + " is empty");
    }
    most = std::max({most, ours[k].size(), theirs[k].size()});
  }
  const auto ratio = [q](std::vector<std::int32_t>& a, std::vector<std::int32_t>& b) {
    const double den = NearestRankPercentile(b, q);
    return den > 0.0 ? NearestRankPercentile(a, q) / den : std::numeric_limits<double>::quiet_NaN();
  };
  std::vector<std::int32_t> a = Concat(ours), b = Concat(theirs);
  RatioInterval r;
  r.ratio = ratio(a, b);
  // Resample pairs of blocks: both sides of a pair together, so what a stretch of time did to
  // one it did to the other.
  a.reserve(most * ours.size());
  b.reserve(most * ours.size());
  models::RandomStream rng(models::HashKeys(seed, 0xb10c));
  std::vector<double> ratios;
  ratios.reserve(static_cast<std::size_t>(resamples));
  for (int i = 0; i < resamples; ++i) {
    a.clear();
    b.clear();
    for (std::size_t k = 0; k < ours.size(); ++k) {
      const std::size_t j = rng.Below(ours.size());
      a.insert(a.end(), ours[j].begin(), ours[j].end());
      b.insert(b.end(), theirs[j].begin(), theirs[j].end());
    }
    ratios.push_back(ratio(a, b));
  }
  r.lo = Percentile(ratios, 2.5);
  r.hi = Percentile(ratios, 97.5);
  return r;
}

std::vector<int> BlockPhasesUs(std::size_t pairs, int period_us, std::uint64_t seed) {
  if (pairs == 0 || period_us <= 0) throw std::invalid_argument("block phases: expected pairs and a period, got none");
  // Pair k's stratum is order[k]: the strata in a seeded random order (Fisher-Yates).
  models::RandomStream rng(models::HashKeys(seed, 0x9a5e));
  std::vector<std::size_t> order(pairs);
  for (std::size_t k = 0; k < pairs; ++k) order[k] = k;
  for (std::size_t k = pairs - 1; k > 0; --k) std::swap(order[k], order[rng.Below(k + 1)]);
  std::vector<int> phases;
  const double width_us = static_cast<double>(period_us) / static_cast<double>(pairs);
  for (std::size_t k = 0; k < pairs; ++k) {
    const double at_us = (static_cast<double>(order[k]) + rng.Uniform()) * width_us;
    phases.push_back(std::min(static_cast<int>(at_us), period_us - 1));
  }
  return phases;
}

// ---------------------------------------------------------------------------------------------
// The run

namespace {

// Where and how both sides run: memory locked, the same CPU, SCHED_FIFO at the same priority
// where granted, else both under the normal scheduler.
struct Placement {
  int online = 1, cpu = 0, priority = 0;
  bool fifo = false, memory_locked = false;
  std::vector<std::string> warnings;
};

Placement Place(const RtBenchOptions& o) {
  Placement p;
  p.online = rt::OnlineCpus();
  p.cpu = o.cpu >= 0 ? o.cpu : p.online - 1;
  if (o.lock_memory) {
    rt::RealtimeReport m = rt::LockProcessMemory();
    p.memory_locked = m.memory_locked;
    p.warnings = std::move(m.warnings);
  }
  const rt::RealtimeReport probe = Probe({.fifo_priority = o.fifo_priority, .cpu = p.cpu});
  if (!probe.pinned) {
    throw std::runtime_error("bench rt: cannot pin to CPU " + std::to_string(p.cpu) + ": " + probe.warnings.back());
  }
  p.fifo = probe.fifo;
  p.priority = p.fifo ? o.fifo_priority : 0;
  if (!p.fifo && o.fifo_priority > 0) {
    // cyclictest (rt-tests 2.x) insists on being allowed SCHED_FIFO 1 even under --policy=other.
    if (!Probe({.fifo_priority = 1, .cpu = p.cpu}).fifo) {
      throw std::runtime_error("bench rt: " + probe.warnings.front() +
                               "; cyclictest cannot run either: it refuses to start where SCHED_FIFO is refused, "
                               "even for the normal policy");
    }
    p.warnings.push_back(probe.warnings.front() + "; cyclictest runs under the normal policy too");
  }
  return p;
}

// Both sides' latencies (us) block by block, pair k being ours[k] and theirs[k].
struct Measured {
  std::vector<std::vector<std::int32_t>> ours, theirs;
  std::vector<int> phase_us;
};

nlohmann::json Report(const RtBenchOptions& o, const Placement& p, const Measured& m, const CycleUnderTest& cycle,
                      const PlannerLoad& planner, const std::vector<std::string>& stress_args,
                      const CyclictestSetup& ct) {
  const RatioInterval r999 = PairedBlockBootstrap(m.ours, m.theirs, 99.9, o.bootstrap_resamples, o.seed);
  const RatioInterval r99 = PairedBlockBootstrap(m.ours, m.theirs, 99.0, o.bootstrap_resamples, o.seed);
  const rt::CycleStats& stats = cycle.measured_stats();
  nlohmann::json j;
  // Placement and size.
  j["policy"] = p.fifo ? "SCHED_FIFO" : "SCHED_OTHER";
  j["priority"] = p.priority;
  j["cpu"] = p.cpu;
  j["online_cpus"] = p.online;
  j["memory_locked"] = p.memory_locked;
  j["samples"] = Concat(m.ours).size();
  j["cyclictest_samples"] = Concat(m.theirs).size();
  j["blocks"] = m.ours.size();
  j["block_seconds"] = o.block_seconds;
  j["seconds"] = 2 * static_cast<int>(m.ours.size()) * o.block_seconds;
  j["period_us"] = ct.period_us;
  j["resolution_us"] = 1;
  // The latencies and their ratio.
  j.update(LatencyFigures(Concat(m.ours), "wakeup_us"));
  j.update(LatencyFigures(Concat(m.theirs), "cyclictest_us"));
  j["ratio_p999"] = r999.ratio;
  j["ratio_p999_ci95"] = {r999.lo, r999.hi};
  j["ratio_p99"] = r99.ratio;
  j["ratio_p99_ci95"] = {r99.lo, r99.hi};
  j["bootstrap"] = {{"resamples", o.bootstrap_resamples}, {"seed", o.seed}, {"unit", "block pairs"}};
  j["block_phase_us"] = m.phase_us;
  j["block_wakeup_us_p999"] = BlockP999(m.ours);
  j["block_cyclictest_us_p999"] = BlockP999(m.theirs);
  // The cycle's own work and the planner's decisions.
  const rt::LatencySummary compute = cycle.Compute(), plain = cycle.Compute(false), traced = cycle.Compute(true);
  j["cycle_compute_us_p50"] = 1e-3 * static_cast<double>(compute.p50_ns);
  j["cycle_compute_us_p99"] = 1e-3 * static_cast<double>(compute.p99_ns);
  j["cycle_compute_us_max"] = 1e-3 * static_cast<double>(compute.max_ns);
  // Profiling on (the trace ring written every cycle) against off, over the same run's blocks.
  j["cycle_compute_us_p99_profiling_off"] = 1e-3 * static_cast<double>(plain.p99_ns);
  j["cycle_compute_us_p99_profiling_on"] = 1e-3 * static_cast<double>(traced.p99_ns);
  j["profiling_cost_us_p99"] = 1e-3 * static_cast<double>(traced.p99_ns - plain.p99_ns);
  j["cycles"] = stats.cycles;
  j["overruns"] = stats.overruns;
  j["skipped_periods"] = stats.skipped_periods;
  const std::vector<double>& decisions = planner.decision_ms();
  j["decisions"] = decisions.size();
  j["decision_ms_p99"] = decisions.empty() ? nlohmann::json(nullptr) : nlohmann::json(Percentile(decisions, 99.0));
  j["decision_budget_ms"] = o.budget_ms;
  j["planner_threads"] = o.planner_threads;
  j["planner_workers"] = planner.workers();
  j["perception_ms_p99"] = nullptr;  // measured by foresight run --profile
  j["end_to_end_ms_p99"] = nullptr;
  // How it ran.
  j["scene"] = o.scene.string();
  j["load"] = CommandLine(std::vector<std::string>(stress_args.begin() + 1, stress_args.end()));
  j["cyclictest"] = CommandLine(CyclictestArgs(ct, "FILE", 0)) + " (--secaligned: each pair's phase)";
  j["power_management"] = "untuned on both sides (cyclictest --default-system)";
  j["warnings"] = p.warnings;
  return j;
}

}  // namespace

nlohmann::json RunRtBench(const RtBenchOptions& o) {
  // Missing programs first: the commonest failure, before anything takes time.
  const std::string cyclictest = RequireProgram(o.cyclictest, "rt-tests");
  const std::string stress_ng = RequireProgram(o.stress_ng, "stress-ng");
  Validate(o);
  const Placement p = Place(o);
  const std::int64_t period_ns = o.devices.bus.CyclePeriodNs();
  const auto pairs = static_cast<std::size_t>(o.seconds / (2 * o.block_seconds));
  const auto cycles_per_block =
      static_cast<std::size_t>(static_cast<std::int64_t>(o.block_seconds) * 1'000'000'000 / period_ns);
  const CyclictestSetup ct{.program = cyclictest,
                           .cpu = p.cpu,
                           .online = p.online,
                           .priority = p.priority,
                           .period_us = static_cast<int>(period_ns / 1000),
                           .loops = cycles_per_block,
                           .fifo = p.fifo,
                           .lock_memory = o.lock_memory};

  // The cycle brought up, then the load: the planner and stress-ng, for the whole run.
  CycleUnderTest cycle(o, {.fifo_priority = p.priority, .cpu = p.cpu, .lock_memory = o.lock_memory},
                       pairs * cycles_per_block);
  cycle.BringUp();
  PlannerLoad planner(o, p.cpu);
  const TempDir dir;
  const std::vector<std::string> stress_args = StressArgs(stress_ng, p.online, 2 * o.seconds + 120);
  ChildProcess stress(stress_args, dir.path() / "stress-ng.log", true);
  std::this_thread::sleep_for(std::chrono::seconds(1));  // its workers up
  if (!stress.Running()) {
    throw std::runtime_error("bench rt: stress-ng ended at once (" + CommandLine(stress_args) +
                             "): " + LogTail(stress.log()));
  }
  planner.Start();

  // ABBA: pair k runs ours first when k is even, cyclictest first when odd, so that a drift over
  // the run weighs on both alike. Both blocks of a pair wake at the same phase to the clock (to
  // the kernel's tick where the period is a multiple of it).
  Measured m;
  m.phase_us = BlockPhasesUs(pairs, ct.period_us, o.seed);
  for (std::size_t k = 0; k < pairs; ++k) {
    const auto phase = std::chrono::microseconds(m.phase_us[k]);
    if (k % 2 == 0) cycle.MeasuredBlock(cycles_per_block, phase);
    m.theirs.push_back(RunCyclictestBlock(ct, dir.path(), k, m.phase_us[k]));
    if (k % 2 == 1) cycle.MeasuredBlock(cycles_per_block, phase);
  }

  // The load ended; it must have lasted, and the arm must still be well.
  const bool load_throughout = stress.Running();
  planner.Stop();
  stress.End(std::chrono::seconds(3));
  if (!load_throughout) {
    throw std::runtime_error("bench rt: stress-ng ended before the run did: " + LogTail(stress.log()));
  }
  cycle.CheckHealthy();
  for (std::size_t k = 0; k < cycle.blocks(); ++k) m.ours.push_back(cycle.BlockUs(k));
  return Report(o, p, m, cycle, planner, stress_args, ct);
}

}  // namespace foresight::bench
