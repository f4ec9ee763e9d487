// The kernel parameters (kernels.h) of a DualHeadField, built on the host: shapes, level
// geometry, and per pass the annealing weights and dropout masks. Plain C++, compiled in every
// build, so the host-side test of the kernel arithmetic (tests/core/field/cuda_math_test.cc) runs
// without CUDA.
#pragma once

#include <cstdint>
#include <string>

#include "core/field/cuda/kernels.h"
#include "core/field/dual_head_field.h"

namespace plantnerf::cuda {

// True when `field` fits the kernels: a hash grid, SH directions, no skip layers, every layer
// ≤ kMaxWidth wide, ≤ kMaxHidden hidden layers per MLP; else false with the reason in `why`.
bool FitsKernels(const DualHeadField& field, std::string* why);

// Shapes and level geometry of `field` (FitsKernels must hold; InvariantError otherwise).
// Annealing weights and masks are left for SetPassParams.
FieldParams MakeFieldParams(DualHeadField& field);

// The per-pass part: the level weights of the current annealing and the masks of `dropout`;
// `trunk_pool` / `color_pool` are the (device or host) copies of the MLPs' mask pools.
void SetPassParams(DualHeadField& field, const DropoutMode& dropout, const uint64_t* trunk_pool,
                   const uint64_t* color_pool, FieldParams* params);

}  // namespace plantnerf::cuda
