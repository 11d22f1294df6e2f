#include "foresight/rt/sim_link.hpp"

#include <fcntl.h>
#include <linux/futex.h>
#include <sys/mman.h>
#include <sys/stat.h>
#include <sys/syscall.h>
#include <unistd.h>

#include <cerrno>
#include <chrono>
#include <cstring>
#include <stdexcept>
#include <thread>

namespace foresight::rt {
namespace {

static_assert(std::atomic<std::uint32_t>::is_always_lock_free && std::atomic<std::int64_t>::is_always_lock_free,
              "the clock segment's words must be lock-free to be shared between processes");

std::int64_t SteadyNs() { return std::chrono::steady_clock::now().time_since_epoch().count(); }

[[noreturn]] void Fail(const std::string& name, const std::string& what) {
  throw std::runtime_error("simulator clock segment " + name + ": " + what);
}

SimClockWords* Map(int fd, const std::string& name) {
  void* base = ::mmap(nullptr, sizeof(SimClockWords), PROT_READ | PROT_WRITE, MAP_SHARED, fd, 0);
  const int error = errno;
  ::close(fd);
  if (base == MAP_FAILED) Fail(name, std::string("mmap: ") + std::strerror(error));
  return static_cast<SimClockWords*>(base);
}

}  // namespace

void FutexWait(std::atomic<std::uint32_t>& word, std::uint32_t expected, std::int64_t timeout_ns) {
  if (word.load(std::memory_order_acquire) != expected) return;
  timespec t{};
  t.tv_sec = static_cast<time_t>(timeout_ns / 1'000'000'000);
  t.tv_nsec = static_cast<long>(timeout_ns % 1'000'000'000);
  // Shared (not FUTEX_PRIVATE): the word lives in memory both processes map.
  ::syscall(SYS_futex, reinterpret_cast<std::uint32_t*>(&word), FUTEX_WAIT, expected, &t, nullptr, 0);
}

void FutexWake(std::atomic<std::uint32_t>& word) {
  ::syscall(SYS_futex, reinterpret_cast<std::uint32_t*>(&word), FUTEX_WAKE, INT32_MAX, nullptr, nullptr, 0);
}

SimClockSegment SimClockSegment::Create(const std::string& name, std::int64_t period_ns) {
  ::shm_unlink(name.c_str());  // a segment left by a simulator that died
  const int fd = ::shm_open(name.c_str(), O_CREAT | O_EXCL | O_RDWR, 0600);
  if (fd < 0) Fail(name, std::string("shm_open: ") + std::strerror(errno));
  if (::ftruncate(fd, sizeof(SimClockWords)) != 0) {
    const int error = errno;
    ::close(fd);
    Fail(name, std::string("ftruncate: ") + std::strerror(error));
  }
  SimClockWords* w = Map(fd, name);
  // A fresh mapping is zero-filled; the header goes last, so an opener never sees half of it.
  w->period_ns = period_ns;
  w->version = kSimClockVersion;
  w->simulator_pid.store(static_cast<std::int32_t>(::getpid()), std::memory_order_relaxed);
  std::atomic_thread_fence(std::memory_order_release);
  reinterpret_cast<std::atomic<std::uint64_t>*>(&w->magic)->store(kSimClockMagic, std::memory_order_release);
  return SimClockSegment(name, w, true);
}

SimClockSegment SimClockSegment::Open(const std::string& name) {
  const int fd = ::shm_open(name.c_str(), O_RDWR, 0);
  if (fd < 0)
    Fail(name, errno == ENOENT ? "missing (is foresight sim-hil running?)"
                               : std::string("shm_open: ") + std::strerror(errno));
  struct stat st {};
  if (::fstat(fd, &st) != 0 || static_cast<std::size_t>(st.st_size) < sizeof(SimClockWords)) {
    ::close(fd);
    Fail(name, "too small to be a clock segment (" + std::to_string(st.st_size) + " bytes)");
  }
  SimClockWords* w = Map(fd, name);
  const std::uint64_t magic = reinterpret_cast<std::atomic<std::uint64_t>*>(&w->magic)->load(std::memory_order_acquire);
  std::string problem;
  if (magic != kSimClockMagic) problem = "not a Foresight simulator clock segment";
  if (problem.empty() && w->version != kSimClockVersion) {
    problem = "version " + std::to_string(w->version) + ", expected " + std::to_string(kSimClockVersion);
  }
  if (!problem.empty()) {
    ::munmap(w, sizeof(SimClockWords));
    Fail(name, problem);
  }
  return SimClockSegment(name, w, false);
}

SimClockSegment::SimClockSegment(SimClockSegment&& other) noexcept
    : name_(std::move(other.name_)), words_(other.words_), owner_(other.owner_) {
  other.words_ = nullptr;
  other.owner_ = false;
}

SimClockSegment::~SimClockSegment() {
  if (words_ == nullptr) return;
  ::munmap(words_, sizeof(SimClockWords));
  if (owner_) ::shm_unlink(name_.c_str());
}

namespace {

// Waits for the simulator's segment to appear (either process may start first).
SimClockSegment OpenWaiting(const std::string& name, std::int64_t wait_ns) {
  const std::int64_t give_up = SteadyNs() + wait_ns;
  for (;;) {
    try {
      return SimClockSegment::Open(name);
    } catch (const std::runtime_error&) {
      if (SteadyNs() >= give_up) throw;
    }
    std::this_thread::sleep_for(std::chrono::milliseconds(20));
  }
}

}  // namespace

SimLink::SimLink(const std::string& segment, drivers::CountedTransport& transport, std::int64_t period_ns,
                 std::int64_t wait_ns, std::int64_t answer_timeout_ns)
    : segment_(OpenWaiting(segment, wait_ns)), transport_(transport), answer_timeout_ns_(answer_timeout_ns) {
  SimClockWords& w = segment_.words();
  if (w.period_ns != period_ns) {
    throw std::runtime_error("simulator clock segment " + segment + ": the simulator steps " +
                             std::to_string(w.period_ns) + " ns per period, the controller's cycle is " +
                             std::to_string(period_ns) + " ns (are both using the same drives.yaml?)");
  }
  // A new session: counters from zero, then the simulator's acknowledgement.
  session_ = w.session.load(std::memory_order_acquire) + 1;
  w.controller_finished.store(0, std::memory_order_relaxed);
  w.controller_frames.store(0, std::memory_order_relaxed);
  w.request.store(0, std::memory_order_relaxed);
  w.controller_pid.store(static_cast<std::int32_t>(::getpid()), std::memory_order_relaxed);
  w.session.store(session_, std::memory_order_release);
  FutexWake(w.request);
  const std::int64_t give_up = SteadyNs() + wait_ns;
  while (w.acked_session.load(std::memory_order_acquire) != session_) {
    if (SteadyNs() >= give_up) {
      throw std::runtime_error("simulator clock segment " + segment + ": the simulator (pid " +
                               std::to_string(w.simulator_pid.load()) + ") did not acknowledge the session");
    }
    FutexWait(w.done, w.done.load(std::memory_order_acquire), 20'000'000);
  }
  tx_base_ = transport_.frames_sent();
  transport_.Pump();
  rx_base_ = transport_.frames_arrived();
  alive_ = std::thread([this] {
    while (!stop_alive_.load(std::memory_order_relaxed)) {
      segment_.words().controller_alive.fetch_add(1, std::memory_order_relaxed);
      std::this_thread::sleep_for(std::chrono::milliseconds(50));
    }
  });
}

SimLink::~SimLink() {
  stop_alive_.store(true, std::memory_order_relaxed);
  alive_.join();
  SimClockWords& w = segment_.words();
  w.controller_finished.store(session_, std::memory_order_release);
  FutexWake(w.request);
}

void SimLink::AdvanceTo(std::int64_t now_ns) {
  SimClockWords& w = segment_.words();
  ++stats_.periods;
  ++request_;
  w.request_end_ns.store(now_ns, std::memory_order_relaxed);
  w.controller_frames.store(transport_.frames_sent() - tx_base_, std::memory_order_relaxed);
  w.request.store(request_, std::memory_order_release);
  FutexWake(w.request);

  // The simulator's answer: the period stepped, then every frame it sent in it.
  const std::int64_t give_up = SteadyNs() + answer_timeout_ns_;
  std::uint32_t done = w.done.load(std::memory_order_acquire);
  while (done != request_ && SteadyNs() < give_up) {
    FutexWait(w.done, done, give_up - SteadyNs());
    done = w.done.load(std::memory_order_acquire);
  }
  if (done != request_) {
    ++stats_.lost_answers;
    return;
  }
  const std::uint64_t expected = w.sim_frames.load(std::memory_order_acquire);
  if (transport_.AwaitArrived(rx_base_ + expected, give_up)) return;
  // What is lost is not waited for again.
  stats_.missing_frames += rx_base_ + expected - transport_.frames_arrived();
  rx_base_ = transport_.frames_arrived() - expected;
}

void LockstepCamera::AdvanceTo(std::int64_t now_ns) {
  plant_.AdvanceTo(now_ns);
  const std::int64_t pending = pending_ns_.load(std::memory_order_acquire);
  if (pending < 0) return;
  std::int64_t capture_ns = 0;
  std::uint64_t sequence = 0;
  if (!source_.Peek(&capture_ns, &sequence) || capture_ns < pending) return;
  // The first frame taken at or after the wanted moment is in the ring: hold the clock here.
  pending_ns_.store(-1, std::memory_order_relaxed);
  ready_.store(true, std::memory_order_release);
  clock_.Hold(true);
}

void LockstepCamera::Want(std::int64_t not_before_ns) {
  if (not_before_ns != wanted_ns_) {
    wanted_ns_ = not_before_ns;
    pending_ns_.store(not_before_ns, std::memory_order_release);
  }
  // While the request is pending, time runs. A hold seen before the pending request was made is
  // from before the answer (the answer clears the request, then holds), so releasing it never
  // lets time run past a frame the mission has not seen.
  if (clock_.held() && pending_ns_.load(std::memory_order_acquire) >= 0) clock_.Hold(false);
}

bool LockstepCamera::Grab(perception::CameraFrame* frame) {
  if (!ready_.exchange(false, std::memory_order_acq_rel)) return false;
  if (source_.Grab(frame)) return true;
  // The answering frame could not be read: ask again rather than hold the clock for nothing.
  pending_ns_.store(wanted_ns_, std::memory_order_release);
  clock_.Hold(false);
  return false;
}

}  // namespace foresight::rt
