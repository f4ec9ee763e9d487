// K-pass MC-Dropout inference of per-ray uncertainty (paper §3.4.2–3.4.3).
//
// Pass k (k = 0 … K−1) renders every ray with ONE dropout mask for the whole render,
// DropoutMode::FixedPass(DeriveSeed(seed, k)): a sampled network in Gal's sense. Per ray:
//   ĉ       = 1/K Σ_k ĉ_k                               (mean colour)
//   U_ep    = 1/(3(K−1)) Σ_k ‖ĉ_k − ĉ‖²                  (paper Eq. 2 divided by the 3 channels: the
//                                                       mean over RGB of the per-channel sample
//                                                       variances, colour units² PER CHANNEL, the
//                                                       same convention as β and U_al)
//   U_al    = 1/K Σ_k Σ_i w_i β_i (+ β_min)              (paper Eq. 3: composited β, mean over passes;
//                                                       per channel, see core/train/losses.h)
//   U_total = U_ep + U_al                                (computed as the float sum of the two maps,
//                                                       so U_total == U_ep + U_al exactly)
//   depth, opacity = mean over passes (dropout also acts on the density trunk, so they vary).
// The variance is accumulated with Welford's algorithm in double precision (no cancellation
// when ĉ_k are nearly equal); U_ep is exactly 0 when every pass gives the same colour (p = 0).
//
// Speed: rays are rendered in tiles. For a DualHeadField with occupancy-guided marching (fast and
// balanced presets) the work that does not depend on the mask is done ONCE per tile and shared
// by the K passes: ray marching (samples depend only on the occupancy grid), the position
// encoding (hash grid or frequency) and the direction encoding. Each pass then runs only the
// trunk and colour MLPs (dropout sits after every hidden layer of BOTH MLPs, density included, so
// the trunk cannot be shared) and compositing. Any other field or the hierarchical sampler goes
// through model::RenderRays K times (the generic path). Both paths give the same numbers up to
// float rounding (a test checks it); see docs/performance.md "MC-Dropout uncertainty" for timings.
#pragma once

#include <cstdint>
#include <string>
#include <vector>

#include "core/model/ray_renderer.h"
#include "core/util/json.h"

namespace plantnerf {
class ThreadPool;
}

namespace plantnerf::uncertainty {

// Default number of MC-Dropout passes (paper §3.4.2).
inline constexpr int kDefaultPasses = 20;

// Options of MC-Dropout inference.
struct McDropoutOptions {
  int passes = kDefaultPasses;      // K ≥ 2 stochastic passes (U_ep needs K − 1 ≥ 1)
  uint64_t seed = 0x4d43445250ULL;  // pass k draws its mask from DeriveSeed(seed, k)
  int64_t tile_rays = 1024;         // rays rendered together (memory ∝ tile × samples per ray)
  bool share_encoding = true;       // use the shared-encoding path when the model allows it

  // Checks passes in [2, 10000] and tile_rays in [1, 1 << 22]; writes what is wrong to `error`.
  bool IsValid(std::string* error) const;
  // The options as JSON (for maps/uncertainty.json).
  Json ToJson() const;
};

// Per-ray results of MC-Dropout inference (flat arrays, n rays).
struct UncertaintyRays {
  std::vector<float> rgb;      // n×3: mean colour ĉ over the passes
  std::vector<float> u_al;     // n: mean composited β (+ β_min), colour units² per channel
  std::vector<float> u_ep;     // n: 1/(3(K−1)) Σ‖ĉ_k − ĉ‖², colour units² per channel
  std::vector<float> u_total;  // n: u_ep + u_al
  std::vector<float> depth;    // n: mean Σ w_i t_i in world units (not divided by opacity)
  std::vector<float> opacity;  // n: mean Σ w_i

  // Sizes every array for n rays.
  void Resize(int64_t n);
  // Number of rays.
  int64_t size() const { return static_cast<int64_t>(u_al.size()); }
};

// What an MC-Dropout render did.
struct McDropoutSummary {
  int passes = 0;                // K
  double dropout_p = 0.0;        // the field's dropout probability
  int64_t rays = 0;              // rays rendered
  int64_t samples = 0;           // field samples per pass (summed over tiles, one pass)
  bool shared_encoding = false;  // true: the shared-encoding path ran
  double seconds = 0.0;          // wall time
  std::string message;           // one line for logs and the CLI
  // JSON object with every field.
  Json ToJson() const;
};

// Renders n world rays with K MC-Dropout passes (see the file comment). `pool` may be null
// (the calling thread only); the field's own pool is used by the generic path. The result is
// deterministic for a fixed seed, K, tile size and thread count. Throws UserError for invalid
// options (e.g. K < 2: "MC-Dropout needs at least 2 passes").
McDropoutSummary RenderUncertainty(const model::ModelView& model, const float* origins_in_world,
                                   const float* directions_in_world, int64_t n,
                                   const McDropoutOptions& options, UncertaintyRays* out,
                                   ThreadPool* pool = nullptr);

// True when RenderUncertainty can share marching and encodings between passes for this model
// (a field with a MultiPassEvaluator, e.g. DualHeadField, in "march" sampling mode).
bool CanShareEncoding(const model::ModelView& model);

}  // namespace plantnerf::uncertainty
