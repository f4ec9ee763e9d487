#include "core/pipeline/runner.h"

#include <algorithm>
#include <cctype>
#include <cmath>
#include <iostream>

#include <fmt/format.h>
#include <fmt/ranges.h>

#include "core/io/dataset.h"
#include "core/pipeline/calibration_stage.h"
#include "core/pipeline/guide_stage.h"
#include "core/pipeline/masks_stage.h"
#include "core/pipeline/mesh_stage.h"
#include "core/pipeline/pose_stage.h"
#include "core/pipeline/report_stage.h"
#include "core/pipeline/select_stage.h"
#include "core/pipeline/train_stage.h"
#include "core/train/train_options.h"
#include "core/pipeline/uncertainty_stage.h"
#include "core/project/layout.h"
#include "core/util/duration.h"
#include "core/util/threads.h"
#include "core/util/file.h"
#include "core/util/output_paths.h"
#include "core/util/lock_file.h"

namespace plantnerf::pipeline {
namespace fs = std::filesystem;
namespace {

std::string Lower(std::string s) {
  std::transform(s.begin(), s.end(), s.begin(), [](unsigned char c) { return std::tolower(c); });
  return s;
}

bool HasExtension(const fs::path& path, std::initializer_list<const char*> extensions) {
  const std::string ext = Lower(path.extension().string());
  return std::any_of(extensions.begin(), extensions.end(), [&](const char* e) { return ext == e; });
}

bool IsImageFile(const fs::path& path) {
  return HasExtension(path, {".png", ".jpg", ".jpeg", ".tif", ".tiff", ".bmp"});
}

// Adapts an options struct whose run needs a thread pool (mesh, guide) to MakeStage.
template <typename Options, typename Fn>
StageSpec PoolStage(std::string name, const Options& options, std::vector<fs::path> inputs,
                    std::vector<fs::path> outputs, Fn run) {
  return MakeStage(std::move(name), options, std::move(inputs), std::move(outputs),
                   [run](const StageContext& context) {
                     ThreadPool pool(context.num_threads);
                     return run(&pool);
                   });
}

}  // namespace

std::string InputKindName(InputKind kind) {
  switch (kind) {
    case InputKind::kVideo: return "video";
    case InputKind::kImageFolder: return "image folder";
    case InputKind::kDataset: return "dataset";
  }
  return "video";
}

InputKind DetectInputKind(const fs::path& input) {
  std::error_code ec;
  if (!fs::exists(input, ec)) {
    throw UserError(input.string(), "input not found (no such file or folder)", "",
                    "a video, a folder of images or a dataset with poses");
  }
  if (!DetectDatasetFormat(input).empty()) return InputKind::kDataset;
  if (fs::is_regular_file(input, ec)) {
    if (HasExtension(input, {".mp4", ".avi", ".mov", ".mkv", ".m4v", ".webm"})) return InputKind::kVideo;
    throw UserError(input.string(), "not a video", input.extension().string(),
                    "a video (.mp4, .avi, .mov, .mkv, .m4v, .webm), a folder of images or a dataset");
  }
  for (const auto& entry : fs::directory_iterator(input, ec)) {
    if (entry.is_regular_file() && IsImageFile(entry.path())) return InputKind::kImageFolder;
  }
  throw UserError(input.string(), "folder holds no images and no dataset", "",
                  "images (.png, .jpg, .tif), transforms.json, a COLMAP model or a ROMI scan");
}

std::vector<StageSpec> BuildPlantStages(const fs::path& project, const RunOptions& options) {
  std::string error;
  if (!options.IsValid(&error)) throw UserError("run", error);
  const InputKind kind = DetectInputKind(options.input);
  if (kind == InputKind::kDataset && !options.poses_from.empty()) {
    throw UserError("--poses-from", "the input is already a dataset with poses",
                    options.input.string(), "a video or an image folder with --poses-from");
  }
  const int last = options.to_stage.empty() ? static_cast<int>(PlantStageNames().size()) - 1
                                            : PlantStageIndex(options.to_stage, "--to");
  const fs::path checkpoint = project::ProjectLayout(project).CheckpointFile();
  const fs::path calibration_dir = ProjectCalibrationDir(project);
  std::vector<StageSpec> stages;
  const auto wanted = [&](const char* name) { return PlantStageIndex(name, "stage") <= last; };

  if (kind != InputKind::kDataset) {
    SelectStageOptions select;
    select.input = options.input;
    select.frames.num_frames = options.num_frames;
    select.frames.strategy = frames::ParseStrategy(options.strategy, "--strategy");
    if (wanted("select")) {
      stages.push_back(MakeStage("select", select, {options.input}, {FramesDir(project) / "selection.json"},
                                 [project, select](const StageContext& context) {
                                   return RunSelectStage(project, select, context);
                                 }));
    }
    PoseStageOptions pose;
    pose.known_poses = options.poses_from;
    if (wanted("pose")) stages.push_back(MakePoseStage(project, pose));
  }
  MasksStageOptions masks;
  if (kind == InputKind::kDataset) masks.input = options.input;
  masks.masks = options.masks;
  if (wanted("masks")) stages.push_back(MakeMasksStage(project, masks));

  TrainStageOptions train;
  if (kind == InputKind::kDataset) train.input = options.input;
  train.preset = options.preset;
  train.iterations = options.iterations;
  train.time_budget_s = options.time_budget_s;
  train.background = options.background;
  train.training = options.training;
  train.downscale = options.downscale;
  train.holdout_every = options.holdout_every;
  train.checkpoint_minutes = options.checkpoint_minutes;
  if (wanted("train")) stages.push_back(MakeTrainStage(project, train));

  UncertaintyStageOptions maps;
  maps.maps.mc.passes = options.uncertainty_passes;
  if (wanted("uncertainty")) stages.push_back(MakeUncertaintyStage(project, maps));

  CalibrationStageOptions calibration;
  calibration.store = options.calibration;
  if (wanted("calibration")) stages.push_back(MakeCalibrationStage(project, calibration));

  MeshStageOptions mesh;
  mesh.alpha = options.alpha;
  mesh.resolution = options.mesh_resolution;
  mesh.cal = options.calibration.empty() ? std::string() : calibration_dir.string();
  if (wanted("mesh")) {
    stages.push_back(PoolStage("mesh", mesh, {checkpoint, calibration_dir},
                               {project / "mesh" / "traits.json", project / "mesh" / "plant.glb"},
                               [project, mesh](ThreadPool* pool) { return RunMeshStage(project, mesh, pool); }));
  }
  GuideStageOptions guide;
  guide.view.mc_passes = options.guide_passes;
  guide.guidance.image_size = options.guide_size;
  if (wanted("guide")) {
    stages.push_back(PoolStage("guide", guide, {checkpoint},
                               {project / "guidance.json", project / "guidance.png"},
                               [project, guide](ThreadPool* pool) { return RunGuideStage(project, guide, pool); }));
  }
  ReportStageOptions report;
  if (!options.calibration.empty()) report.calibration = calibration_dir;
  if (wanted("report")) {
    stages.push_back(MakeStage(
        "report", report,
        {project::ProjectLayout(project).TrainSummaryFile(), project::ProjectLayout(project).MapsIndexFile(),
         project / "mesh" / "traits.json", project / "guidance.json", calibration_dir},
        {project / "report.html"},
        [project, report](const StageContext&) { return RunReportStage(project, report); }));
  }
  return stages;
}

Json PlantRunSummary::ToJson() const {
  Json j = stages.ToJson();
  j["project"] = project.string();
  j["input_kind"] = InputKindName(input_kind);
  return j;
}

fs::path ProjectRecordPath(const fs::path& project) { return project / "project.json"; }

PlantRunSummary RunPlant(const fs::path& project, const RunOptions& options,
                         const StageContext& context, bool print, const std::string& label,
                         const fs::path& path_root) {
  const std::vector<StageSpec> stages = BuildPlantStages(project, options);
  PlantRunSummary summary;
  summary.project = project;
  summary.input_kind = DetectInputKind(options.input);
  // One run at a time per project (the second gets a clear error, not a race on project.json).
  const DirectoryLock lock(project, "project");
  RecordFile record(ProjectRecordPath(project));
  if (const auto it = record.json().find("format"); it != record.json().end() &&
                                                     *it != Json("plantnerf project 1")) {
    // A record of another format version is never silently rewritten as version 1.
    throw UserError(ProjectRecordPath(project).string(), "unsupported project format",
                    DescribeJson(*it), "\"plantnerf project 1\"");
  }
  record.SetRoot(path_root);
  record.json()["format"] = "plantnerf project 1";
  record.json()["input"] = record.paths().Store(options.input);
  record.json()["input_kind"] = InputKindName(summary.input_kind);
  record.json()["run_options"] = record.paths().Relativize(options.ToJson());
  if (!record.json().contains("created")) record.json()["created"] = UtcNow();
  StageRunOptions run;
  run.force = options.force;
  run.from = options.from_stage;
  run.print = print;
  run.label = label;
  if (print && summary.input_kind == InputKind::kDataset) {
    std::cerr << (label.empty() ? "" : "[" + label + "] ")
              << "select, pose: not needed (the input is a dataset with poses)" << std::endl;
  }
  summary.stages = RunStages(&record, stages, run, context);
  record.json()["status"] = summary.stages.interrupted ? "interrupted" : "done";
  record.Save();
  return summary;
}

}  // namespace plantnerf::pipeline
