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

// G (K×N) += Xᵀ · D with X (m×K), D (m×N), row-major; N ≤ 64, any K.
void AddTransposedProduct(const float* x, int64_t m, int k, const float* d, int n, float* g);

}  // namespace plantnerf::mlp_kernels
