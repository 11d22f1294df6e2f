// Lockstep with a simulator in another process (foresight sim-hil): the two processes share a
// small clock segment in POSIX shared memory, and the CAN frames go over a real transport (CAN
// over UDP, or SocketCAN). Each control period the controller writes how far its clock has gone and how many
// frames it sent, then waits (futex) until the simulator has stepped to that time and says how
// many frames it sent back; the link then waits until all of them have arrived, so the cycle's
// next Read sees exactly what an in-process plant would have delivered. The layout of the
// segment is docs/hil.md.
//
// Either side may start first: the simulator creates the segment, the controller waits for it
// (up to its wait time) and opens a new session, which the simulator acknowledges; while the
// controller's process lives it bumps a keep-alive word, so a decision taken on a held clock is
// not mistaken for a dead controller. A simulator
// that stops answering is waited for `answer_timeout_ns` (wall time) per period, then counted
// lost (the cycle goes on: the drives' silence then faults the arm); a lost peer never hangs.
//
// LockstepCamera stands between the controller's perception thread and a shared-memory camera
// ring in lockstep: it passes on the mission's wanted moment, lets time run until a frame taken
// at or after it has been published, then holds the virtual clock at that period's end, so the
// frame the mission sees, and the moment it decides at, are fixed by the episode.
#pragma once

#include "foresight/drivers/counted_transport.hpp"
#include "foresight/perception/shm_camera.hpp"
#include "foresight/rt/clock.hpp"
#include "foresight/rt/control_cycle.hpp"

#include <atomic>
#include <cstdint>
#include <string>
#include <thread>

namespace foresight::rt {

// The shared words (docs/hil.md). Counters are per session; futex words are 32-bit.
struct SimClockWords {
  std::uint64_t magic;
  std::uint32_t version;
  std::uint32_t reserved;
  std::int64_t period_ns;                          // the simulator's control period
  std::atomic<std::uint32_t> session;              // controller: its run (a new value: a new session)
  std::atomic<std::uint32_t> request;              // controller: periods asked for (futex word)
  std::atomic<std::int64_t> request_end_ns;        // controller: the end of the asked period, its clock
  std::atomic<std::uint64_t> controller_frames;    // controller: frames sent through the asked period
  std::atomic<std::uint32_t> acked_session;        // simulator: the session it steps
  std::atomic<std::uint32_t> done;                 // simulator: periods stepped (futex word)
  std::atomic<std::uint64_t> sim_frames;           // simulator: frames sent through the done period
  std::atomic<std::uint32_t> controller_finished;  // controller: its mission ended (the session's last word)
  std::atomic<std::int32_t> simulator_pid;
  std::atomic<std::int32_t> controller_pid;
  std::atomic<std::uint32_t>
      controller_alive;  // controller: bumped every 50 ms while it runs (a long decision is not silence)
};

inline constexpr std::uint64_t kSimClockMagic = 0x4B4C434C4D495346ull;  // "FSIMLCLK"
inline constexpr std::uint32_t kSimClockVersion = 1;

// One mapping of the clock segment. Create (the simulator: replaces a stale one, removes it when
// destroyed) or Open (the controller; throws std::runtime_error naming the segment and what is
// wrong: missing, too small, not a clock segment, another version).
class SimClockSegment {
 public:
  static SimClockSegment Create(const std::string& name, std::int64_t period_ns);
  static SimClockSegment Open(const std::string& name);
  SimClockSegment(SimClockSegment&& other) noexcept;
  SimClockSegment& operator=(SimClockSegment&&) = delete;
  SimClockSegment(const SimClockSegment&) = delete;
  ~SimClockSegment();

  SimClockWords& words() const { return *words_; }
  const std::string& name() const { return name_; }

 private:
  SimClockSegment(std::string name, SimClockWords* words, bool owner)
      : name_(std::move(name)), words_(words), owner_(owner) {}
  std::string name_;
  SimClockWords* words_ = nullptr;
  bool owner_ = false;
};

// Futex wait on a 32-bit word in shared memory while it holds `expected`, at most timeout_ns
// (wall time); returns at once when it holds another value. Wake wakes every waiter.
void FutexWait(std::atomic<std::uint32_t>& word, std::uint32_t expected, std::int64_t timeout_ns);
void FutexWake(std::atomic<std::uint32_t>& word);

struct SimLinkStats {
  std::uint64_t periods = 0;
  std::uint64_t lost_answers = 0;    // periods the simulator did not answer within the timeout
  std::uint64_t missing_frames = 0;  // frames it said it sent that did not arrive in time
};

// The controller's plant when the simulator is another process. The controller's bus must be
// `transport` (CAN over UDP or SocketCAN, counted), so that what it sends is what is announced.
class SimLink final : public LockstepPlant {
 public:
  // Opens the segment (waiting up to wait_ns of wall time for the simulator to create it) and a
  // new session on it; throws std::runtime_error when no simulator answers in that time. The
  // transport must outlive the link.
  SimLink(const std::string& segment, drivers::CountedTransport& transport, std::int64_t period_ns,
          std::int64_t wait_ns, std::int64_t answer_timeout_ns = 1'000'000'000);
  ~SimLink() override;  // tells the simulator the session is over

  // Cycle thread: asks for the period ending at now_ns and waits for the answer (see above).
  void AdvanceTo(std::int64_t now_ns) override;
  SimLinkStats stats() const { return stats_; }

 private:
  SimClockSegment segment_;
  drivers::CountedTransport& transport_;
  std::atomic<bool> stop_alive_{false};
  std::thread alive_;  // bumps controller_alive while this process lives
  std::int64_t answer_timeout_ns_;
  std::uint32_t session_ = 0, request_ = 0;
  std::uint64_t tx_base_ = 0, rx_base_ = 0;
  SimLinkStats stats_;
};

// The camera in lockstep (see above). Both the source and the inner plant must outlive it.
class LockstepCamera final : public perception::CameraSource, public LockstepPlant {
 public:
  LockstepCamera(perception::ShmCameraSource& source, LockstepPlant& plant, VirtualClock& clock)
      : source_(source), plant_(plant), clock_(clock) {}

  // Cycle thread: the inner plant's period, then a hold when the wanted frame is in.
  void AdvanceTo(std::int64_t now_ns) override;
  // Perception thread.
  const std::string& name() const override { return source_.name(); }
  const models::CameraModel& camera() const override { return source_.camera(); }
  void Want(std::int64_t not_before_ns) override;
  bool Grab(perception::CameraFrame* frame) override;

 private:
  perception::ShmCameraSource& source_;
  LockstepPlant& plant_;
  VirtualClock& clock_;
  std::int64_t wanted_ns_ = -1;               // perception thread
  std::atomic<std::int64_t> pending_ns_{-1};  // the wanted moment not answered yet
  std::atomic<bool> ready_{false};            // a frame answers it; the clock is held
};

}  // namespace foresight::rt
