// Seeded random numbers that are identical on every platform and standard library: the trainer,
// the synth plants and the tests must reproduce bit for bit from a seed. (std::*_distribution is
// implementation-defined, so we implement the few distributions we need.)
#pragma once

#include <cstdint>
#include <limits>

namespace plantnerf {

// PCG32 (O'Neill 2014, XSH-RR variant): 64-bit state, 32-bit output, independent streams.
class Rng {
 public:
  // Default seed, used when a stage's options leave the seed unset.
  static constexpr uint64_t kDefaultSeed = 0x5eed5eedULL;

  // `stream` selects one of 2^63 independent sequences for the same seed (e.g. one per thread).
  explicit Rng(uint64_t seed = kDefaultSeed, uint64_t stream = 0);

  // Uniform 32-bit integer.
  uint32_t NextU32();
  // Uniform 64-bit integer.
  uint64_t NextU64();
  // Uniform in [0, 1) with 24 random bits (every float value reachable is equally spaced).
  float Uniform();
  // Uniform in [0, 1) with 53 random bits.
  double UniformDouble();
  // Uniform in [lo, hi).
  double Uniform(double lo, double hi);
  // Uniform integer in [0, n), unbiased (Lemire's method). n must be > 0.
  uint32_t UniformInt(uint32_t n);
  // Standard normal N(0, 1) by the Box–Muller transform (caches the second value).
  double Normal();
  // N(mean, stddev^2).
  double Normal(double mean, double stddev) { return mean + stddev * Normal(); }
  // True with probability p.
  bool Bernoulli(double p) { return UniformDouble() < p; }

  // A new generator whose sequence is independent of this one's (derived from the next outputs).
  Rng Fork();

  // Full state, for checkpoints that must resume bit-exactly.
  struct State {
    uint64_t state = 0;
    uint64_t inc = 0;
    double cached_normal = 0.0;
    bool has_cached_normal = false;
  };
  // Returns the full state.
  State GetState() const;
  // Restores a state returned by GetState().
  void SetState(const State& s);

  // For use with <algorithm> (std::shuffle): UniformRandomBitGenerator interface.
  using result_type = uint32_t;
  static constexpr result_type min() { return 0; }
  static constexpr result_type max() { return std::numeric_limits<uint32_t>::max(); }
  result_type operator()() { return NextU32(); }

 private:
  uint64_t state_ = 0;
  uint64_t inc_ = 0;
  double cached_normal_ = 0.0;
  bool has_cached_normal_ = false;
};

// SplitMix64 finaliser: a good 64-bit hash, used to derive seeds (e.g. per plant, per view).
uint64_t HashSeed(uint64_t x);
// Combines a seed with an index: HashSeed(seed ^ HashSeed(index)).
uint64_t DeriveSeed(uint64_t seed, uint64_t index);

}  // namespace plantnerf
