#include "core/conformal/interval.h"

#if defined(__AVX__)
#include <immintrin.h>
#endif

#include <algorithm>
#include <cmath>
#include <limits>

#include "core/util/check.h"
#include "core/util/threads.h"

namespace plantnerf::conformal {

double HalfWidth(double q, double u, double epsilon) {
  if (std::isinf(q) && q > 0) return std::numeric_limits<double>::infinity();
  return q * std::sqrt(std::max(u, 0.0) + epsilon);
}

namespace {

// q·sqrt(max(u, 0) + ε) with IEEE sqrt in both the SIMD and the scalar path, so the result does
// not depend on how the map is split over threads. NaN propagates (0 > NaN is false).
inline float HalfWidthOne(float u, float q, float epsilon) {
  return q * std::sqrt((0.0f > u ? 0.0f : u) + epsilon);
}

void FillRange(const float* u, float q, float epsilon, float* out, int64_t count) {
  int64_t i = 0;
#if defined(__AVX__)
  const __m256 vq = _mm256_set1_ps(q);
  const __m256 ve = _mm256_set1_ps(epsilon);
  const __m256 vz = _mm256_setzero_ps();
  for (; i + 8 <= count; i += 8) {
    // max_ps(0, u) returns u when u is NaN, as HalfWidthOne does.
    const __m256 v = _mm256_add_ps(_mm256_max_ps(vz, _mm256_loadu_ps(u + i)), ve);
    _mm256_storeu_ps(out + i, _mm256_mul_ps(vq, _mm256_sqrt_ps(v)));
  }
#endif
  for (; i < count; ++i) out[i] = HalfWidthOne(u[i], q, epsilon);
}

}  // namespace

void FillHalfWidthMap(std::span<const float> u, double q, double epsilon,
                      std::span<float> half_width, ThreadPool* pool) {
  THROW_CHECK_EQ(u.size(), half_width.size());
  THROW_CHECK_GT(epsilon, 0.0);
  const int64_t n = static_cast<int64_t>(u.size());
  if (std::isinf(q) && q > 0) {
    std::fill(half_width.begin(), half_width.end(), std::numeric_limits<float>::infinity());
    return;
  }
  const float qf = static_cast<float>(q);
  const float ef = static_cast<float>(epsilon);
  // Below ~64k entries a thread hand-off costs more than it saves.
  if (pool == nullptr || pool->num_threads() <= 1 || n < (1 << 16)) {
    FillRange(u.data(), qf, ef, half_width.data(), n);
    return;
  }
  pool->ParallelFor(0, n, [&](int64_t begin, int64_t end, int) {
    FillRange(u.data() + begin, qf, ef, half_width.data() + begin, end - begin);
  });
}

bool InInterval(const float* pred_rgb, const float* true_rgb, double u, double q, double epsilon) {
  double sum = 0.0;
  for (int c = 0; c < 3; ++c) {
    const double d = static_cast<double>(pred_rgb[c]) - static_cast<double>(true_rgb[c]);
    sum += d * d;
  }
  return std::sqrt(sum) <= HalfWidth(q, u, epsilon);
}

}  // namespace plantnerf::conformal
