#include "core/io/colmap_runner.h"

#include <fcntl.h>
#include <signal.h>
#include <sys/stat.h>
#include <sys/wait.h>
#include <unistd.h>

#include <algorithm>
#include <chrono>
#include <cstdlib>
#include <fstream>
#include <functional>
#include <system_error>
#include <thread>

#include "core/io/colmap_bridge.h"
#include "core/io/colmap_model.h"
#include "core/io/colmap_progress.h"
#include "core/io/dataset.h"
#include "core/io/transforms_json.h"
#include "core/util/check.h"
#include "core/util/file.h"
#include "core/util/logging.h"

namespace plantnerf {
namespace fs = std::filesystem;

namespace {

using Clock = std::chrono::steady_clock;

double SecondsSince(Clock::time_point start) {
  return std::chrono::duration<double>(Clock::now() - start).count();
}

const std::vector<std::string> kImageExtensions = {".png", ".jpg", ".jpeg",
                                                   ".bmp", ".tif", ".tiff"};

bool IsImageName(const fs::path& path) {
  std::string ext = path.extension().string();
  std::transform(ext.begin(), ext.end(), ext.begin(),
                 [](unsigned char c) { return std::tolower(c); });
  return std::find(kImageExtensions.begin(), kImageExtensions.end(), ext) != kImageExtensions.end();
}

std::vector<std::string> ListImages(const fs::path& dir) {
  std::vector<std::string> names;
  std::error_code ec;
  if (!fs::is_directory(dir, ec)) return names;
  for (const auto& entry : fs::directory_iterator(dir, ec)) {
    if (entry.is_regular_file() && IsImageName(entry.path())) {
      names.push_back(entry.path().filename().string());
    }
  }
  std::sort(names.begin(), names.end());
  return names;
}

// The outcome of one child process.
struct ProcessResult {
  int exit_code = -1;      // exit status, or 128 + signal
  bool timed_out = false;  // killed at the deadline
  double seconds = 0.0;
};

// Runs `args` (args[0] = executable path) with stdout and stderr appended to `log_path`, headless
// (QT_QPA_PLATFORM=offscreen), killing its process group at `deadline`. Calls `on_poll` (if set)
// about every 20 ms while it runs and once after it ended.
ProcessResult RunLogged(const std::vector<std::string>& args, const fs::path& log_path,
                        Clock::time_point deadline, const std::function<void()>& on_poll = {}) {
  THROW_CHECK(!args.empty());
  {
    std::ofstream log(log_path, std::ios::app);
    log << "\n$";
    for (const auto& a : args) log << ' ' << a;
    log << '\n';
  }
  const auto start = Clock::now();
  const pid_t pid = fork();
  if (pid < 0) throw UserError(args[0], "cannot start a process (fork failed)");
  if (pid == 0) {
    setpgid(0, 0);
    const int fd = open(log_path.c_str(), O_WRONLY | O_APPEND | O_CREAT, 0644);
    if (fd >= 0) {
      dup2(fd, STDOUT_FILENO);
      dup2(fd, STDERR_FILENO);
      close(fd);
    }
    const int null_fd = open("/dev/null", O_RDONLY);
    if (null_fd >= 0) dup2(null_fd, STDIN_FILENO);
    setenv("QT_QPA_PLATFORM", "offscreen", 1);
    std::vector<char*> argv;
    for (const auto& a : args) argv.push_back(const_cast<char*>(a.c_str()));
    argv.push_back(nullptr);
    execv(argv[0], argv.data());
    _exit(127);
  }
  ProcessResult result;
  int status = 0;
  while (true) {
    const pid_t r = waitpid(pid, &status, WNOHANG);
    if (r == pid) break;
    if (r < 0 && errno != EINTR) break;
    if (on_poll) on_poll();
    if (Clock::now() >= deadline) {
      kill(-pid, SIGKILL);
      kill(pid, SIGKILL);
      waitpid(pid, &status, 0);
      result.timed_out = true;
      break;
    }
    std::this_thread::sleep_for(std::chrono::milliseconds(20));
  }
  if (WIFEXITED(status)) {
    result.exit_code = WEXITSTATUS(status);
  } else if (WIFSIGNALED(status)) {
    result.exit_code = 128 + WTERMSIG(status);
  }
  if (on_poll) on_poll();
  result.seconds = SecondsSince(start);
  return result;
}

// Statistics of one model (read from COLMAP's binary files).
struct ModelStats {
  fs::path dir;
  int num_registered = 0;
  int num_points = 0;
  double mean_reprojection_error_px = 0.0;
  double mean_track_length = 0.0;
};

ModelStats ComputeStats(const fs::path& dir) {
  const ColmapModel model = ReadColmapModel(dir);
  ModelStats stats;
  stats.dir = dir;
  stats.num_registered = static_cast<int>(model.images.size());
  stats.num_points = static_cast<int>(model.points3D.size());
  double weighted_error = 0.0;
  double observations = 0.0;
  for (const auto& [id, point] : model.points3D) {
    const double n = static_cast<double>(point.track.size());
    if (point.error >= 0.0) weighted_error += point.error * n;
    observations += n;
  }
  if (observations > 0) {
    stats.mean_reprojection_error_px = weighted_error / observations;
    stats.mean_track_length = observations / std::max(1, stats.num_points);
  }
  return stats;
}

std::string ThreadsArg(int num_threads) {
  return std::to_string(num_threads > 0 ? num_threads : -1);
}

// Keeps the frames of `dataset` that <project>/frames/selection.json selected, when the dataset
// has one frame per decoded source frame; points their images at the written frames. Returns
// whether it did.
bool MatchSelectedFrames(const fs::path& project_dir, Dataset* dataset) {
  const fs::path selection_path = project_dir / "frames" / "selection.json";
  std::error_code ec;
  if (!fs::is_regular_file(selection_path, ec)) return false;
  const Json selection = ReadJsonFile(selection_path);
  const std::string where = selection_path.string();
  const Json summary = JsonGet<Json>(selection, "summary", where, "an object");
  const auto decoded = JsonGet<int64_t>(summary, "num_decoded", where + ": summary", "a count");
  if (decoded != static_cast<int64_t>(dataset->frames.size())) {
    LogWarning("pose: {} has {} frames but the selection was made from {}; importing all frames",
               dataset->root.string(), dataset->frames.size(), decoded);
    return false;
  }
  const Json frames = JsonGet<Json>(selection, "frames", where, "an array");
  std::vector<DatasetFrame> kept;
  for (const int64_t index :
       JsonGet<std::vector<int64_t>>(selection, "selected", where, "indices")) {
    if (index < 0 || index >= decoded || index >= static_cast<int64_t>(frames.size())) {
      throw UserError(where, "selected frame index out of range", std::to_string(index),
                      fmt::format("0 … {}", decoded - 1));
    }
    const auto file = JsonGet<std::string>(frames[static_cast<size_t>(index)], "file",
                                           fmt::format("{}: frames[{}]", where, index),
                                           "the written frame's file name");
    DatasetFrame frame = dataset->frames[static_cast<size_t>(index)];
    frame.image_path = fs::absolute(project_dir / "frames" / file);
    frame.name = fs::path(file).stem().string();
    kept.push_back(std::move(frame));
  }
  LogInfo("pose: kept the {} selected of {} known frames", kept.size(), dataset->frames.size());
  dataset->frames = std::move(kept);
  return true;
}

}  // namespace

const OptionTable<ColmapRunnerOptions>& ColmapRunnerOptions::Table() {
  using T = ColmapRunnerOptions;
  namespace r = rules;
  static const OptionTable<T> table =
      OptionTable<T>()
          .Add("colmap_binary", &T::colmap_binary, r::NonEmpty(),
               "COLMAP executable (name or path)", "--colmap")
          .Add("matcher", &T::matcher, r::OneOf({"sequential", "exhaustive"}),
               "first matcher: sequential or exhaustive", "--matcher")
          .Add("exhaustive_fallback", &T::exhaustive_fallback, r::Any<bool>(),
               "retry with exhaustive matching when the first run fails", "--no-exhaustive-fallback")
          .Add("register_remaining", &T::register_remaining, r::Any<bool>(),
               "run COLMAP's image_registrator for frames the mapper left out",
               "--no-register-remaining")
          .Add("sequential_overlap", &T::sequential_overlap, r::Positive(100'000),
               "sequential matching: frames each frame is matched with", "--overlap")
          .Add("camera_model", &T::camera_model,
               r::OneOf({"OPENCV", "PINHOLE", "SIMPLE_PINHOLE", "SIMPLE_RADIAL", "RADIAL"}),
               "COLMAP camera model of the shared camera")
          .Add("single_camera", &T::single_camera, r::Any<bool>(), "one camera for all frames")
          .Add("max_image_size", &T::max_image_size, r::InRange(100, 1 << 16),
               "longer side SIFT sees (pixels; poses stay in full resolution)", "--max-image-size")
          .Add("sift_peak_threshold", &T::sift_peak_threshold,
               {[](double v) { return v > 0.0 && v < 1.0; }, "must lie in (0, 1)"},
               "SIFT detection threshold (lower = more features)", "--sift-peak-threshold")
          .Add("max_num_features", &T::max_num_features, r::InRange(100, 1 << 20),
               "SIFT features per image", "--max-features")
          .Add("min_registered", &T::min_registered, r::InRange(2, 1 << 20),
               "policy: at least this many registered images")
          .Add("max_mean_reprojection_error_px", &T::max_mean_reprojection_error_px,
               r::InHalfOpenRange(0.0, 1e6),
               "fail (or retry) above this mean reprojection error, pixels",
               "--max-reprojection-error")
          .Add("timeout_s", &T::timeout_s, r::InHalfOpenRange(0.0, 1e9),
               "wall-clock limit for COLMAP, seconds", "--timeout")
          .Add("num_threads", &T::num_threads, r::NonNegative(4096),
               "threads COLMAP may use; 0: all cores")
          .Add("mask_dir", &T::mask_dir, r::Any<std::filesystem::path>(),
               "folder of COLMAP feature masks (<image name>.png; black: no features)",
               "--colmap-masks")
          .WrittenWhenSet()
          .Add("domain_size_pooling", &T::domain_size_pooling, r::Any<bool>(),
               "DSP-SIFT descriptors (better matches on thin plant structure)",
               "--no-domain-size-pooling")
          .WrittenWhenSet()
          .Add("guided_matching", &T::guided_matching, r::Any<bool>(),
               "guided matching along the two-view geometry (more inliers)", "--no-guided-matching")
          .WrittenWhenSet()
          .Add("min_pose_inliers", &T::min_pose_inliers, r::InRange(6, 1000),
               "mapper: 2D-3D inliers a frame needs to register", "--min-pose-inliers")
          .WrittenWhenSet()
          .Add("init_min_inliers", &T::init_min_inliers, r::InRange(10, 10000),
               "mapper: inliers of the initial pair")
          .WrittenWhenSet()
          .Add("min_pose_inlier_ratio", &T::min_pose_inlier_ratio,
               {[](double v) { return v > 0.0 && v < 1.0; }, "must lie in (0, 1)"},
               "mapper: inlier ratio a frame's pose needs")
          .WrittenWhenSet();
  return table;
}

bool ColmapRunnerOptions::IsValid(std::string* error) const { return Table().IsValid(*this, error); }

Json ColmapRunnerOptions::ToJson() const { return Table().ToJson(*this); }

void ColmapRunnerOptions::UpdateFromJson(const Json& j, const std::string& context) {
  Table().UpdateFromJson(this, j, context, "COLMAP option");
}

// Every field under its own name (nlohmann's member list: adding a field is one word here).
NLOHMANN_DEFINE_TYPE_NON_INTRUSIVE(ColmapRunSummary, success, matcher, attempts, num_images,
                                   num_registered, num_points, num_models,
                                   mean_reprojection_error_px, mean_track_length, extract_seconds,
                                   match_seconds, map_seconds, total_seconds, model_dir, log_path,
                                   message)

Json ColmapRunSummary::ToJson() const { return Json(*this); }

std::string ColmapRunSummary::BriefReport() const {
  return fmt::format(
      "COLMAP ({} matching, {} attempt{}): {} of {} images registered, {} points, mean "
      "reprojection error {:.3f} px, track length {:.2f}\n"
      "  time: extract {:.1f} s, match {:.1f} s, map {:.1f} s, total {:.1f} s; log: {}{}",
      matcher, attempts, attempts == 1 ? "" : "s", num_registered, num_images, num_points,
      mean_reprojection_error_px, mean_track_length, extract_seconds, match_seconds, map_seconds,
      total_seconds, log_path, message.empty() ? "" : "\n  " + message);
}

std::optional<fs::path> FindColmapBinary(const std::string& binary) {
  auto executable = [](const fs::path& p) {
    std::error_code ec;
    return fs::is_regular_file(p, ec) && access(p.c_str(), X_OK) == 0;
  };
  if (binary.find('/') != std::string::npos) {
    if (executable(binary)) return fs::absolute(binary);
    return std::nullopt;
  }
  const char* path_env = std::getenv("PATH");
  std::string path = path_env != nullptr ? path_env : "/usr/local/bin:/usr/bin:/bin";
  size_t begin = 0;
  while (begin <= path.size()) {
    size_t end = path.find(':', begin);
    if (end == std::string::npos) end = path.size();
    const std::string dir = path.substr(begin, end - begin);
    if (!dir.empty() && executable(fs::path(dir) / binary)) return fs::path(dir) / binary;
    begin = end + 1;
  }
  return std::nullopt;
}

ColmapRunSummary RunColmap(const fs::path& image_dir, const std::vector<std::string>& image_names,
                           const fs::path& workspace_dir, const fs::path& log_path,
                           const ColmapRunnerOptions& options, const ProgressCallback& progress) {
  std::string error;
  if (!options.IsValid(&error)) throw UserError("COLMAP options", error);
  const auto colmap = FindColmapBinary(options.colmap_binary);
  if (!colmap) {
    throw UserError(options.colmap_binary, "COLMAP executable not found", "",
                    "COLMAP 3.8 installed (Debian: apt-get install colmap; scripts/setup-deps) or "
                    "--colmap <path>");
  }
  const std::vector<std::string> names = image_names.empty() ? ListImages(image_dir) : image_names;
  if (names.empty()) {
    throw UserError(image_dir.string(), "no images to pose", "", "a folder of frames (.png/.jpg)");
  }
  if (!options.mask_dir.empty()) {
    std::error_code mask_ec;
    if (!fs::is_directory(options.mask_dir, mask_ec)) {
      throw UserError(options.mask_dir.string(), "COLMAP mask folder not found", "",
                      "a folder holding <image name>.png for each image (black: no features)");
    }
  }
  const auto start = Clock::now();
  const auto deadline = start + std::chrono::duration_cast<Clock::duration>(
                                    std::chrono::duration<double>(options.timeout_s));
  std::error_code ec;
  fs::create_directories(workspace_dir, ec);
  fs::create_directories(log_path.parent_path(), ec);
  const fs::path database = workspace_dir / "database.db";
  fs::remove(database, ec);  // a fresh run: stale features of other frames would be matched too
  const fs::path image_list = workspace_dir / "image_list.txt";
  {
    std::string list;
    for (const auto& n : names) list += n + "\n";
    WriteFileAtomic(image_list, list);
  }

  ColmapRunSummary summary;
  summary.num_images = static_cast<int>(names.size());
  summary.log_path = log_path.string();
  const std::string threads = ThreadsArg(options.num_threads);
  // `step` names the call in errors; `stage` (if set) streams its progress from the log.
  auto run = [&](const std::vector<std::string>& args, const std::string& step,
                 std::optional<ColmapStep> stage = std::nullopt, const std::string& label = "",
                 const std::string& unit = "images") {
    std::vector<std::string> full = {colmap->string()};
    full.insert(full.end(), args.begin(), args.end());
    std::optional<ColmapStepProgress> watch;
    if (stage) watch.emplace(*stage, label, log_path, names.size(), progress, unit);
    const ProcessResult r =
        RunLogged(full, log_path, deadline, watch ? [&] { watch->Poll(); } : std::function<void()>());
    if (r.timed_out) {
      throw UserError("COLMAP " + step,
                      fmt::format("timed out after {:.0f} s (timeout {:.0f} s); log: {}",
                                  SecondsSince(start), options.timeout_s, log_path.string()),
                      "", "a larger timeout, fewer frames, or a smaller max image size");
    }
    return r;
  };
  auto require_ok = [&](const ProcessResult& r, const std::string& step) {
    if (r.exit_code != 0) {
      throw UserError("COLMAP " + step, fmt::format("failed with exit code {}; see the log {}",
                                                    r.exit_code, log_path.string()));
    }
  };

  auto t = Clock::now();
  std::vector<std::string> extract = {"feature_extractor",
                  "--database_path",
                  database.string(),
                  "--image_path",
                  image_dir.string(),
                  "--image_list_path",
                  image_list.string(),
                  "--ImageReader.single_camera",
                  options.single_camera ? "1" : "0",
                  "--ImageReader.camera_model",
                  options.camera_model,
                  "--SiftExtraction.use_gpu",
                  "0",
                  "--SiftExtraction.num_threads",
                  threads,
                  "--SiftExtraction.max_image_size",
                  std::to_string(options.max_image_size),
                  "--SiftExtraction.max_num_features",
                  std::to_string(options.max_num_features),
                  "--SiftExtraction.peak_threshold",
                  fmt::format("{}", options.sift_peak_threshold)};
  if (options.domain_size_pooling) {
    extract.insert(extract.end(), {"--SiftExtraction.domain_size_pooling", "1"});
  }
  if (!options.mask_dir.empty()) {
    extract.insert(extract.end(),
                   {"--ImageReader.mask_path", fs::absolute(options.mask_dir).string()});
  }
  require_ok(run(extract, "feature_extractor", ColmapStep::kExtract, "COLMAP extract"),
             "feature_extractor");
  summary.extract_seconds = SecondsSince(t);

  std::vector<std::string> matchers = {options.matcher};
  if (options.matcher == "sequential" && options.exhaustive_fallback)
    matchers.push_back("exhaustive");
  std::string last_problem;
  for (const std::string& matcher : matchers) {
    ++summary.attempts;
    t = Clock::now();
    std::vector<std::string> match_args = {matcher + "_matcher",
                                           "--database_path",
                                           database.string(),
                                           "--SiftMatching.use_gpu",
                                           "0",
                                           "--SiftMatching.num_threads",
                                           threads,
                                           "--SiftMatching.guided_matching",
                                           options.guided_matching ? "1" : "0"};
    if (matcher == "sequential") {
      match_args.insert(match_args.end(),
                        {"--SequentialMatching.overlap", std::to_string(options.sequential_overlap),
                         "--SequentialMatching.loop_detection", "0"});
    }
    require_ok(run(match_args, matcher + "_matcher", ColmapStep::kMatch,
                   fmt::format("COLMAP match ({})", matcher),
                   matcher == "exhaustive" ? "blocks" : "images"),
               matcher + "_matcher");
    summary.match_seconds += SecondsSince(t);

    t = Clock::now();
    const fs::path sparse = workspace_dir / ("sparse_" + matcher);
    const fs::path sparse_txt = workspace_dir / ("sparse_" + matcher + "_txt");
    fs::remove_all(sparse, ec);
    fs::remove_all(sparse_txt, ec);
    fs::create_directories(sparse, ec);
    const ProcessResult mapped =
        run({"mapper", "--database_path", database.string(), "--image_path", image_dir.string(),
             "--image_list_path", image_list.string(), "--output_path", sparse.string(),
             "--Mapper.num_threads", threads, "--Mapper.abs_pose_min_num_inliers",
             std::to_string(options.min_pose_inliers), "--Mapper.init_min_num_inliers",
             std::to_string(options.init_min_inliers), "--Mapper.abs_pose_min_inlier_ratio",
             fmt::format("{}", options.min_pose_inlier_ratio)},
            "mapper", ColmapStep::kRegister, "COLMAP registered");
    // The mapper exits non-zero when it builds no model at all; that is a policy failure.
    std::vector<ModelStats> models;
    for (const auto& entry : fs::directory_iterator(sparse, ec)) {
      if (entry.is_directory() && IsColmapModelDir(entry.path())) {
        models.push_back(ComputeStats(entry.path()));
      }
    }
    std::sort(models.begin(), models.end(), [](const ModelStats& a, const ModelStats& b) {
      if (a.num_registered != b.num_registered) return a.num_registered > b.num_registered;
      return a.dir < b.dir;
    });
    ModelStats best = models.empty() ? ModelStats{} : models.front();
    if (options.register_remaining && !models.empty() &&
        best.num_registered < static_cast<int>(names.size())) {
      // The frames the mapper left out, registered against the chosen model, then one bundle
      // adjustment; kept when it registered more.
      const fs::path reg = workspace_dir / ("sparse_" + matcher + "_registrator");
      fs::remove_all(reg, ec);
      fs::create_directories(reg, ec);
      const ProcessResult r =
          run({"image_registrator", "--database_path", database.string(), "--input_path",
               best.dir.string(), "--output_path", reg.string(), "--Mapper.num_threads", threads,
               "--Mapper.abs_pose_min_num_inliers", std::to_string(options.min_pose_inliers),
               "--Mapper.abs_pose_min_inlier_ratio", fmt::format("{}", options.min_pose_inlier_ratio)},
              "image_registrator", ColmapStep::kRegister, "COLMAP image_registrator");
      if (r.exit_code == 0 && IsColmapModelDir(reg) &&
          run({"bundle_adjuster", "--input_path", reg.string(), "--output_path", reg.string()},
              "bundle_adjuster")
                  .exit_code == 0) {
        const ModelStats more = ComputeStats(reg);
        LogInfo("COLMAP: image_registrator: {} -> {} of {} frames registered", best.num_registered,
                more.num_registered, names.size());
        if (more.num_registered > best.num_registered) best = more;
      }
    }
    if (!models.empty()) {
      // The chosen model also as text (for people and other tools), beside the binary one.
      const fs::path txt = sparse_txt / best.dir.filename();
      fs::create_directories(txt, ec);
      require_ok(run({"model_converter", "--input_path", best.dir.string(), "--output_path",
                      txt.string(), "--output_type", "TXT"},
                     "model_converter"),
                 "model_converter");
      for (const char* file : {"cameras.bin", "images.bin", "points3D.bin"}) {
        fs::copy_file(best.dir / file, txt / file, fs::copy_options::overwrite_existing, ec);
      }
      best.dir = txt;
    }
    summary.map_seconds += SecondsSince(t);
    // This attempt's numbers into the summary.
    const auto keep_attempt = [&] {
      summary.matcher = matcher;
      summary.num_models = static_cast<int>(models.size());
      summary.num_registered = best.num_registered;
      summary.num_points = best.num_points;
      summary.mean_reprojection_error_px = best.mean_reprojection_error_px;
      summary.mean_track_length = best.mean_track_length;
      summary.model_dir = models.empty() ? "" : best.dir.string();
    };
    // Keep the best attempt's numbers (the last attempt wins ties).
    if (models.empty() ? summary.num_registered == 0
                       : best.num_registered >= summary.num_registered) {
      keep_attempt();
    }
    if (models.empty()) {
      last_problem = fmt::format("{} matching: the mapper built no model (exit code {})", matcher,
                                 mapped.exit_code);
    } else if (best.num_registered < options.min_registered) {
      last_problem = fmt::format("{} matching: only {} of {} frames registered (need {})", matcher,
                                 best.num_registered, names.size(), options.min_registered);
    } else if (best.mean_reprojection_error_px > options.max_mean_reprojection_error_px) {
      last_problem =
          fmt::format("{} matching: mean reprojection error {:.2f} px > {:.2f} px", matcher,
                      best.mean_reprojection_error_px, options.max_mean_reprojection_error_px);
    } else {
      keep_attempt();
      summary.success = true;
      last_problem.clear();
      break;
    }
    LogWarning("COLMAP: {}", last_problem);
  }
  summary.total_seconds = SecondsSince(start);
  if (!summary.success) {
    summary.message = fmt::format(
        "structure from motion failed: {} of {} frames registered ({}). Try more frames "
        "(plantnerf select -n 40), slower camera motion, or more texture in view (a patterned "
        "background or mat); COLMAP's log: {}",
        summary.num_registered, summary.num_images, last_problem, log_path.string());
  } else if (summary.num_registered < summary.num_images) {
    summary.message = fmt::format("{} of {} frames could not be registered and have no pose",
                                  summary.num_images - summary.num_registered, summary.num_images);
  }
  return summary;
}

const OptionTable<PoseStageOptions>& PoseStageOptions::Table() {
  using T = PoseStageOptions;
  static const OptionTable<T> table =
      OptionTable<T>()
          .Add("known_poses", &T::known_poses, rules::Any<fs::path>(),
               "import known poses from this dataset (transforms.json, COLMAP model, ROMI scan) "
               "instead of running COLMAP",
               "--from")
          .Add("match_selected_frames", &T::match_selected_frames, rules::Any<bool>(),
               "keep only the frames of frames/selection.json when importing")
          .Add("force_colmap", &T::force_colmap, rules::Any<bool>(),
               "run COLMAP even when the project folder holds known poses", "--force-colmap")
          .Add("bridge_frames_per_gap", &T::bridge_frames_per_gap, rules::NonNegative(100),
               "video frames from each gap between selected frames that join COLMAP (not the "
               "posed frames); 0: none",
               "--bridge");
  return table;
}

bool PoseStageOptions::IsValid(std::string* error) const {
  return Table().IsValid(*this, error) && colmap.IsValid(error);
}

Json PoseStageSummary::ToJson() const {
  Json j{{"method", method},
         {"imported_from", imported_from},
         {"imported_format", imported_format},
         {"transforms_path", transforms_path},
         {"num_frames", num_frames},
         {"num_selected", num_selected},
         {"num_bridge_frames", num_bridge_frames},
         {"matched_selection", matched_selection}};
  j["colmap"] = colmap ? colmap->ToJson() : Json(nullptr);
  return j;
}

std::string PoseStageSummary::BriefReport() const {
  std::string text;
  if (method == "import") {
    text = fmt::format("imported {} posed frames ({}) from {}{}", num_frames, imported_format,
                       imported_from,
                       matched_selection ? " (the frames of frames/selection.json)" : "");
  } else {
    text = fmt::format("posed {} of {} frames with COLMAP", num_frames, num_selected);
    if (num_bridge_frames > 0) {
      text += fmt::format(" (and {} bridge frames from the video between them)", num_bridge_frames);
    }
    if (colmap) text += "\n  " + colmap->BriefReport();
  }
  return text + "\n  wrote " + transforms_path;
}

std::pair<fs::path, std::vector<std::string>> FindProjectImages(const fs::path& project_dir) {
  for (const char* sub : {"frames", "images"}) {
    const fs::path dir = project_dir / sub;
    auto names = ListImages(dir);
    if (!names.empty()) return {dir, names};
  }
  throw UserError(project_dir.string(), "the project has no frames to pose", "",
                  "images in <project>/frames/ (plantnerf select) or <project>/images/");
}

PoseStageSummary EstimateProjectPoses(const fs::path& project_dir,
                                      const PoseStageOptions& options,
                                      const ProgressCallback& progress) {
  std::string error;
  if (!options.IsValid(&error)) throw UserError("pose options", error);
  RequireDirectory(project_dir, "project folder");
  const fs::path poses_dir = project_dir / "poses";
  const fs::path transforms = poses_dir / "transforms.json";
  PoseStageSummary summary;
  summary.transforms_path = transforms.string();

  // Known poses: an explicit dataset, or one in the project folder itself.
  fs::path known = options.known_poses;
  if (known.empty() && !options.force_colmap && !DetectDatasetFormat(project_dir).empty()) {
    known = project_dir;
  }
  if (!known.empty()) {
    const std::string format = DetectDatasetFormat(known);
    if (format.empty()) {
      throw UserError(known.string(), "no known poses found", "",
                      "a transforms.json, a COLMAP model (sparse/0) or a ROMI scan folder");
    }
    Dataset dataset = LoadDataset(known);
    summary.matched_selection =
        options.match_selected_frames && MatchSelectedFrames(project_dir, &dataset);
    WriteTransformsJson(dataset, transforms);
    summary.method = "import";
    summary.imported_from = known.string();
    summary.imported_format = format;
    summary.num_frames = static_cast<int>(dataset.frames.size());
    LogInfo("pose: imported {} frames ({}) from {}", summary.num_frames, format, known.string());
    std::error_code frames_ec;
    if (!summary.matched_selection && known != project_dir &&
        fs::is_directory(project_dir / "frames", frames_ec)) {
      LogWarning("pose: the project's own frames ({}) are not used: the poses and images are the "
                 "{} frames of {}", (project_dir / "frames").string(), summary.num_frames,
                 known.string());
    }
    WriteJsonFile(poses_dir / "pose_summary.json", summary.ToJson());
    return summary;
  }

  const auto [image_dir, names] = FindProjectImages(project_dir);
  std::error_code ec;
  fs::create_directories(poses_dir, ec);
  fs::remove(poses_dir / "colmap.log", ec);
  // Bridge frames from the video between the selected frames (structure from motion only).
  const std::optional<BridgeFrames> bridge =
      image_dir.filename() == "frames"
          ? PrepareBridgeFrames(image_dir, names, poses_dir / "colmap",
                                options.bridge_frames_per_gap)
          : std::nullopt;
  const fs::path colmap_images = bridge ? bridge->image_dir : fs::absolute(image_dir);
  const std::vector<std::string>& colmap_names = bridge ? bridge->names : names;
  LogInfo("pose: running COLMAP on {} frames in {} (log: {})", colmap_names.size(),
          colmap_images.string(), (poses_dir / "colmap.log").string());
  ColmapRunSummary run = RunColmap(colmap_images, colmap_names, poses_dir / "colmap",
                                   poses_dir / "colmap.log", options.colmap, progress);
  summary.method = "colmap";
  summary.num_selected = static_cast<int>(names.size());
  summary.num_bridge_frames = bridge ? bridge->num_bridge : 0;
  summary.colmap = run;
  WriteJsonFile(poses_dir / "pose_summary.json", summary.ToJson());
  if (!run.success) throw UserError(project_dir.string(), run.message);

  // The chosen model as text in poses/sparse/, and transforms.json through the dataset reader.
  const fs::path model_out = poses_dir / "sparse";
  fs::remove_all(model_out, ec);
  fs::create_directories(model_out, ec);
  for (const char* file :
       {"cameras.txt", "images.txt", "points3D.txt", "cameras.bin", "images.bin", "points3D.bin"}) {
    fs::copy_file(fs::path(run.model_dir) / file, model_out / file,
                  fs::copy_options::overwrite_existing, ec);
    if (ec) throw UserError((model_out / file).string(), "cannot write", ec.message());
  }
  LoadDatasetOptions load;
  load.image_dir = colmap_images;
  Dataset dataset = LoadDataset(model_out, load);
  if (bridge) {
    // Only the selected frames are posed frames of the project.
    std::vector<DatasetFrame> kept;
    for (DatasetFrame& f : dataset.frames) {
      const std::string file = f.image_path.filename().string();
      if (bridge->selected.count(file) == 0) continue;
      f.image_path = fs::absolute(image_dir) / file;
      kept.push_back(std::move(f));
    }
    dataset.frames = std::move(kept);
    const int missing = summary.num_selected - static_cast<int>(dataset.frames.size());
    run.message = missing > 0 ? fmt::format("{} of {} selected frames could not be registered and "
                                            "have no pose",
                                            missing, summary.num_selected)
                              : "";
    summary.colmap = run;
    if (static_cast<int>(dataset.frames.size()) < options.colmap.min_registered) {
      WriteJsonFile(poses_dir / "pose_summary.json", summary.ToJson());
      throw UserError(project_dir.string(),
                      fmt::format("structure from motion failed: {} of {} selected frames "
                                  "registered (need {}). Try more frames (plantnerf select -n 40), "
                                  "slower camera motion, or more texture in view",
                                  dataset.frames.size(), summary.num_selected,
                                  options.colmap.min_registered));
    }
  }
  WriteTransformsJson(dataset, transforms);
  summary.num_frames = static_cast<int>(dataset.frames.size());
  WriteJsonFile(poses_dir / "pose_summary.json", summary.ToJson());
  if (!run.message.empty()) LogWarning("pose: {}", run.message);
  return summary;
}

}  // namespace plantnerf
