// The plant project folder: where every stage reads and writes. Every file name of a project is
// spelled here and only here; code elsewhere asks a ProjectLayout for the path.
//   <project>/project.json               the stage record (core/pipeline)
//   <project>/frames/                    selected frames (+ selection.json)
//   <project>/masks/                     plant masks, one per frame (same stem, .png) + masks.json
//   <project>/poses/transforms.json      the posed frames (or a COLMAP model in poses/)
//   <project>/model/checkpoint.bin       the checkpoint (config inside)
//   <project>/model/config.json          the resolved config, human-readable
//   <project>/model/train_log.csv        one row per log interval
//   <project>/model/train_summary.json   the TrainSummary of the last run
//   <project>/maps/                      uncertainty maps; maps/uncertainty.json indexes them,
//                                        maps/residuals.bin feeds calibration
//   <project>/calibration/               a calibration store (scores.bin + calibration.json)
//   <project>/mesh/                      plant.glb, plant.ply, traits.json
//   <project>/guidance.json, guidance.png re-capture guidance
//   <project>/report.html                the plant report
// Paths can be written relative to the project root (Relative) so that a moved folder still
// resolves (Resolve).
#pragma once

#include <filesystem>
#include <string>

namespace plantnerf::project {

// The paths of one project folder (see the file comment).
class ProjectLayout {
 public:
  ProjectLayout() = default;
  // A layout rooted at `root` (not touched on disk).
  explicit ProjectLayout(std::filesystem::path root) : root_(std::move(root)) {}

  // The project folder.
  const std::filesystem::path& root() const { return root_; }

  std::filesystem::path RecordFile() const;        // project.json
  std::filesystem::path FramesDir() const;         // frames/
  std::filesystem::path MasksDir() const;          // masks/
  std::filesystem::path MasksIndexFile() const;    // masks/masks.json (source, method, fractions)
  // masks/<frame_stem>.png: a frame's plant mask (8-bit, 255 = plant).
  std::filesystem::path MaskFile(const std::string& frame_stem) const;
  std::filesystem::path PosesDir() const;          // poses/
  std::filesystem::path PosesTransformsFile() const;  // poses/transforms.json
  std::filesystem::path ModelDir() const;          // model/
  std::filesystem::path CheckpointFile() const;    // model/checkpoint.bin
  std::filesystem::path ModelConfigFile() const;   // model/config.json
  std::filesystem::path TrainLogFile() const;      // model/train_log.csv
  std::filesystem::path TrainSummaryFile() const;  // model/train_summary.json
  std::filesystem::path MapsDir() const;           // maps/
  std::filesystem::path MapsIndexFile() const;     // maps/uncertainty.json
  std::filesystem::path ResidualsFile() const;     // maps/residuals.bin
  std::filesystem::path CalibrationDir() const;    // calibration/
  std::filesystem::path MeshDir() const;           // mesh/
  std::filesystem::path TraitsFile() const;        // mesh/traits.json
  std::filesystem::path GuidanceFile() const;      // guidance.json
  std::filesystem::path GuidanceImageFile() const; // guidance.png
  std::filesystem::path ReportFile() const;        // report.html

  // `path` relative to the root when it lies below it, else `path` unchanged (for records).
  std::filesystem::path Relative(const std::filesystem::path& path) const;
  // The inverse: a relative path is taken from the root, an absolute one is kept.
  std::filesystem::path Resolve(const std::filesystem::path& path) const;

 private:
  std::filesystem::path root_;
};

// The file name of a model config ("config.json") inside any model folder, for code that
// writes a model outside a project (benchmarks, the viewer's scratch runs).
std::filesystem::path ModelConfigFileIn(const std::filesystem::path& model_dir);
// The file name of a checkpoint ("checkpoint.bin") inside any model folder.
std::filesystem::path CheckpointFileIn(const std::filesystem::path& model_dir);
// The maps index ("uncertainty.json") inside any maps folder.
std::filesystem::path MapsIndexFileIn(const std::filesystem::path& maps_dir);

// Paths of one training run: the project's layout plus the dataset it trains on.
struct ProjectPaths {
  ProjectLayout layout;              // where the outputs go
  std::filesystem::path project;     // layout.root()
  std::filesystem::path dataset;     // what LoadDataset reads
  std::filesystem::path model_dir;   // project/model
  std::filesystem::path checkpoint;  // project/model/checkpoint.bin
  std::filesystem::path config;      // project/model/config.json
  std::filesystem::path log;         // project/model/train_log.csv
  std::filesystem::path summary;     // project/model/train_summary.json
  std::filesystem::path maps_dir;    // project/maps
};

// Resolves `input`: a project folder with poses/transforms.json (or poses/ holding a COLMAP model),
// else a dataset path (folder or file) that LoadDataset reads. Outputs go to `output` when not
// empty, else to the project folder (the input folder; a file's parent). Throws UserError when
// `input` does not exist or holds nothing LoadDataset recognises.
ProjectPaths ResolveProject(const std::filesystem::path& input, const std::filesystem::path& output);

}  // namespace plantnerf::project
