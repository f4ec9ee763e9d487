// COLMAP's log parsed into progress lines (extract n/N, match n/N, registered n/N), from lines
// in COLMAP 3.8's formats (plain and with a glog prefix), and the follower of a growing log.
#include "core/io/colmap_progress.h"

#include <gtest/gtest.h>

#include <fstream>

#include "tests/testing.h"

namespace plantnerf {
namespace {
namespace fs = std::filesystem;

TEST(ColmapLogProgress, ExtractCountsProcessedFiles) {
  ColmapLogProgress p(ColmapStep::kExtract, 30);
  EXPECT_EQ(p.total(), 30);
  EXPECT_FALSE(p.FeedLine("Feature extraction"));
  EXPECT_TRUE(p.FeedLine("Processed file [1/30]"));
  EXPECT_FALSE(p.FeedLine("  Name:            00000_rgb.png"));
  EXPECT_TRUE(p.FeedLine("I1221 13:00:01.123 4242 feature_extraction.cc:250] Processed file [7/30]"));
  EXPECT_EQ(p.done(), 7);
  EXPECT_EQ(p.total(), 30);
  // Files are processed by several threads: a late lower index does not move the count back.
  EXPECT_FALSE(p.FeedLine("Processed file [5/30]"));
  EXPECT_EQ(p.done(), 7);
  EXPECT_FALSE(p.FeedLine("Processed file [x/30]"));
}

TEST(ColmapLogProgress, SequentialAndExhaustiveMatching) {
  ColmapLogProgress seq(ColmapStep::kMatch);
  EXPECT_EQ(seq.total(), 0);
  EXPECT_TRUE(seq.FeedLine("Matching image [3/30] in 0.512s"));
  EXPECT_EQ(seq.done(), 3);
  EXPECT_EQ(seq.total(), 30);
  EXPECT_EQ(seq.unit(), "images");

  ColmapLogProgress ex(ColmapStep::kMatch);
  EXPECT_TRUE(ex.FeedLine("Matching block [1/2, 2/2] in 3.1s"));
  EXPECT_EQ(ex.unit(), "blocks");
  EXPECT_EQ(ex.total(), 4);
  EXPECT_EQ(ex.done(), 2);
  EXPECT_TRUE(ex.FeedLine("Matching block [2/2, 2/2]"));
  EXPECT_EQ(ex.done(), 4);
}

TEST(ColmapLogProgress, RegisteredCountsSuccessesOfTheLargestModel) {
  ColmapLogProgress p(ColmapStep::kRegister, 30);
  EXPECT_EQ(p.done(), 0);
  EXPECT_EQ(p.total(), 30);
  EXPECT_TRUE(p.FeedLine("Initializing with image pair #5 and #6"));
  EXPECT_EQ(p.done(), 2);
  p.FeedLine("Registering image #7 (3)");
  EXPECT_EQ(p.done(), 2);  // not yet: it may fail
  p.FeedLine("  => Image sees 200 / 1400 points");
  p.FeedLine("  => Continued observations: 180");
  EXPECT_EQ(p.done(), 3);
  p.FeedLine("Registering image #9 (4)");
  p.FeedLine("  => Image sees 10 / 900 points");
  p.FeedLine("  => Could not register, trying another image.");
  p.FeedLine("  => Continued observations: 5");  // of an unrelated later step: no effect
  EXPECT_EQ(p.done(), 3);
  p.FeedLine("I1221 13:00:05.000 1 incremental_mapper.cc:1] Registering image #8 (4)");
  p.FeedLine("  => Continued observations: 120");
  EXPECT_EQ(p.done(), 4);
  // A second, smaller model: the count stays at the largest model's.
  EXPECT_FALSE(p.FeedLine("Initializing with image pair #20 and #21"));
  p.FeedLine("Registering image #22 (3)");
  p.FeedLine("  => Continued observations: 50");
  EXPECT_EQ(p.done(), 4);
  EXPECT_EQ(ColmapStepName(ColmapStep::kRegister), "register");
}

void Append(const fs::path& path, const std::string& text) {
  std::ofstream out(path, std::ios::app | std::ios::binary);
  out << text;
}

TEST(LogFollower, ReadsOnlyNewCompleteLines) {
  testing::TempDir tmp;
  const fs::path log = tmp / "colmap.log";
  Append(log, "old line of an earlier step\n");
  LogFollower follow(log);
  EXPECT_TRUE(follow.ReadNewLines().empty());
  Append(log, "Processed file [1/3]\nProcessed file [2/3]\nProcessed fi");
  EXPECT_EQ(follow.ReadNewLines(), (std::vector<std::string>{"Processed file [1/3]", "Processed file [2/3]"}));
  Append(log, "le [3/3]\r\n");
  EXPECT_EQ(follow.ReadNewLines(), std::vector<std::string>{"Processed file [3/3]"});
  Append(log, "Elapsed time");
  EXPECT_TRUE(follow.ReadNewLines().empty());
  EXPECT_EQ(follow.ReadNewLines(true), std::vector<std::string>{"Elapsed time"});
  // A log that does not exist yet is read from its start once it does.
  LogFollower later(tmp / "new.log");
  EXPECT_TRUE(later.ReadNewLines().empty());
  Append(tmp / "new.log", "a\n");
  EXPECT_EQ(later.ReadNewLines(), std::vector<std::string>{"a"});
}

TEST(ColmapStepProgress, ReportsTheParsedCountThroughTheCallback) {
  testing::TempDir tmp;
  const fs::path log = tmp / "colmap.log";
  Append(log, "");
  std::vector<ProgressState> states;
  {
    ColmapStepProgress progress(ColmapStep::kExtract, "COLMAP extract", log, 4,
                                [&](const ProgressState& s) { states.push_back(s); });
    Append(log, "Processed file [1/4]\nProcessed file [2/4]\n");
    progress.Poll();
    EXPECT_EQ(progress.done(), 2);
    Append(log, "Processed file [3/4]\nProcessed file [4/4]");  // no newline: the end flushes it
  }
  ASSERT_FALSE(states.empty());
  EXPECT_EQ(states.back().label, "COLMAP extract");
  EXPECT_EQ(states.back().done, 4);
  EXPECT_EQ(states.back().total, 4);
  EXPECT_TRUE(states.back().finished);
  EXPECT_EQ(states.back().unit, "images");
}

}  // namespace
}  // namespace plantnerf
