// Small numeric helpers shared by the dual-head field's training path and its multi-pass
// inference path, so both compute exactly the same numbers.
#pragma once

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <functional>

#include "core/util/threads.h"

namespace plantnerf::field_math {

// Samples per chunk processed by one thread at a time (fits L2 for the fast preset).
inline constexpr int64_t kChunk = 512;

// softplus(x) = log(1 + eˣ), exact to float for x > 20.
inline float Softplus(float x) { return x > 20.0f ? x : std::log1p(std::exp(x)); }
// The logistic function.
inline float Sigmoid(float x) { return 1.0f / (1.0f + std::exp(-x)); }
// trunc_exp clamps its argument here (e^15 ≈ 3.3e6) so σ stays finite.
inline constexpr float kTruncExpMax = 15.0f;

// Runs fn(begin, end, thread) over [0, n) with the pool, or inline. Thread ranges are whole
// chunks of kChunk samples, so every chunk (and so every output) is the same for any thread count.
inline void Parallel(ThreadPool* pool, int64_t n,
                     const std::function<void(int64_t, int64_t, int)>& fn) {
  const int64_t chunks = (n + kChunk - 1) / kChunk;
  if (pool == nullptr || pool->num_threads() == 1 || chunks < 2) {
    fn(0, n, 0);
  } else {
    pool->ParallelFor(0, chunks, [&](int64_t cb, int64_t ce, int thread) {
      fn(cb * kChunk, std::min(n, ce * kChunk), thread);
    });
  }
}

// Unit direction, or +z for zero / non-finite input (so the colour branch never sees NaN).
inline void SafeDirection(const float* d, float* out) {
  const double n2 = double(d[0]) * d[0] + double(d[1]) * d[1] + double(d[2]) * d[2];
  if (!(n2 > 1e-30 && n2 < 1e300)) {
    out[0] = out[1] = 0.0f;
    out[2] = 1.0f;
    return;
  }
  const double inv = 1.0 / std::sqrt(n2);
  for (int a = 0; a < 3; ++a) out[a] = static_cast<float>(d[a] * inv);
}

}  // namespace plantnerf::field_math
