// The ViewUncertaintyFn of a trained model: renders a virtual view K times with MC dropout (one
// mask per pass, DropoutMode::FixedPass) through the trainer's ray renderer and averages, over
// the pixels whose opacity exceeds `min_opacity`,
//   U_ep = 1/(K−1) Σ_k ‖ĉ_k − ĉ‖²  and  U_al = mean_k u_al,k   (DESIGN.md §3.3).
// Views that see no plant pixel report 0 for both.
#pragma once

#include <cstdint>

#include "core/guidance/guidance.h"
#include "core/train/ray_renderer.h"

namespace plantnerf {
class ThreadPool;
}

namespace plantnerf::guidance {

// Options of the field-backed renderer.
struct FieldViewOptions {
  int mc_passes = 8;          // K dropout passes per view (≥ 2)
  float min_opacity = 0.5f;   // pixels with lower opacity (background) are ignored, in (0, 1]
  uint64_t seed = 0x67756964ULL;  // pass k uses DeriveSeed(seed, k)
  // Validates the options; writes what is wrong to `error`.
  bool IsValid(std::string* error) const;
};

// Builds the function. `model` (and its field) and `pool` must outlive it; calls are sequential.
ViewUncertaintyFn FieldViewUncertainty(const train::ModelView& model, const FieldViewOptions& options,
                                       ThreadPool* pool = nullptr);

// Per-pixel maps of one view (for region decomposition): u_al, u_ep and opacity, row-major.
struct ViewMaps {
  int width = 0, height = 0;
  std::vector<float> u_al, u_ep, opacity;
};
// Renders the maps of a view (same estimator as FieldViewUncertainty).
ViewMaps RenderUncertaintyMaps(const train::ModelView& model, const Camera& camera,
                               const Rigid3& cam_from_world, const FieldViewOptions& options,
                               ThreadPool* pool = nullptr);

}  // namespace plantnerf::guidance
