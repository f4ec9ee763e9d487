// The ViewUncertaintyFn of a trained model: renders a virtual view K times with MC dropout (one
// mask per pass, DropoutMode::FixedPass) through the trainer's ray renderer and averages, over
// the pixels whose opacity exceeds `min_opacity`,
//   U_ep = 1/(3(K−1)) Σ_k ‖ĉ_k − ĉ‖² (per-channel variance, as β)  and  U_al = mean_k u_al,k.
// With a ViewCoverage it also reports the coverage angle of the view (mean over the same pixels
// of θ at the pass-mean surface point, view_coverage.h) and the fraction of those pixels no
// training camera sees. Views that see no plant pixel report 0 for all.
#pragma once

#include <cstdint>

#include "core/guidance/guidance.h"
#include "core/guidance/view_coverage.h"
#include "core/model/ray_renderer.h"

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

// Builds the function. `model` (and its field), `pool` and `coverage` must outlive it; calls are
// sequential. `coverage` null: the coverage angle is not measured (ViewUncertainty::coverage_deg
// stays < 0 and guidance ranks by MC U_ep).
ViewUncertaintyFn FieldViewUncertainty(const model::ModelView& model, const FieldViewOptions& options,
                                       ThreadPool* pool = nullptr, const ViewCoverage* coverage = nullptr);

// Per-pixel maps of one view (for region decomposition): u_al, u_ep, opacity, the surface
// distance along the unit ray (pass-mean composited depth / opacity; 0 where opacity is 0) and,
// with a ViewCoverage, θ in degrees (empty without), row-major.
struct ViewMaps {
  int width = 0, height = 0;
  std::vector<float> u_al, u_ep, opacity, distance, coverage_deg;
};
// Renders the maps of a view (same estimator as FieldViewUncertainty). θ is computed where the
// opacity is ≥ options.min_opacity (0 elsewhere) when `coverage` is given.
ViewMaps RenderUncertaintyMaps(const model::ModelView& model, const Camera& camera,
                               const Rigid3& cam_from_world, const FieldViewOptions& options,
                               ThreadPool* pool = nullptr, const ViewCoverage* coverage = nullptr);

}  // namespace plantnerf::guidance
