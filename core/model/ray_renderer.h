// Renders batches of world rays with a trained field (sampling → field → compositing). Both
// presets go through here (the training step in core/train/train_step.h builds on the same
// helpers):
//  * "march" (fast, balanced): occupancy-guided marching with a fixed step (core/volume);
//  * "hierarchical" (paper): 64 stratified coarse samples through the coarse field, 128
//    importance samples from the coarse weights, the union through the fine field (NeRF §5.2).
#pragma once

#include <cstdint>
#include <string>
#include <vector>

#include "core/field/field.h"
#include "core/field/occupancy_grid.h"
#include "core/volume/compositing.h"
#include "core/volume/sampling.h"
#include "core/util/json.h"
#include "core/util/threads.h"

namespace plantnerf::model {

// How rays are sampled (the "sampling" section of a preset).
struct SamplingOptions {
  std::string mode = "march";  // "march" (occupancy-guided) or "hierarchical" (coarse → fine)
  MarchOptions march;          // march mode: step, cone angle, per-ray cap
  int coarse_samples = 64;     // hierarchical: stratified samples through the coarse field
  int fine_samples = 128;      // hierarchical: importance samples (the fine field sees both)

  // True for the hierarchical mode.
  bool Hierarchical() const { return mode == "hierarchical"; }
  // Checks the mode and the counts (and the march options).
  bool IsValid(std::string* error) const;
  // JSON round trip ("step_size", "cone_angle", "max_step_size", "max_samples_per_ray",
  // "coarse_samples", "fine_samples", "mode"); unknown keys are UserErrors naming `context`.
  Json ToJson() const;
  static SamplingOptions FromJson(const Json& j, const std::string& context);
};

// What a model is made of, for rendering: non-owning pointers.
struct ModelView {
  Field* field = nullptr;                 // the (fine) field
  Field* coarse_field = nullptr;          // hierarchical mode only
  const OccupancyGrid* grid = nullptr;    // march mode (null: every cell occupied)
  SceneBox box;                           // world ↔ unit box
  SamplingOptions sampling;               // how to sample
  float beta_min = 1e-3f;                 // compositing floor of u_al (the field's β_min)
  float background[3] = {0, 0, 0};        // colour behind the scene
  // Per-ray colours behind the scene (n×3, aligned with the rays of the call), overriding
  // `background`; null: `background` for every ray. RenderRays offsets it per chunk.
  const float* background_per_ray = nullptr;
};

// Per-ray render results.
struct RenderResult {
  std::vector<float> rgb;      // n×3
  std::vector<float> u_al;     // n: composited β (+ β_min)
  std::vector<float> depth;    // n: Σ w_i t_i in WORLD units (not divided by opacity)
  std::vector<float> opacity;  // n: Σ w_i
  int64_t num_samples = 0;     // field samples evaluated (fine + coarse)
};

// Renders n rays in chunks of at most `chunk_rays` with the given dropout (Off for a
// deterministic render). No jitter. Thread use follows the field's pool and `pool`. Chunks are
// also bounded so that their samples (the sampler's per-ray maximum) and the field's workspace
// for them stay within kRenderChunkBytes, whatever the preset (RenderChunkRays).
void RenderRays(const ModelView& model, const float* origins_in_world,
                const float* directions_in_world, int64_t n, const DropoutMode& dropout,
                RenderResult* out, ThreadPool* pool = nullptr, int64_t chunk_rays = 8192);

// Memory bound of one render chunk: samples, field activations and compositing buffers.
inline constexpr int64_t kRenderChunkBytes = int64_t{1} << 30;

// Rays per render chunk: `chunk_rays`, lowered so that a chunk's worst case (every ray at the
// sampler's per-ray maximum) fits kRenderChunkBytes; at least 1.
int64_t RenderChunkRays(const ModelView& model, int64_t chunk_rays);

// The compositing input of `samples` evaluated by the field into `out`, with the model's
// background and β floor.
CompositeInput MakeCompositeInput(const ModelView& model, const RaySamples& samples,
                                  const FieldOutput& out);

// Field forward over the samples; an empty batch gives empty outputs without calling the field.
void ForwardSamples(Field* field, const RaySamples& samples, const DropoutMode& dropout,
                    FieldOutput* out, FieldWorkspace* ws);

// PSNR in dB of a mean squared error over values in [0, 1]: −10 log10(mse). Returns +∞ for
// mse ≤ 0 (a perfect fit) and NaN for a NaN input.
double PsnrFromMse(double mse);

}  // namespace plantnerf::model
