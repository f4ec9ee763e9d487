// One synth plant, end to end: generate the plant and the hand-held trajectory, render every
// frame (motion blur, exposure, noise), and write the plant project folder:
//
//   <out>/video.mp4          the "phone video" (H.264 'avc1' when available, else MPEG-4 'mp4v')
//   <out>/images/NNNNN.png   the raw frames (identical to the video's source frames)
//   <out>/masks/NNNNN.png    per-view organ labels at the frame time (0 background, 1 leaf, 2 stem, 3 fruit/flower)
//   <out>/depth/NNNNN.png    optional: camera-z depth, uint16 in units of 0.1 mm (0 = background)
//   <out>/coverage/NNNNN.png optional: 255 × the share of the motion-blur sub-frames that see the
//                            plant (> 127: the exact mask of the blurred frame)
//   <out>/transforms.json    the exact cameras (instant-ngp convention, via core/io)
//   <out>/gt_mesh.ply        GT mesh, metres, z up: face `label`, vertex colour, `edge_distance_m`,
//                            `region` (RegionLabel) and `views_seen` scalars
//   <out>/traits.json        GT traits (height, internodes, divergence angles, leaf area)
//   <out>/synth.json         the options used and the SynthSummary
// Also the batch of plants with a manifest (synth-batch).
#pragma once

#include <filesystem>
#include <string>
#include <vector>

#include "core/synth/plant.h"
#include "core/synth/regions.h"
#include "core/synth/trajectory.h"
#include "core/util/json.h"
#include "core/util/progress.h"
#include "render/context.h"
#include "render/synth_render.h"

namespace plantnerf::render {

// Options of RunSynthJob.
struct SynthJobOptions {
  synth::PlantOptions plant;            // species, seed, …
  synth::TrajectoryOptions trajectory;  // frames, fps, image size, orbit; its seed follows plant.seed
  SynthRenderOptions render;            // blur, exposure, noise, background; its seed follows plant.seed
  synth::RegionOptions regions;         // leaf-edge band and occlusion rule of the `region` labels
  int region_camera_stride = 10;        // occlusion is judged from every k-th frame's camera (≥ 1)
  bool write_video = true;              // video.mp4
  bool write_images = true;             // images/
  bool write_masks = true;              // masks/
  bool write_depth = false;             // depth/
  bool write_coverage = false;          // coverage/: the blurred frame's plant coverage (255 = all sub-frames)
  Backend backend = Backend::kAuto;     // OpenGL backend (headless by default)

  // True when every field (and nested options) is valid; otherwise writes why to *error.
  bool IsValid(std::string* error) const;
};

// What RunSynthJob did.
struct SynthSummary {
  std::filesystem::path output;     // the project folder
  std::string species;              // SpeciesName
  uint64_t seed = 0;                // plant seed
  int frames = 0;                   // frames rendered
  int width = 0, height = 0;        // image size
  size_t num_vertices = 0, num_faces = 0;  // GT mesh size
  std::string video_codec;          // "avc1", "mp4v" or "" (no video)
  std::string gl_backend;           // backend name and GL renderer
  std::vector<int> region_counts;   // vertices per RegionLabel value
  double seconds_generate = 0;      // plant, trajectory, region labels
  double seconds_render = 0;        // GL rendering and post-processing
  double seconds_write = 0;         // PNG/video encoding not overlapped with rendering
  double seconds_total = 0;
  synth::PlantTraits traits;        // GT traits

  // As JSON (synth.json, --json).
  Json ToJson() const;
  // Human-readable lines for the CLI.
  std::string Text() const;
};

// Runs one plant into `output_dir` (created if needed; files in it are overwritten atomically).
// `context` may be null (a context of options.backend is created). Progress goes to `progress`
// or to a default ProgressReporter. Throws UserError on invalid options or unwritable output.
SynthSummary RunSynthJob(const SynthJobOptions& options, const std::filesystem::path& output_dir,
                         Context* context = nullptr, ProgressCallback progress = nullptr);

// Options of RunSynthBatch.
struct SynthBatchOptions {
  SynthJobOptions job;              // per-plant options (species and seed are set per plant)
  int count = 12;                   // number of plants (≥ 1)
  std::string species = "mixed";    // a species name, or "mixed" (cycles through all species)
  uint64_t seed = 1;                // base seed; plant i gets DeriveSeed(seed, i)
  double calibration_fraction = 0.5;  // share of plants given the role "calibration" (rest "test")

  // True when every field is valid; otherwise writes why to *error.
  bool IsValid(std::string* error) const;
};

// Writes `count` plants to <output_dir>/plant_NNN/ and <output_dir>/manifest.json:
// {"plants": [{"name", "path", "species", "seed", "role"}], "options": …}. Roles alternate so each
// role gets every species. Returns one summary per plant.
std::vector<SynthSummary> RunSynthBatch(const SynthBatchOptions& options,
                                        const std::filesystem::path& output_dir,
                                        ProgressCallback progress = nullptr);

// The options as JSON (recorded in synth.json and the manifest).
Json SynthJobOptionsToJson(const SynthJobOptions& options);

}  // namespace plantnerf::render
