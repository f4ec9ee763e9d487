// Poses for a plant project: run the Debian `colmap` binary headless (CPU SIFT, no display), or
// import poses that are already known (transforms.json, a COLMAP model, a ROMI scan).
//
//   colmap feature_extractor  --SiftExtraction.use_gpu 0 --ImageReader.single_camera 1
//                             --ImageReader.camera_model OPENCV
//   colmap sequential_matcher --SiftMatching.use_gpu 0        (video order; default)
//   colmap exhaustive_matcher --SiftMatching.use_gpu 0        (fallback, or the first choice)
//   colmap mapper
//   colmap image_registrator + bundle_adjuster                (frames the mapper left out)
//   colmap model_converter --output_type TXT                  (the chosen model)
//
// Failure policy (paper §4, Table 1): fewer than `min_registered` images registered, or a mean
// reprojection error above `max_mean_reprojection_error_px` → retry with exhaustive matching →
// otherwise the run fails with a message that says how many frames registered and what to do.
// When the mapper writes several models (sparse/0, sparse/1, …) the one with the most registered
// images is used. COLMAP's output goes to a log file, never to the terminal.
//
// Project layout: <project>/frames/ (or images/) in; <project>/poses/transforms.json,
// <project>/poses/sparse/ (the chosen model, binary + text), <project>/poses/colmap/ (database,
// every model) and <project>/poses/colmap.log out.
#pragma once

#include <filesystem>
#include <optional>
#include <string>
#include <vector>

#include "core/util/json.h"
#include "core/util/options.h"
#include "core/util/progress.h"

namespace plantnerf {

// Options of one COLMAP structure-from-motion run.
struct ColmapRunnerOptions {
  // The COLMAP executable: a name looked up on PATH, or a path. Default "colmap".
  std::string colmap_binary = "colmap";
  // First matcher: "sequential" (video order, default) or "exhaustive".
  std::string matcher = "sequential";
  // Retry with exhaustive matching when the first run fails the policy. Default true.
  bool exhaustive_fallback = true;
  // When the mapper's model leaves frames out: register them against it with COLMAP's
  // image_registrator, then bundle-adjust (kept only when more frames registered). Default true
  // (it costs nothing when every frame registered).
  bool register_remaining = true;
  // Images matched to each image by the sequential matcher (SequentialMatching.overlap).
  // Default 10.
  int sequential_overlap = 10;
  // COLMAP camera model of the single shared camera. Default "OPENCV" (fx fy cx cy k1 k2 p1 p2).
  std::string camera_model = "OPENCV";
  // One camera shared by all frames (a video). Default true.
  bool single_camera = true;
  // SIFT runs on images downscaled to this longer side (SiftExtraction.max_image_size); poses
  // and intrinsics stay in full-resolution pixels. Default 1600.
  int max_image_size = 1600;
  // SIFT detection threshold (SiftExtraction.peak_threshold). Default 0.003, below COLMAP's
  // 0.0067: plants on plain backgrounds give few features, and on 20 ROMI frames at 720×540 the
  // lower threshold cut the camera-centre error from 6.0 to 1.5 mm rms (docs/performance.md).
  double sift_peak_threshold = 0.003;
  // Features per image (SiftExtraction.max_num_features). Default 8192.
  int max_num_features = 8192;
  // Policy: at least this many registered images. Default 3.
  int min_registered = 3;
  // Policy: mean reprojection error (over all observations) at most this, in pixels. Default 2.
  double max_mean_reprojection_error_px = 2.0;
  // Wall-clock limit for the whole run, all COLMAP calls together, in seconds. Default 3600.
  double timeout_s = 3600.0;
  // Threads COLMAP may use (0 = all cores). Default 0.
  int num_threads = 0;
  // Folder of COLMAP feature masks (ImageReader.mask_path): for image `a/b.png` the mask is
  // `<mask_dir>/a/b.png.png`, and features are not extracted where the mask is black (a
  // turning background, a tag, the turntable). Empty (default): no masks.
  std::filesystem::path mask_dir;
  // DSP-SIFT descriptors (SiftExtraction.domain_size_pooling): pooled over several patch sizes,
  // they match thin, self-similar plant structure across wider baselines. Default true.
  bool domain_size_pooling = true;
  // Guided matching (SiftMatching.guided_matching): after the two-view geometry is found,
  // matches are searched again along it, which adds inliers on low-texture frames. Default true.
  bool guided_matching = true;
  // Mapper: a frame registers with this many 2D–3D inliers (Mapper.abs_pose_min_num_inliers;
  // COLMAP's 30 drops the frames of a plant on a plain backdrop, whose tracks are short).
  // Default 12.
  int min_pose_inliers = 12;
  // Mapper: the initial pair needs this many inliers (Mapper.init_min_num_inliers; COLMAP's
  // 100). Default 40.
  int init_min_inliers = 40;
  // Mapper: and this inlier ratio for a new frame's pose (Mapper.abs_pose_min_inlier_ratio;
  // COLMAP's 0.25). Default 0.15.
  double min_pose_inlier_ratio = 0.15;

  // The fields (JSON key, member, rule, help, CLI flag): IsValid, ToJson, UpdateFromJson and the
  // `plantnerf pose` flags come from this one table.
  static const OptionTable<ColmapRunnerOptions>& Table();
  // True when every option is in range; otherwise false with the option, value and range in
  // `error`.
  bool IsValid(std::string* error) const;
  // The options as JSON.
  Json ToJson() const;
  // Overrides the options named in `j`; throws UserError naming `context` and the key for an
  // unknown key or a bad value.
  void UpdateFromJson(const Json& j, const std::string& context);
};

// What one COLMAP run achieved.
struct ColmapRunSummary {
  bool success = false;                     // the policy passed
  std::string matcher;                      // matcher of the attempt whose model was kept
  int attempts = 0;                         // 1, or 2 when the exhaustive fallback ran
  int num_images = 0;                       // images given to COLMAP
  int num_registered = 0;                   // images in the chosen model
  int num_points = 0;                       // 3D points in the chosen model
  int num_models = 0;                       // models the mapper wrote in the kept attempt
  double mean_reprojection_error_px = 0.0;  // over all observations of the chosen model
  double mean_track_length = 0.0;           // observations per 3D point
  double extract_seconds = 0.0;             // feature extraction
  double match_seconds = 0.0;               // matching, all attempts
  double map_seconds = 0.0;                 // mapping and conversion, all attempts
  double total_seconds = 0.0;               // wall time
  std::string model_dir;                    // the chosen model as text (empty when no model)
  std::string log_path;                     // COLMAP's own output
  std::string message;                      // what happened; on failure, what to do

  // The summary as JSON.
  Json ToJson() const;
  // A few human-readable lines.
  std::string BriefReport() const;
};

// Looks `binary` up (a path, or a name on PATH); nullopt when there is no such executable.
std::optional<std::filesystem::path> FindColmapBinary(const std::string& binary);

// Runs COLMAP on the images `image_names` (relative to `image_dir`; all images of the folder when
// empty) with `workspace_dir` for the database and models, appending COLMAP's output to
// `log_path`. Returns the summary; a run that fails the policy returns success = false with the
// message (no exception). Throws UserError when colmap is missing, the options are invalid, or
// there are no images. While COLMAP runs, its log is parsed into one progress line per step
// ("COLMAP extract" n/N images, "COLMAP match (sequential)" n/N, "COLMAP registered" n/N;
// core/io/colmap_progress.h), printed as a bar or lines, or handed to `progress` when set.
ColmapRunSummary RunColmap(const std::filesystem::path& image_dir,
                           const std::vector<std::string>& image_names,
                           const std::filesystem::path& workspace_dir,
                           const std::filesystem::path& log_path,
                           const ColmapRunnerOptions& options,
                           const ProgressCallback& progress = nullptr);

// Options of the pose stage of a project.
struct PoseStageOptions {
  // COLMAP options (used when poses are not known).
  ColmapRunnerOptions colmap;
  // A dataset with known poses to import instead of running COLMAP (transforms.json, a COLMAP
  // model or a ROMI scan). Empty (default): look for one in the project folder itself.
  std::filesystem::path known_poses;
  // When importing and the project has frames/selection.json from a video of as many frames as
  // the known dataset (e.g. a synth plant's video.mp4 + transforms.json), keep only the selected
  // frames: frame k of the dataset (in its order) is source frame k, and its image becomes
  // <project>/frames/<file>. Default true.
  bool match_selected_frames = true;
  // Run COLMAP even when the project holds known poses. Default false.
  bool force_colmap = false;
  // Bridge frames (core/io/colmap_bridge.h): up to this many video frames from each gap between
  // two selected frames join structure from motion (not the project's posed frames), so that
  // frames far apart on a low-texture orbit still register. 0 = none. Default 1: on the real
  // 60-frame ROMI orbit with N = 30, 22 of 30 selected frames registered without bridge frames
  // and all 30 with one per gap (COLMAP CPU time 103 s → 173 s).
  int bridge_frames_per_gap = 1;

  // The stage's own fields (the `colmap` block has its own table): --from, --force-colmap and
  // --bridge of `plantnerf pose` come from here.
  static const OptionTable<PoseStageOptions>& Table();
  // True when the options are valid (bridge_frames_per_gap in 0 … 100, and
  // ColmapRunnerOptions::IsValid).
  bool IsValid(std::string* error) const;
};

// What the pose stage did.
struct PoseStageSummary {
  std::string method;                      // "colmap" or "import"
  std::string imported_from;               // the dataset imported ("" for colmap)
  std::string imported_format;             // "transforms.json", "colmap" or "romi" ("" for colmap)
  std::string transforms_path;             // <project>/poses/transforms.json
  int num_frames = 0;                      // posed frames written
  int num_selected = 0;                    // COLMAP: the project's frames (0 for import)
  int num_bridge_frames = 0;               // COLMAP: bridge frames added from the video
  bool matched_selection = false;          // the import kept only frames/selection.json's frames
  std::optional<ColmapRunSummary> colmap;  // set when COLMAP ran

  // The summary as JSON.
  Json ToJson() const;
  // A few human-readable lines.
  std::string BriefReport() const;
};

// Finds the frames of a project: <project>/frames/ when it holds images, else <project>/images/.
// Returns the folder and the image file names in it (sorted). Throws UserError when neither has
// images.
std::pair<std::filesystem::path, std::vector<std::string>> FindProjectImages(
    const std::filesystem::path& project_dir);

// The pose stage: imports known poses (options.known_poses, or a transforms.json / COLMAP model /
// ROMI scan found in the project folder) or runs COLMAP on the project's frames, then writes
// <project>/poses/transforms.json. Throws UserError when COLMAP fails the policy (the message
// says how many frames registered and what to do), when colmap is missing, or for bad input.
// COLMAP's progress goes to `progress` when set, else to the default output (see RunColmap).
PoseStageSummary EstimateProjectPoses(const std::filesystem::path& project_dir,
                                      const PoseStageOptions& options,
                                      const ProgressCallback& progress = nullptr);

}  // namespace plantnerf
