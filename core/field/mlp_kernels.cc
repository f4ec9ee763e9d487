#include "core/field/mlp_kernels.h"

#if defined(__AVX512F__)
#include <immintrin.h>
#endif

#include <algorithm>

#include "core/util/check.h"

namespace plantnerf::mlp_kernels {

#if defined(__AVX512F__)

namespace {

inline __mmask16 TailMask(int n, int v) {
  const int left = n - 16 * v;
  return left >= 16 ? __mmask16(0xFFFF) : __mmask16((1u << left) - 1u);
}

// R rows × NV vectors of 16 outputs per block; `ep` (may be null) is applied before the store,
// with rows row0… of its masks.
template <int NV, int R>
inline void MatMulBlock(const float* x, int k, const float* w, int n, const __mmask16* mask,
                        const HiddenEpilogue* ep, int64_t row0, float* y) {
  __m512 acc[R][NV];
  #pragma GCC unroll 16
  for (int r = 0; r < R; ++r)
    #pragma GCC unroll 16
    for (int v = 0; v < NV; ++v) acc[r][v] = _mm512_setzero_ps();
  for (int kk = 0; kk < k; ++kk) {
    __m512 wv[NV];
    #pragma GCC unroll 16
    for (int v = 0; v < NV; ++v) wv[v] = _mm512_maskz_loadu_ps(mask[v], w + kk * n + 16 * v);
    #pragma GCC unroll 16
    for (int r = 0; r < R; ++r) {
      const __m512 xb = _mm512_set1_ps(x[r * k + kk]);
      #pragma GCC unroll 16
      for (int v = 0; v < NV; ++v) acc[r][v] = _mm512_fmadd_ps(xb, wv[v], acc[r][v]);
    }
  }
  if (ep != nullptr && ep->gate != nullptr) {
    const __m512 zero = _mm512_setzero_ps(), scale = _mm512_set1_ps(ep->scale);
    #pragma GCC unroll 16
    for (int r = 0; r < R; ++r)
      #pragma GCC unroll 16
      for (int v = 0; v < NV; ++v) {
        const __m512 h = _mm512_maskz_loadu_ps(mask[v], ep->gate + (row0 + r) * n + 16 * v);
        const __mmask16 active = _mm512_cmp_ps_mask(h, zero, _CMP_GT_OQ);
        acc[r][v] = _mm512_maskz_mul_ps(active, acc[r][v], scale);
      }
  } else if (ep != nullptr) {
    const __m512 zero = _mm512_setzero_ps(), scale = _mm512_set1_ps(ep->scale);
    #pragma GCC unroll 16
    for (int v = 0; v < NV; ++v) {
      const __m512 b = _mm512_maskz_loadu_ps(mask[v], ep->bias + 16 * v);
      #pragma GCC unroll 16
      for (int r = 0; r < R; ++r) {
        // max(0, a) keeps a NaN like std::max(a, 0.0f) does.
        acc[r][v] = _mm512_max_ps(zero, _mm512_add_ps(acc[r][v], b));
        if (ep->row_bits != nullptr) {
          const __mmask16 keep = static_cast<__mmask16>(*ep->row_bits[row0 + r] >> (16 * v));
          acc[r][v] = _mm512_mul_ps(acc[r][v], _mm512_maskz_mov_ps(keep, scale));
        }
      }
    }
  }
  #pragma GCC unroll 16
  for (int r = 0; r < R; ++r)
    #pragma GCC unroll 16
    for (int v = 0; v < NV; ++v) _mm512_mask_storeu_ps(y + r * n + 16 * v, mask[v], acc[r][v]);
}

template <int NV>
void MatMulNV(const float* x, int64_t m, int k, const float* w, int n, const HiddenEpilogue* ep,
              float* y) {
  constexpr int R = NV >= 3 ? 6 : (NV == 2 ? 8 : 12);
  __mmask16 mask[NV];
  #pragma GCC unroll 16
  for (int v = 0; v < NV; ++v) mask[v] = TailMask(n, v);
  int64_t r = 0;
  for (; r + R <= m; r += R) MatMulBlock<NV, R>(x + r * k, k, w, n, mask, ep, r, y + r * n);
  for (; r < m; ++r) MatMulBlock<NV, 1>(x + r * k, k, w, n, mask, ep, r, y + r * n);
}

void MatMulAny(const float* x, int64_t m, int k, const float* w, int n, const HiddenEpilogue* ep,
               float* y) {
  THROW_CHECK(n >= 1 && n <= 64 && k >= 1);
  switch ((n + 15) / 16) {
    case 1: MatMulNV<1>(x, m, k, w, n, ep, y); break;
    case 2: MatMulNV<2>(x, m, k, w, n, ep, y); break;
    case 3: MatMulNV<3>(x, m, k, w, n, ep, y); break;
    default: MatMulNV<4>(x, m, k, w, n, ep, y); break;
  }
}

// KB rows of G × NV vectors, summed over all m rows of X and D.
template <int NV, int KB>
inline void AtBBlock(const float* x, int64_t m, int k, int k0, const float* d, int n,
                     const __mmask16* mask, float* g) {
  __m512 acc[KB][NV];
  #pragma GCC unroll 16
  for (int a = 0; a < KB; ++a)
    #pragma GCC unroll 16
    for (int v = 0; v < NV; ++v) acc[a][v] = _mm512_setzero_ps();
  for (int64_t r = 0; r < m; ++r) {
    __m512 dv[NV];
    #pragma GCC unroll 16
    for (int v = 0; v < NV; ++v) dv[v] = _mm512_maskz_loadu_ps(mask[v], d + r * n + 16 * v);
    const float* xr = x + r * k + k0;
    #pragma GCC unroll 16
    for (int a = 0; a < KB; ++a) {
      const __m512 xb = _mm512_set1_ps(xr[a]);
      #pragma GCC unroll 16
      for (int v = 0; v < NV; ++v) acc[a][v] = _mm512_fmadd_ps(xb, dv[v], acc[a][v]);
    }
  }
  #pragma GCC unroll 16
  for (int a = 0; a < KB; ++a) {
    float* gr = g + static_cast<int64_t>(k0 + a) * n;
    #pragma GCC unroll 16
    for (int v = 0; v < NV; ++v) {
      const __m512 old = _mm512_maskz_loadu_ps(mask[v], gr + 16 * v);
      _mm512_mask_storeu_ps(gr + 16 * v, mask[v], _mm512_add_ps(old, acc[a][v]));
    }
  }
}

// Narrow D (n ≤ 4, e.g. the colour output): vectorise over k instead. G[k][j] += Σ_r X[r][k]·D[r][j]
// with NK vectors of 16 k's per block and the n columns of D broadcast.
template <int NK, int NJ>
void AtBNarrow(const float* x, int64_t m, int k, int k0, const float* d, float* g) {
  __mmask16 mask[NK];
#pragma GCC unroll 16
  for (int v = 0; v < NK; ++v) mask[v] = TailMask(k - k0, v);
  __m512 acc[NJ][NK];
#pragma GCC unroll 16
  for (int j = 0; j < NJ; ++j)
#pragma GCC unroll 16
    for (int v = 0; v < NK; ++v) acc[j][v] = _mm512_setzero_ps();
  for (int64_t r = 0; r < m; ++r) {
    __m512 xv[NK];
#pragma GCC unroll 16
    for (int v = 0; v < NK; ++v) xv[v] = _mm512_maskz_loadu_ps(mask[v], x + r * k + k0 + 16 * v);
#pragma GCC unroll 16
    for (int j = 0; j < NJ; ++j) {
      const __m512 db = _mm512_set1_ps(d[r * NJ + j]);
#pragma GCC unroll 16
      for (int v = 0; v < NK; ++v) acc[j][v] = _mm512_fmadd_ps(db, xv[v], acc[j][v]);
    }
  }
  alignas(64) float tmp[NJ][16 * NK];
#pragma GCC unroll 16
  for (int j = 0; j < NJ; ++j)
#pragma GCC unroll 16
    for (int v = 0; v < NK; ++v) _mm512_store_ps(&tmp[j][16 * v], acc[j][v]);
  const int kk = std::min(k - k0, 16 * NK);
  for (int a = 0; a < kk; ++a)
    for (int j = 0; j < NJ; ++j) g[static_cast<int64_t>(k0 + a) * NJ + j] += tmp[j][a];
}

template <int NJ>
void AtBNarrowAll(const float* x, int64_t m, int k, const float* d, float* g) {
  for (int k0 = 0; k0 < k; k0 += 64) AtBNarrow<4, NJ>(x, m, k, k0, d, g);
}

template <int NV>
void AtBNV(const float* x, int64_t m, int k, const float* d, int n, float* g) {
  constexpr int KB = NV >= 3 ? 4 : (NV == 2 ? 8 : 16);
  __mmask16 mask[NV];
  #pragma GCC unroll 16
  for (int v = 0; v < NV; ++v) mask[v] = TailMask(n, v);
  int k0 = 0;
  for (; k0 + KB <= k; k0 += KB) AtBBlock<NV, KB>(x, m, k, k0, d, n, mask, g);
  for (; k0 < k; ++k0) AtBBlock<NV, 1>(x, m, k, k0, d, n, mask, g);
}

}  // namespace

bool Available() { return true; }

void MatMul(const float* x, int64_t m, int k, const float* w, int n, float* y) {
  MatMulAny(x, m, k, w, n, nullptr, y);
}

void MatMulHidden(const float* x, int64_t m, int k, const float* w, int n,
                  const HiddenEpilogue& epilogue, float* y) {
  MatMulAny(x, m, k, w, n, &epilogue, y);
}

void AddTransposedProduct(const float* x, int64_t m, int k, const float* d, int n, float* g) {
  THROW_CHECK(n >= 1 && n <= 64 && k >= 1);
  switch (n) {  // narrow D: vectorise over k
    case 1: AtBNarrowAll<1>(x, m, k, d, g); return;
    case 2: AtBNarrowAll<2>(x, m, k, d, g); return;
    case 3: AtBNarrowAll<3>(x, m, k, d, g); return;
    case 4: AtBNarrowAll<4>(x, m, k, d, g); return;
    default: break;
  }
  switch ((n + 15) / 16) {
    case 1: AtBNV<1>(x, m, k, d, n, g); break;
    case 2: AtBNV<2>(x, m, k, d, n, g); break;
    case 3: AtBNV<3>(x, m, k, d, n, g); break;
    default: AtBNV<4>(x, m, k, d, n, g); break;
  }
}

#else  // no AVX-512: Mlp keeps Eigen

bool Available() { return false; }
void MatMul(const float*, int64_t, int, const float*, int, float*) {
  THROW_CHECK_MSG(false, "mlp_kernels built without AVX-512");
}
void MatMulHidden(const float*, int64_t, int, const float*, int, const HiddenEpilogue&, float*) {
  THROW_CHECK_MSG(false, "mlp_kernels built without AVX-512");
}
void AddTransposedProduct(const float*, int64_t, int, const float*, int, float*) {
  THROW_CHECK_MSG(false, "mlp_kernels built without AVX-512");
}

#endif

}  // namespace plantnerf::mlp_kernels
