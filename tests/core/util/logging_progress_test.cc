#include <gtest/gtest.h>

#include <thread>
#include <vector>

#include "core/util/logging.h"
#include "core/util/progress.h"

namespace plantnerf {
namespace {

TEST(Logging, SinkCapturesLinesAtOrAboveMinLevel) {
  std::vector<std::pair<LogLevel, std::string>> lines;
  {
    ScopedLogSink sink([&](LogLevel l, const std::string& m) { lines.emplace_back(l, m); });
    SetMinLogLevel(LogLevel::kInfo);
    LogDebug("hidden {}", 1);
    LogInfo("trained {} iterations", 10);
    LogWarning("careful");
    LogError("bad {}", "thing");
  }
  ASSERT_EQ(lines.size(), 3u);
  EXPECT_EQ(lines[0].first, LogLevel::kInfo);
  EXPECT_EQ(lines[0].second, "trained 10 iterations");
  EXPECT_EQ(lines[2].second, "bad thing");
  EXPECT_STREQ(LogLevelName(LogLevel::kWarning), "warning");
}

TEST(Logging, SinkIsThreadSafe) {
  int count = 0;  // protected by the facade's mutex
  ScopedLogSink sink([&](LogLevel, const std::string&) { ++count; });
  std::vector<std::thread> threads;
  for (int t = 0; t < 4; ++t) {
    threads.emplace_back([] {
      for (int i = 0; i < 1000; ++i) LogInfo("x {}", i);
    });
  }
  for (auto& t : threads) t.join();
  EXPECT_EQ(count, 4000);
}

TEST(Progress, CallbackSeesMonotoneProgressAndFinish) {
  std::vector<ProgressState> states;
  {
    ProgressReporter progress("decode", 100, "frames",
                              [&](const ProgressState& s) { states.push_back(s); });
    for (int i = 0; i < 100; ++i) progress.Add();
  }
  ASSERT_FALSE(states.empty());
  EXPECT_TRUE(states.back().finished);
  EXPECT_EQ(states.back().done, 100);
  EXPECT_EQ(states.back().total, 100);
  for (size_t i = 1; i < states.size(); ++i) EXPECT_GE(states[i].done, states[i - 1].done);
}

TEST(Progress, FormatLineShowsBarCountRateAndEta) {
  ProgressState s;
  s.label = "select";
  s.done = 50;
  s.total = 100;
  s.unit = "frames";
  s.rate = 25.0;
  s.eta_s = 2.0;
  const std::string line = ProgressReporter::FormatLine(s, 10);
  EXPECT_NE(line.find("[=====>    ]"), std::string::npos) << line;
  EXPECT_NE(line.find("50/100 frames"), std::string::npos) << line;
  EXPECT_NE(line.find("25.0 frames/s"), std::string::npos) << line;
  EXPECT_NE(line.find("ETA 2s"), std::string::npos) << line;
  s.finished = true;
  s.elapsed_s = 125;
  EXPECT_NE(ProgressReporter::FormatLine(s, 0).find("done in 2m05s"), std::string::npos);
}

}  // namespace
}  // namespace plantnerf
