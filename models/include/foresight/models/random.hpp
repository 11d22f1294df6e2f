// Counter-based random numbers: every draw is a pure function of (key, counter), so results never
// depend on thread scheduling or call order. SplitMix64 finaliser as the mixing function.
#pragma once

#include <cmath>
#include <cstdint>
#include <numbers>

namespace foresight::models {

constexpr std::uint64_t Mix64(std::uint64_t z) {
  z += 0x9e3779b97f4a7c15ULL;
  z = (z ^ (z >> 30)) * 0xbf58476d1ce4e5b9ULL;
  z = (z ^ (z >> 27)) * 0x94d049bb133111ebULL;
  return z ^ (z >> 31);
}

// Hash of several keys (seed, stream, index, purpose ...) into one 64-bit key.
constexpr std::uint64_t HashKeys(std::uint64_t a, std::uint64_t b, std::uint64_t c = 0, std::uint64_t d = 0) {
  return Mix64(Mix64(Mix64(Mix64(a) ^ b) ^ c) ^ d);
}

// A stream of draws from one key: draw i is Mix64(key + i * golden). Copyable, no state but a
// counter; deterministic on every platform.
class RandomStream {
 public:
  explicit constexpr RandomStream(std::uint64_t key) : key_(key) {}

  constexpr std::uint64_t NextU64() { return Mix64(key_ ^ (0xd1b54a32d192ed03ULL * ++counter_)); }
  // Uniform in [0, 1).
  double Uniform() { return static_cast<double>(NextU64() >> 11) * 0x1.0p-53; }
  double Uniform(double lo, double hi) { return lo + (hi - lo) * Uniform(); }
  // Standard normal by Box-Muller (one value per call; the pair's second half is dropped so each
  // call consumes exactly two draws).
  double Normal() {
    const double u1 = 1.0 - Uniform();  // (0, 1]
    const double u2 = Uniform();
    return std::sqrt(-2.0 * std::log(u1)) * std::cos(2.0 * std::numbers::pi * u2);
  }
  // Uniform integer in [0, n).
  std::uint64_t Below(std::uint64_t n) { return n == 0 ? 0 : NextU64() % n; }

 private:
  std::uint64_t key_;
  std::uint64_t counter_ = 0;
};

}  // namespace foresight::models
