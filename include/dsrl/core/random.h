#pragma once
// The one random generator of dsrl. It is always passed explicitly (never global), so that a run is
// reproducible from its seed: same seed, same thread count, same binary -> the same numbers.
//
// xoshiro256++ (Blackman & Vigna) seeded through splitmix64; the normal sampler is Box-Muller with
// the spare value kept in the state, so that saving and restoring State resumes the exact stream.

#include <array>
#include <cstdint>
#include <limits>

namespace dsrl {

class Rng {
 public:
  using result_type = std::uint64_t;

  struct State {
    std::array<std::uint64_t, 4> words{};
    bool has_spare_normal = false;
    double spare_normal = 0.0;
    friend bool operator==(const State&, const State&) = default;
  };

  explicit Rng(std::uint64_t seed = 0) { reseed(seed); }

  void reseed(std::uint64_t seed);

  /// Next 64 random bits (UniformRandomBitGenerator, so std::shuffle accepts an Rng).
  std::uint64_t operator()() {
    auto& s = state_.words;
    const std::uint64_t result = rotl(s[0] + s[3], 23) + s[0];
    const std::uint64_t t = s[1] << 17;
    s[2] ^= s[0];
    s[3] ^= s[1];
    s[1] ^= s[2];
    s[0] ^= s[3];
    s[2] ^= t;
    s[3] = rotl(s[3], 45);
    return result;
  }
  static constexpr std::uint64_t min() { return 0; }
  static constexpr std::uint64_t max() { return std::numeric_limits<std::uint64_t>::max(); }

  /// Uniform in [0, 1) with 53 random bits.
  double uniform() { return static_cast<double>((*this)() >> 11) * 0x1.0p-53; }
  /// Uniform in [low, high); low == high returns low.
  double uniform(double low, double high) { return low + (high - low) * uniform(); }
  /// Uniform integer in [0, n); n must be > 0 (Lemire's nearly divisionless method).
  std::uint64_t uniform_index(std::uint64_t n);
  /// Standard normal.
  double normal();

  /// A generator for a sub-stream (a worker, an environment) that does not overlap this one's
  /// use in practice; advances this generator by one draw.
  Rng split() { return Rng((*this)() ^ 0x9E3779B97F4A7C15ULL); }

  const State& state() const { return state_; }
  void set_state(const State& state) { state_ = state; }

 private:
  static std::uint64_t rotl(std::uint64_t x, int k) { return (x << k) | (x >> (64 - k)); }
  State state_;
};

}  // namespace dsrl
