// Small-matrix kernels for the hash-grid field's MLPs (every width ≤ 64): row-major GEMMs with
// the weights kept in registers/L1, hand-written for AVX-512 (masked tails, so any width 1…64).
// Summation order is fixed (k ascending, rows ascending), so results are deterministic and
// independent of buffer alignment. Built without AVX-512 they are unavailable (Available() false)
// and Mlp uses Eigen.
#pragma once

#include <cstdint>

namespace plantnerf::mlp_kernels {

// True when the kernels were compiled in (AVX-512F).
bool Available();

// Y (m×N) = X (m×K) · W (K×N), row-major; N ≤ 64, any K.
void MatMul(const float* x, int64_t m, int k, const float* w, int n, float* y);

// What a hidden layer does after its product, fused into the store: y = max(x·w + bias, 0),
// then, when `row_bits` is set, times `scale` where bit j of *row_bits[r] is set and 0 where it
// is not (inverted dropout with a 64-bit mask word per row; N ≤ 64). Same operations, same bits
// as the separate passes in Mlp.
// For the backward instead (bias null): `gate` (m × N, a hidden layer's forward output) turns
// the product into dL/d(pre-activation): y = gate > 0 ? y · scale : 0.
struct HiddenEpilogue {
  const float* bias = nullptr;               // N floats
  const uint64_t* const* row_bits = nullptr; // m pointers to a mask word, or null: no dropout
  float scale = 1.0f;                        // 1 / (1 − p)
  const float* gate = nullptr;               // backward: m × N activations, or null
};

// Y (m×N) = epilogue(X (m×K) · W (K×N)), row-major; N ≤ 64, any K.
void MatMulHidden(const float* x, int64_t m, int k, const float* w, int n,
                  const HiddenEpilogue& epilogue, float* y);

// G (K×N) += Xᵀ · D with X (m×K), D (m×N), row-major; N ≤ 64, any K.
void AddTransposedProduct(const float* x, int64_t m, int k, const float* d, int n, float* g);

}  // namespace plantnerf::mlp_kernels
