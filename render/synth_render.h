// Renders synth plants along a hand-held trajectory like a phone camera would film them: motion
// blur (sub-frame accumulation along the trajectory), a smooth auto-exposure drift and sensor
// noise, over a plain background; plus exact label masks and depth at the frame time.
#pragma once

#include <Eigen/Core>

#include <cstdint>
#include <memory>
#include <string>
#include <vector>

#include "core/synth/plant.h"
#include "core/synth/trajectory.h"
#include "render/rasterizer.h"

namespace plantnerf::render {

// Options of SynthRenderer.
struct SynthRenderOptions {
  RasterOptions raster = NoMsaa();   // background, MSAA (off: sub-frame jitter antialiases), lighting
  int motion_blur_samples = 4;       // sub-frames per frame (1 = no motion blur), in [1, 64]
  bool jitter_antialias = true;      // offset each sub-frame by a sub-pixel amount (accumulation-buffer
                                     // antialiasing; much cheaper than MSAA on llvmpipe)
  double shutter = 0.5;              // exposure time as a fraction of the frame interval, [0, 1]
  double exposure_variation = 0.08;  // amplitude of the smooth exposure drift (0 = constant), [0, 0.5)
  double noise_std = 0.008;          // read-noise standard deviation, in [0, 1] intensity units
  double shot_noise = 0.0003;        // shot-noise variance per unit intensity (≥ 0)
  uint64_t seed = 1;                 // seed of the noise and exposure drift

  // True when every field is in range; otherwise writes why to *error.
  bool IsValid(std::string* error) const;

  // RasterOptions with msaa_samples = 1.
  static RasterOptions NoMsaa() {
    RasterOptions r;
    r.msaa_samples = 1;
    return r;
  }
};

// Sub-pixel offset (in pixels, within ±0.5) of sub-frame `s` of `k`: a rotated grid for k = 4,
// else a stratified / van der Corput pattern. Zero for k = 1.
Eigen::Vector2d SubFrameJitter(int s, int k);

// One rendered frame. Images are row-major, row 0 at the top.
struct SynthFrame {
  int width = 0, height = 0;
  std::vector<uint8_t> rgb;     // width·height·3, the "video" frame (blur, exposure, noise)
  std::vector<uint8_t> labels;  // width·height OrganLabel at the frame time (if requested)
  std::vector<float> depth;     // width·height camera-z distance, 0 = background (if requested)
  // width·height: 255 × the share of the shutter's sub-frames in which the pixel sees the plant
  // (the exact plant mask of a motion-blurred frame: > 127 = plant most of the exposure; if requested)
  std::vector<uint8_t> coverage;
  double exposure = 1.0;        // the exposure gain applied to this frame
};

// Renders frames of one plant along one trajectory.
class SynthRenderer {
 public:
  // Uploads the plant's mesh and texture. `context`, `plant` and `trajectory` must outlive
  // this. Throws UserError for invalid options.
  SynthRenderer(Context* context, const synth::SynthPlant& plant,
                const synth::HandheldTrajectory& trajectory, const SynthRenderOptions& options);

  // Renders frame `index`; labels and depth too when `with_labels_depth`, the plant coverage over
  // the sub-frames when `with_coverage` (one label pass per sub-frame). Deterministic: the
  // same index, options and seed give the same bytes.
  SynthFrame RenderFrame(int index, bool with_labels_depth, bool with_coverage = false);

  // Exposure gain of frame `index` (1 ± exposure_variation, smooth in time).
  double ExposureAt(int index) const;

  // The rasteriser (e.g. to render extra views without blur or noise).
  MeshRasterizer& rasterizer() { return *rasterizer_; }

 private:
  const synth::HandheldTrajectory& trajectory_;
  SynthRenderOptions options_;
  std::unique_ptr<MeshRasterizer> rasterizer_;
  static constexpr uint32_t kNoiseMask = (1u << 22) - 1;  // noise table size − 1
  std::vector<float> noise_table_;                        // standard normals
  std::vector<uint16_t> accumulator_;
  std::vector<uint8_t> sub_frame_;
  double exposure_phase_[3] = {0, 0, 0};
};

// Renders a contact sheet: one clean (no blur/noise) view of each plant side by side, at
// `tile_width`×`tile_height` per plant, with the species name written in the corner. RGB8.
std::vector<uint8_t> RenderContactSheet(Context* context, const std::vector<synth::SynthPlant>& plants,
                                        int tile_width, int tile_height, const RasterOptions& raster,
                                        int* sheet_width, int* sheet_height);

}  // namespace plantnerf::render
