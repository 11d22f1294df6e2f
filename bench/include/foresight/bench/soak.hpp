// foresight bench soak: many episodes in lockstep through the controller — random packed scenes,
// one random fault of the fault campaign in most — with the simulator (bench/hil_simulator.hpp)
// on a thread of this process over CAN over UDP on loopback, exactly as sim-hil and
// `run --lockstep` meet. It measures what a long deployment would show: crashes, resident memory
// growing after warm-up (RSS sampled every sample_every episodes), and, on an ASan+LSan build,
// leaks. Throughput and outcome counts are reported, not judged.
#pragma once

#include <cstdint>
#include <filesystem>
#include <functional>
#include <map>
#include <string>
#include <vector>

namespace foresight::bench {

struct SoakOptions {
  int episodes = 1000;
  std::uint64_t seed = 1;              // scene seeds, fault draws and planner seeds follow from it
  std::int64_t iterations = 60;        // per decision (an iteration budget: reproducible, machine-independent)
  double fault_probability = 0.75;     // an episode draws one fault with this probability
  int sample_every = 100;              // RSS sampled after every this many episodes
  int warmup_episodes = 100;           // growth is counted from the sample here
  std::uint16_t port_base = 26000;     // two UDP ports from here
  std::filesystem::path sim_config;    // config/sim.yaml
  std::filesystem::path robot_config;  // config/robot.yaml
};

struct SoakEpisode {
  int index = 0;
  std::uint64_t scene_seed = 0;
  int objects = 0;
  std::string fault;  // "" or the sim-hil / run --fault text injected
  bool retrieved = false;
  std::string reason;  // the mission's
  int actions = 0;
  double wall_s = 0.0;
};

struct RssSample {
  int episodes_done = 0;
  std::int64_t rss_kib = 0;
  std::int64_t heap_in_use_kib = 0;  // malloc's bytes handed out (all arenas, mmapped included)
};

struct SoakReport {
  int episodes = 0, retrieved = 0, with_fault = 0;
  std::map<std::string, int> reasons;  // mission end reason (prefix before ':') -> episodes
  std::vector<RssSample> rss;
  std::int64_t rss_growth_after_warmup_kib = 0;   // last sample minus the warm-up sample
  std::int64_t heap_growth_after_warmup_kib = 0;  // the same for the heap in use: growth here is
                                                  // memory held, growth of RSS alone is fragmentation
  // Median of the per-episode samples over the last sample_every episodes minus the median over
  // the first sample_every after the warm-up, under the deployed malloc policy
  // (rt::KeepFreedMemoryInProcess): one sample taken as an episode's transient buffers are in use
  // says less than a window's median. This is what is judged.
  std::int64_t rss_median_growth_kib = 0;
  std::int64_t heap_median_growth_kib = 0;
  double wall_s = 0.0;
  std::vector<std::string> warnings;  // malloc settings of the deployed policy refused (ASan's allocator)
};

// The fault of one episode, drawn from the campaign's kinds (times on the controller's clock,
// 0.5-10 s; durations 0.2-3 s; drive faults on an arm axis). "" when the draw gives none.
// `controller_side` tells whether it is one the controller's transport injects (bus_off, tx_full).
std::string DrawSoakFault(std::uint64_t seed, int episode, double probability, bool* controller_side);

// Resident set size of this process (from /proc/self/statm), KiB.
std::int64_t ResidentKib();

// Bytes malloc has handed out and not had back, over all arenas (mallinfo2; under ASan or TSan
// their allocator's count), KiB.
std::int64_t HeapInUseKib();

// Runs the episodes, first applying the deployed malloc policy (rt::KeepFreedMemoryInProcess)
// to this process; `on_episode` sees each as it ends. Throws std::runtime_error when the
// configuration cannot be read or a link cannot be opened (an episode's own failure is counted).
SoakReport RunSoak(const SoakOptions& options, const std::function<void(const SoakEpisode&)>& on_episode);

}  // namespace foresight::bench
