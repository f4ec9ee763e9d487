#include "core/project/layout.h"

#include "core/io/dataset.h"
#include "core/util/check.h"

namespace plantnerf::project {
namespace fs = std::filesystem;

namespace {
constexpr const char* kCheckpoint = "checkpoint.bin";
constexpr const char* kModelConfig = "config.json";
constexpr const char* kMapsIndex = "uncertainty.json";
}  // namespace

fs::path ProjectLayout::RecordFile() const { return root_ / "project.json"; }
fs::path ProjectLayout::FramesDir() const { return root_ / "frames"; }
fs::path ProjectLayout::MasksDir() const { return root_ / "masks"; }
fs::path ProjectLayout::MasksIndexFile() const { return MasksDir() / "masks.json"; }
fs::path ProjectLayout::MaskFile(const std::string& frame_stem) const {
  return MasksDir() / (frame_stem + ".png");
}
fs::path ProjectLayout::PosesDir() const { return root_ / "poses"; }
fs::path ProjectLayout::PosesTransformsFile() const { return PosesDir() / "transforms.json"; }
fs::path ProjectLayout::ModelDir() const { return root_ / "model"; }
fs::path ProjectLayout::CheckpointFile() const { return CheckpointFileIn(ModelDir()); }
fs::path ProjectLayout::ModelConfigFile() const { return ModelConfigFileIn(ModelDir()); }
fs::path ProjectLayout::TrainLogFile() const { return ModelDir() / "train_log.csv"; }
fs::path ProjectLayout::TrainSummaryFile() const { return ModelDir() / "train_summary.json"; }
fs::path ProjectLayout::MapsDir() const { return root_ / "maps"; }
fs::path ProjectLayout::MapsIndexFile() const { return MapsIndexFileIn(MapsDir()); }
fs::path ProjectLayout::ResidualsFile() const { return MapsDir() / "residuals.bin"; }
fs::path ProjectLayout::CalibrationDir() const { return root_ / "calibration"; }
fs::path ProjectLayout::MeshDir() const { return root_ / "mesh"; }
fs::path ProjectLayout::TraitsFile() const { return MeshDir() / "traits.json"; }
fs::path ProjectLayout::GuidanceFile() const { return root_ / "guidance.json"; }
fs::path ProjectLayout::GuidanceImageFile() const { return root_ / "guidance.png"; }
fs::path ProjectLayout::ReportFile() const { return root_ / "report.html"; }

fs::path ProjectLayout::Relative(const fs::path& path) const {
  if (root_.empty() || path.empty()) return path;
  const fs::path root = fs::absolute(root_).lexically_normal();
  const fs::path p = fs::absolute(path).lexically_normal();
  const fs::path rel = p.lexically_relative(root);
  if (rel.empty() || *rel.begin() == "..") return path;
  return rel;
}

fs::path ProjectLayout::Resolve(const fs::path& path) const {
  if (path.empty() || path.is_absolute()) return path;
  return root_ / path;
}

fs::path ModelConfigFileIn(const fs::path& model_dir) { return model_dir / kModelConfig; }
fs::path CheckpointFileIn(const fs::path& model_dir) { return model_dir / kCheckpoint; }
fs::path MapsIndexFileIn(const fs::path& maps_dir) { return maps_dir / kMapsIndex; }

ProjectPaths ResolveProject(const fs::path& input, const fs::path& output) {
  if (!fs::exists(input)) {
    throw UserError(input.string(), "no such project or dataset", "",
                    "a project folder with poses/transforms.json, or a dataset");
  }
  ProjectPaths p;
  const ProjectLayout in(input);
  if (fs::is_directory(input) && fs::exists(in.PosesDir())) {
    p.project = input;
    p.dataset = fs::exists(in.PosesTransformsFile()) ? in.PosesTransformsFile() : in.PosesDir();
  } else {
    p.dataset = input;
    p.project = fs::is_directory(input) ? input : input.parent_path();
  }
  if (DetectDatasetFormat(p.dataset).empty()) {
    throw UserError(p.dataset.string(), "not a dataset LoadDataset recognises", "",
                    "transforms.json, a COLMAP model or a ROMI scan folder");
  }
  if (!output.empty()) p.project = output;
  if (p.project.empty()) p.project = ".";
  p.layout = ProjectLayout(p.project);
  p.model_dir = p.layout.ModelDir();
  p.checkpoint = p.layout.CheckpointFile();
  p.config = p.layout.ModelConfigFile();
  p.log = p.layout.TrainLogFile();
  p.summary = p.layout.TrainSummaryFile();
  p.maps_dir = p.layout.MapsDir();
  return p;
}

}  // namespace plantnerf::project
