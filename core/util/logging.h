// Logging facade with a pluggable sink (after tiny-cuda-nn's set_log_callback). The CLI prints to
// stderr, the GUI's log panel and the tests install their own sink and see the same lines.
#pragma once

#include <fmt/format.h>

#include <functional>
#include <string>

namespace plantnerf {

// Severity of a log line, lowest first.
enum class LogLevel { kDebug = 0, kInfo = 1, kWarning = 2, kError = 3 };

// Short name of a level: "debug", "info", "warning", "error".
const char* LogLevelName(LogLevel level);

// Receives every line at or above the current minimum level. Must be thread-safe: the trainer
// logs from worker threads. The facade serialises calls into one sink with a mutex.
using LogSink = std::function<void(LogLevel level, const std::string& message)>;

// Installs `sink` (replacing the previous one) and returns the previous sink. Passing an empty
// function restores the default sink (stderr, "[level] message").
LogSink SetLogSink(LogSink sink);

// Lines below `level` are dropped before they reach the sink. Default: kInfo, or
// kDebug when the environment variable PLANTNERF_LOG_DEBUG=1 is set.
void SetMinLogLevel(LogLevel level);
// The current minimum level.
LogLevel MinLogLevel();

// Sends one line to the sink (if `level` passes the minimum level).
void Log(LogLevel level, const std::string& message);

// fmt-style helpers: LogInfo("trained {} iterations", n).
template <typename... Args>
void LogDebug(fmt::format_string<Args...> f, Args&&... args) {
  if (MinLogLevel() <= LogLevel::kDebug) Log(LogLevel::kDebug, fmt::format(f, std::forward<Args>(args)...));
}
template <typename... Args>
void LogInfo(fmt::format_string<Args...> f, Args&&... args) {
  if (MinLogLevel() <= LogLevel::kInfo) Log(LogLevel::kInfo, fmt::format(f, std::forward<Args>(args)...));
}
template <typename... Args>
void LogWarning(fmt::format_string<Args...> f, Args&&... args) {
  Log(LogLevel::kWarning, fmt::format(f, std::forward<Args>(args)...));
}
template <typename... Args>
void LogError(fmt::format_string<Args...> f, Args&&... args) {
  Log(LogLevel::kError, fmt::format(f, std::forward<Args>(args)...));
}

// Installs a sink for the lifetime of the object and restores the previous one afterwards.
// Tests use it to capture what a function logs.
class ScopedLogSink {
 public:
  explicit ScopedLogSink(LogSink sink) : previous_(SetLogSink(std::move(sink))) {}
  ~ScopedLogSink() { SetLogSink(std::move(previous_)); }
  ScopedLogSink(const ScopedLogSink&) = delete;
  ScopedLogSink& operator=(const ScopedLogSink&) = delete;

 private:
  LogSink previous_;
};

}  // namespace plantnerf
