#include "core/util/logging.h"

#include <atomic>
#include <cstdio>
#include <cstdlib>
#include <mutex>

namespace plantnerf {
namespace {

void DefaultSink(LogLevel level, const std::string& message) {
  std::fprintf(stderr, "[%s] %s\n", LogLevelName(level), message.c_str());
  std::fflush(stderr);
}

LogLevel InitialLevel() {
  const char* env = std::getenv("PLANTNERF_LOG_DEBUG");
  return (env && std::string(env) == "1") ? LogLevel::kDebug : LogLevel::kInfo;
}

std::mutex& SinkMutex() {
  static std::mutex mutex;
  return mutex;
}
LogSink& CurrentSink() {
  static LogSink sink = DefaultSink;
  return sink;
}
std::atomic<int>& MinLevel() {
  static std::atomic<int> level{static_cast<int>(InitialLevel())};
  return level;
}

}  // namespace

const char* LogLevelName(LogLevel level) {
  switch (level) {
    case LogLevel::kDebug: return "debug";
    case LogLevel::kInfo: return "info";
    case LogLevel::kWarning: return "warning";
    case LogLevel::kError: return "error";
  }
  return "?";
}

LogSink SetLogSink(LogSink sink) {
  std::lock_guard<std::mutex> lock(SinkMutex());
  LogSink previous = std::move(CurrentSink());
  CurrentSink() = sink ? std::move(sink) : LogSink(DefaultSink);
  return previous;
}

void SetMinLogLevel(LogLevel level) { MinLevel() = static_cast<int>(level); }

LogLevel MinLogLevel() { return static_cast<LogLevel>(MinLevel().load()); }

void Log(LogLevel level, const std::string& message) {
  if (static_cast<int>(level) < MinLevel().load()) return;
  std::lock_guard<std::mutex> lock(SinkMutex());
  CurrentSink()(level, message);
}

}  // namespace plantnerf
