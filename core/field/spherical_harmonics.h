// The four-band real spherical-harmonics basis of one direction (16 values), written once for the
// CPU field (encoding.cc, a loop over samples) and the CUDA kernels (cuda/field_math.h), so the
// two backends use the same constants and the same order of operations.
#pragma once

#ifdef __CUDACC__
#define PLANTNERF_HOST_DEVICE __host__ __device__
#else
#define PLANTNERF_HOST_DEVICE
#endif

namespace plantnerf {

// Writes the 16 real SH of degree ≤ 3 (bands 0–3, instant-ngp's order and signs) of the unit
// direction `dir` = (x, y, z) to o[0..15].
PLANTNERF_HOST_DEVICE inline void SphericalHarmonics16Of(const float* dir, float* o) {
  const float x = dir[0], y = dir[1], z = dir[2];
  const float xy = x * y, xz = x * z, yz = y * z, x2 = x * x, y2 = y * y, z2 = z * z;
  o[0] = 0.28209479177387814f;
  o[1] = -0.48860251190291987f * y;
  o[2] = 0.48860251190291987f * z;
  o[3] = -0.48860251190291987f * x;
  o[4] = 1.0925484305920792f * xy;
  o[5] = -1.0925484305920792f * yz;
  o[6] = 0.94617469575755997f * z2 - 0.31539156525251999f;
  o[7] = -1.0925484305920792f * xz;
  o[8] = 0.54627421529603959f * x2 - 0.54627421529603959f * y2;
  o[9] = 0.59004358992664352f * y * (-3.0f * x2 + y2);
  o[10] = 2.8906114426405538f * xy * z;
  o[11] = 0.45704579946446572f * y * (1.0f - 5.0f * z2);
  o[12] = 0.3731763325901154f * z * (5.0f * z2 - 3.0f);
  o[13] = 0.45704579946446572f * x * (1.0f - 5.0f * z2);
  o[14] = 1.4453057213202769f * z * (x2 - y2);
  o[15] = 0.59004358992664352f * x * (-x2 + 3.0f * y2);
}

}  // namespace plantnerf
