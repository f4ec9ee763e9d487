// Uncertainty maps of the views of a trained plant: for each view, K-pass
// MC-Dropout (core/uncertainty/mc_dropout.h) over every pixel, written to the maps folder as
//   <stem>_rgb.tiff      mean colour ĉ, 3 × float32 (linear RGB in [0, 1])
//   <stem>_rgb.png       the same, 8-bit, for viewing
//   <stem>_u_al.tiff     U_al  (composited β, colour units² per channel, float32)
//   <stem>_u_ep.tiff     U_ep  (MC-Dropout variance per channel, colour units², float32)
//   <stem>_u_total.tiff  U_total = U_ep + U_al (float32)
//   <stem>_depth.tiff    Σ w_i t_i in world units (float32)
//   <stem>_opacity.tiff  Σ w_i (float32)
//   <stem>_u_al.png, _u_ep.png, _u_total.png, _depth.png: heatmaps with a colour bar and units
// where <stem> = "<view index, 3 digits>_<frame name>". Also the maps index (ProjectLayout::MapsIndexFile: options, per-view
// PSNR and mean U's, timings) and — from the held-out views, whose pixels were never trained on —
// the plant's residual file (core/conformal/residual_file.h: every held-out pixel's prediction,
// ground truth, U_al, U_ep, and its plant flag when the views have masks), which `plantnerf calibrate` and `plantnerf coverage` read.
#pragma once

#include <cstdint>
#include <filesystem>
#include <functional>
#include <string>
#include <vector>

#include "core/io/heatmap.h"
#include "core/model/checkpoint.h"
#include "core/model/training_data.h"
#include "core/uncertainty/mc_dropout.h"
#include "core/util/json.h"

namespace plantnerf {
class ThreadPool;
}

namespace plantnerf::uncertainty {

// Options of WriteUncertaintyMaps.
struct MapsOptions {
  McDropoutOptions mc;                     // K, seed, tiles
  bool write_images = true;                // float TIFFs and PNGs of every view (false: residuals only)
  bool write_heatmaps = true;              // heatmap PNGs with colour bars
  bool write_residuals = true;             // residuals.bin from the held-out views among `views`
  Colormap colormap = Colormap::kViridis;  // colormap of the heatmaps

  // Checks the MC-Dropout options; writes what is wrong to `error`.
  bool IsValid(std::string* error) const;
  // The options as JSON.
  Json ToJson() const;
};

// Numbers of one rendered view.
struct ViewMapsSummary {
  int view = 0;                 // index over all frames (dataset order)
  std::string name;             // frame name
  bool heldout = false;         // a held-out view (its pixels go to the residual file)
  int width = 0, height = 0;    // pixels
  double psnr = 0.0;            // PSNR of the mean colour ĉ against the image, dB
  double mean_u_al = 0.0;       // mean over pixels
  double mean_u_ep = 0.0;       // mean over pixels
  double mean_u_total = 0.0;    // mean over pixels
  double seconds = 0.0;         // MC-Dropout render time (K passes) of this view
  std::string stem;             // file stem in the maps folder
  // JSON object with every field.
  Json ToJson() const;
};

// What WriteUncertaintyMaps did.
struct MapsSummary {
  std::vector<ViewMapsSummary> views;  // one per rendered view
  int passes = 0;                      // K
  double dropout_p = 0.0;              // p of the field
  bool shared_encoding = false;        // the shared-encoding path ran
  int64_t residual_rays = 0;           // rays in the residual file (0: none written)
  std::filesystem::path residual_file; // where it went (empty: none)
  // Rays per region label (index = label, core/synth/regions.h) in the residual file; empty when
  // the file has no region labels.
  std::vector<int64_t> residual_region_counts;
  // Plant rays (plant mask) in the residual file; -1 when a held-out view has no mask and the
  // file has no plant flags.
  int64_t residual_plant_rays = -1;
  double seconds = 0.0;                // wall time of everything
  std::string message;                 // one line per view plus a total, for the CLI
  // JSON object with every field.
  Json ToJson() const;
};

// Region label of each ray of a view (`rays` as TrainingData::ViewRays gives them, one label per
// ray), or an empty vector when the view has none.
using RayRegionFn = std::function<std::vector<uint8_t>(int view, const model::RayBatch& rays)>;

// Renders `views` (indices into data.views()) with K-pass MC-Dropout and writes the files of the
// header comment into `maps_dir` (created when missing), atomically. The residual file is
// `maps_dir`/residuals.bin (the conformal convention when maps_dir is <project>/maps); when
// `regions` is given and labels every held-out view, the file carries a region label per ray
// (residual file version 2); when every held-out view has a plant mask (TrainingView::mask), each
// ray's plant flag too (version 3). Throws UserError for invalid options, an out-of-range view, or no
// views.
MapsSummary WriteUncertaintyMaps(const model::LoadedModel& model, const model::TrainingData& data,
                                 const std::vector<int>& views,
                                 const std::filesystem::path& maps_dir, const MapsOptions& options,
                                 ThreadPool* pool = nullptr, const RayRegionFn& regions = nullptr);

// The file stem of a view: "<index, 3 digits>_<frame name without extension, [A-Za-z0-9_-]>".
std::string ViewStem(int view_index, const std::string& frame_name);

}  // namespace plantnerf::uncertainty
