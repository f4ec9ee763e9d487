// Progress of a running COLMAP step, read from the log it writes: the feature extractor's
// "Processed file [i/N]", the matchers' "Matching image [i/N]" (sequential, vocabulary tree) and
// "Matching block [a/A, b/B]" (exhaustive), the mapper's "Initializing with image pair" and
// "Registering image #id (n)" headings. Lines may carry a glog prefix ("I1221 13:00:00 … ] ").
//
//   ColmapLogProgress parse(ColmapStep::kRegister, num_images);
//   LogFollower follow(log_path);           // from the log's current end
//   … while COLMAP runs: for (line : follow.ReadNewLines()) if (parse.FeedLine(line)) report(…);
#pragma once

#include <chrono>
#include <cstdint>
#include <filesystem>
#include <string>
#include <string_view>
#include <vector>

#include "core/util/progress.h"

namespace plantnerf {

// The COLMAP steps that report progress.
enum class ColmapStep {
  kExtract,   // feature_extractor: images done / images
  kMatch,     // *_matcher: images (or exhaustive blocks) done / total
  kRegister,  // mapper (and image_registrator): images registered in the largest model / images
};

// "extract", "match" or "register".
std::string ColmapStepName(ColmapStep step);

// Parses one COLMAP step's log lines into a count done of a total.
class ColmapLogProgress {
 public:
  // `total` is the count when the log does not say it (the images given to the mapper); 0 when
  // unknown.
  explicit ColmapLogProgress(ColmapStep step, int64_t total = 0);

  // Reads one line (without its newline). Returns true when done() or total() changed.
  bool FeedLine(std::string_view line);

  // Units finished: images extracted or matched, matching blocks done, or images registered in
  // the largest model so far (a new model after a failed one starts from its initial pair).
  int64_t done() const { return done_; }
  // Units in all (0 when unknown).
  int64_t total() const { return total_; }
  // The unit: "images", or "blocks" for exhaustive matching.
  const std::string& unit() const { return unit_; }

 private:
  ColmapStep step_;
  int64_t done_ = 0;
  int64_t total_ = 0;
  int64_t model_registered_ = 0;  // images registered in the model being built
  int64_t pending_ = 0;           // the count if the image being registered succeeds (0: none)
  std::string unit_ = "images";
};

// Follows a growing text file (a log another process appends to): each call returns the complete
// lines written since the last call. Starts at the file's end at construction (or 0 when it does
// not exist yet), so earlier steps' lines are not read again.
class LogFollower {
 public:
  explicit LogFollower(std::filesystem::path path);
  // The lines completed since the last call (a trailing partial line waits for its newline;
  // `flush` returns it too, for the end of the process). '\r' also ends a line.
  std::vector<std::string> ReadNewLines(bool flush = false);

 private:
  std::filesystem::path path_;
  uint64_t offset_ = 0;
  std::string partial_;
};

// One COLMAP call's progress line: follows its log, parses it and reports through a
// ProgressReporter (label e.g. "COLMAP extract", unit images), which prints a bar or lines, or
// calls `callback` when set. Reads the log at most every 200 ms.
class ColmapStepProgress {
 public:
  // `num_images` is the total of extract and register (match takes its total from the log);
  // `unit` is "images", or "blocks" for exhaustive matching.
  ColmapStepProgress(ColmapStep step, const std::string& label,
                     const std::filesystem::path& log_path, int64_t num_images,
                     ProgressCallback callback, const std::string& unit = "images");
  // Reads the rest of the log and finishes the reporter.
  ~ColmapStepProgress();
  ColmapStepProgress(const ColmapStepProgress&) = delete;
  ColmapStepProgress& operator=(const ColmapStepProgress&) = delete;

  // Reads the lines COLMAP wrote since the last poll and updates the line (throttled).
  void Poll();
  // The parsed count so far.
  int64_t done() const { return parser_.done(); }

 private:
  void Read(bool flush);

  ColmapLogProgress parser_;
  LogFollower follower_;
  ProgressReporter reporter_;
  std::chrono::steady_clock::time_point last_read_{};
};

}  // namespace plantnerf
