#include "core/frames/select_frames.h"

#include <chrono>
#include <opencv2/imgcodecs.hpp>
#include <regex>
#include <set>
#include <system_error>

#include "core/frames/frame_scores.h"
#include "core/frames/frame_source.h"
#include "core/util/check.h"
#include "core/util/file.h"
#include "core/util/logging.h"

namespace plantnerf::frames {
namespace fs = std::filesystem;

namespace {

using Clock = std::chrono::steady_clock;

double SecondsSince(Clock::time_point start) {
  return std::chrono::duration<double>(Clock::now() - start).count();
}

Json DecisionToJson(const FrameDecision& d, const std::string& file) {
  Json j{
      {"index", d.raw.index},
      {"kept", d.verdict == FrameVerdict::kKept},
      {"reason", VerdictName(d.verdict)},
      {"score", d.score},
      {"raw",
       {{"sharpness", d.raw.sharpness},
        {"motion", d.raw.has_previous ? Json(d.raw.motion) : Json(nullptr)},
        {"motion_p90", d.raw.has_previous ? Json(d.raw.motion_p90) : Json(nullptr)},
        {"coverage", d.raw.has_previous ? Json(d.raw.coverage) : Json(nullptr)},
        {"step_homography", d.raw.has_previous ? Json(d.raw.step_homography) : Json(nullptr)}}},
      {"normalized", {{"sharpness", d.sharpness}, {"motion", d.motion}, {"coverage", d.coverage}}}};
  if (!file.empty()) j["file"] = file;
  if (d.kept_by_relaxed_nms) j["kept_by_relaxed_nms"] = true;
  if (d.kept_for_spacing) j["kept_for_spacing"] = true;
  return j;
}

// Writes the kept frames: a second sequential decode pass (compressed video cannot be seeked
// reliably, and keeping every full-size frame in memory does not scale to long 1080p videos).
void WriteKeptFrames(const fs::path& input, const fs::path& output_dir,
                     const std::vector<int64_t>& kept, const std::string& format) {
  auto source = OpenFrameSource(input);
  const std::set<int64_t> wanted(kept.begin(), kept.end());
  const int64_t last = kept.empty() ? -1 : kept.back();
  const std::vector<int> params = format == "jpg"
                                      ? std::vector<int>{cv::IMWRITE_JPEG_QUALITY, 95}
                                      : std::vector<int>{cv::IMWRITE_PNG_COMPRESSION, 1};
  cv::Mat frame;
  if (!source->FramePath(0).empty()) {
    // An image folder: read only the kept images.
    for (int64_t index : kept) {
      const fs::path path = source->FramePath(index);
      frame = cv::imread(path.string(), cv::IMREAD_COLOR);
      if (frame.empty()) throw UserError(path.string(), "cannot decode image (second pass)");
      AtomicFile file(output_dir / FrameFileName(index, format));
      if (!cv::imwrite(file.temp_path().string(), frame, params)) {
        throw UserError(file.path().string(), "cannot write the frame image", "",
                        "a writable output folder");
      }
      file.Commit();
    }
    return;
  }
  for (int64_t index = 0; index <= last; ++index) {
    if (!source->Next(&frame)) {
      throw UserError(input.string(), "the second decoding pass ended early",
                      fmt::format("{} frames", index), fmt::format("{} frames", last + 1));
    }
    if (wanted.count(index) == 0) continue;
    AtomicFile file(output_dir / FrameFileName(index, format));
    if (!cv::imwrite(file.temp_path().string(), frame, params)) {
      throw UserError(file.path().string(), "cannot write the frame image", "",
                      "a writable output folder");
    }
    file.Commit();
  }
}

// Removes frame images of an earlier run (NNNNNN.png / .jpg) that are not selected now.
void RemoveStaleFrames(const fs::path& output_dir, const std::set<std::string>& keep) {
  static const std::regex kFramePattern(R"(\d{6}\.(png|jpg))");
  std::error_code ec;
  for (const auto& entry : fs::directory_iterator(output_dir, ec)) {
    const std::string name = entry.path().filename().string();
    if (entry.is_regular_file() && std::regex_match(name, kFramePattern) && keep.count(name) == 0) {
      fs::remove(entry.path(), ec);
    }
  }
}

}  // namespace

std::string FrameFileName(int64_t index, const std::string& format) {
  return fmt::format("{:06d}.{}", index, format);
}

Json FrameSelectionSummary::ToJson() const {
  return Json{{"source", source},
              {"source_description", source_description},
              {"output_dir", output_dir},
              {"strategy", strategy},
              {"num_decoded", num_decoded},
              {"num_requested", num_requested},
              {"num_selected", num_selected},
              {"num_duplicates", num_duplicates},
              {"num_blurred", num_blurred},
              {"nms_relaxed", nms_relaxed},
              {"max_gap", max_gap},
              {"spacing_added", spacing_added},
              {"widest_gap", widest_gap},
              {"width", width},
              {"height", height},
              {"decode_seconds", decode_seconds},
              {"score_seconds", score_seconds},
              {"write_seconds", write_seconds},
              {"total_seconds", total_seconds},
              {"scoring_frames_per_second", scoring_frames_per_second},
              {"num_threads", num_threads},
              {"selected", selected},
              {"message", message}};
}

std::string FrameSelectionSummary::BriefReport() const {
  std::string text = fmt::format(
      "selected {} of {} frames ({}) from {}\n"
      "  dropped: {} duplicates, {} blurred{}; widest gap {} frames (at most {}, {} added to "
      "keep it)\n"
      "  scoring: {:.1f} frames/s at {}x{} on {} threads (decode {:.2f} s, score {:.2f} s), "
      "total {:.2f} s\n"
      "  written to {}",
      num_selected, num_decoded, strategy, source, num_duplicates, num_blurred,
      nms_relaxed ? ", NMS relaxed to reach N" : "", widest_gap, max_gap, spacing_added,
      scoring_frames_per_second, width, height,
      num_threads, decode_seconds, score_seconds, total_seconds, output_dir);
  if (!message.empty()) text += "\n  warning: " + message;
  return text;
}

FrameSelectionSummary SelectFrames(const fs::path& input, const fs::path& output_dir,
                                   const FrameSelectionOptions& options,
                                   ProgressCallback progress) {
  std::string error;
  if (!options.IsValid(&error)) throw UserError("frame selection options", error);
  const auto start = Clock::now();

  auto source = OpenFrameSource(input);
  FrameSelectionSummary summary;
  summary.source = input.string();
  summary.source_description = source->Describe();
  summary.output_dir = output_dir.string();
  summary.strategy = StrategyName(options.strategy);
  summary.num_requested = options.num_frames;
  LogInfo("frame selection: {}", summary.source_description);

  ScoringStats stats;
  std::vector<RawFrameScores> scores;
  {
    ProgressReporter reporter("decode + score", source->AnnouncedFrameCount(), "frames", progress);
    scores = ScoreFrames(source.get(), options, &reporter, &stats);
    reporter.SetTotal(stats.num_frames);
    reporter.Finish();
  }
  summary.num_decoded = stats.num_frames;
  summary.width = stats.width;
  summary.height = stats.height;
  summary.decode_seconds = stats.decode_seconds;
  summary.score_seconds = stats.score_seconds;
  summary.num_threads = stats.num_threads;
  summary.scoring_frames_per_second =
      stats.total_seconds > 0 ? static_cast<double>(stats.num_frames) / stats.total_seconds : 0.0;
  if (source->AnnouncedFrameCount() > 0 && source->AnnouncedFrameCount() != stats.num_frames) {
    LogWarning("{}: the header announces {} frames but {} were decoded", input.string(),
               source->AnnouncedFrameCount(), stats.num_frames);
  }
  source.reset();

  const SelectionResult result = SelectFromScores(scores, options);
  summary.num_duplicates = result.num_duplicates;
  summary.num_blurred = result.num_blurred;
  summary.nms_relaxed = result.nms_relaxed;
  summary.max_gap = result.max_gap;
  summary.spacing_added = result.spacing_added;
  summary.widest_gap = result.widest_gap;
  summary.message = result.message;
  summary.selected = result.kept;
  summary.num_selected = static_cast<int>(result.kept.size());
  if (!result.message.empty()) LogWarning("frame selection: {}", result.message);

  const auto write_start = Clock::now();
  std::error_code ec;
  fs::create_directories(output_dir, ec);
  if (ec) {
    throw UserError(output_dir.string(), "cannot create the output folder", ec.message(),
                    "a writable path");
  }
  WriteKeptFrames(input, output_dir, result.kept, options.image_format);
  std::set<std::string> kept_names;
  Json frames = Json::array();
  for (const auto& d : result.decisions) {
    std::string file;
    if (d.verdict == FrameVerdict::kKept) {
      file = FrameFileName(d.raw.index, options.image_format);
      kept_names.insert(file);
    }
    frames.push_back(DecisionToJson(d, file));
  }
  RemoveStaleFrames(output_dir, kept_names);
  summary.write_seconds = SecondsSince(write_start);
  summary.total_seconds = SecondsSince(start);

  Json selection{{"format", "plantnerf-frame-selection"},
                 {"version", 1},
                 {"source", summary.source},
                 {"options", options.ToJson()},
                 {"summary", summary.ToJson()},
                 {"selected", result.kept},
                 {"frames", std::move(frames)}};
  WriteJsonFile(output_dir / "selection.json", selection);
  LogInfo("frame selection: kept {} of {} frames -> {}", summary.num_selected, summary.num_decoded,
          output_dir.string());
  return summary;
}

}  // namespace plantnerf::frames
