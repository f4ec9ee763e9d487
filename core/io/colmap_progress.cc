#include "core/io/colmap_progress.h"

#include <algorithm>
#include <charconv>
#include <fstream>
#include <system_error>

namespace plantnerf {
namespace fs = std::filesystem;

namespace {

// Reads a non-negative integer at `s[*pos]`, advancing `pos`; false when there is none.
bool ReadInt(std::string_view s, size_t* pos, int64_t* value) {
  const char* begin = s.data() + *pos;
  const char* end = s.data() + s.size();
  const auto [ptr, ec] = std::from_chars(begin, end, *value);
  if (ec != std::errc() || ptr == begin) return false;
  *pos += static_cast<size_t>(ptr - begin);
  return true;
}

// Expects the literal `lit` at `s[*pos]`, advancing `pos`.
bool Expect(std::string_view s, size_t* pos, std::string_view lit) {
  if (s.substr(*pos, lit.size()) != lit) return false;
  *pos += lit.size();
  return true;
}

// "<key> [a/b" anywhere in the line → a, b.
bool Fraction(std::string_view line, std::string_view key, int64_t* a, int64_t* b) {
  const size_t at = line.find(key);
  if (at == std::string_view::npos) return false;
  size_t pos = at + key.size();
  return ReadInt(line, &pos, a) && Expect(line, &pos, "/") && ReadInt(line, &pos, b);
}

}  // namespace

std::string ColmapStepName(ColmapStep step) {
  switch (step) {
    case ColmapStep::kExtract: return "extract";
    case ColmapStep::kMatch: return "match";
    case ColmapStep::kRegister: return "register";
  }
  return "";
}

ColmapLogProgress::ColmapLogProgress(ColmapStep step, int64_t total) : step_(step), total_(total) {}

bool ColmapLogProgress::FeedLine(std::string_view line) {
  const int64_t old_done = done_, old_total = total_;
  int64_t a = 0, b = 0;
  switch (step_) {
    case ColmapStep::kExtract:
      if (Fraction(line, "Processed file [", &a, &b)) {
        done_ = std::max(done_, a);
        total_ = b;
      }
      break;
    case ColmapStep::kMatch: {
      if (Fraction(line, "Matching image [", &a, &b)) {
        done_ = std::max(done_, a);
        total_ = b;
        break;
      }
      // Exhaustive: "Matching block [a/A, b/B]": blocks row-major.
      const size_t at = line.find("Matching block [");
      if (at == std::string_view::npos) break;
      size_t pos = at + 16;
      int64_t row = 0, rows = 0, col = 0, cols = 0;
      if (ReadInt(line, &pos, &row) && Expect(line, &pos, "/") && ReadInt(line, &pos, &rows) &&
          Expect(line, &pos, ", ") && ReadInt(line, &pos, &col) && Expect(line, &pos, "/") &&
          ReadInt(line, &pos, &cols) && rows > 0 && cols > 0) {
        unit_ = "blocks";
        total_ = rows * cols;
        done_ = std::max(done_, (row - 1) * cols + col);
      }
      break;
    }
    case ColmapStep::kRegister: {
      if (line.find("Initializing with image pair") != std::string_view::npos) {
        model_registered_ = 2;
        pending_ = 0;
      } else if (const size_t at = line.find("Registering image #"); at != std::string_view::npos) {
        // "(n)" is the count this image would make: n − 1 are registered.
        size_t pos = at + 19;
        int64_t id = 0, n = 0;
        if (ReadInt(line, &pos, &id) && Expect(line, &pos, " (") && ReadInt(line, &pos, &n)) {
          model_registered_ = std::max<int64_t>(0, n - 1);
          pending_ = n;
        }
      } else if (line.find("=> Could not register") != std::string_view::npos) {
        pending_ = 0;
      } else if (pending_ > 0 && line.find("=> Continued observations") != std::string_view::npos) {
        // Triangulation follows a successful registration only.
        model_registered_ = pending_;
        pending_ = 0;
      }
      done_ = std::max(done_, model_registered_);
      if (total_ > 0) done_ = std::min(done_, total_);
      break;
    }
  }
  return done_ != old_done || total_ != old_total;
}

LogFollower::LogFollower(fs::path path) : path_(std::move(path)) {
  std::error_code ec;
  const auto size = fs::file_size(path_, ec);
  offset_ = ec ? 0 : size;
}

std::vector<std::string> LogFollower::ReadNewLines(bool flush) {
  std::vector<std::string> lines;
  std::ifstream in(path_, std::ios::binary);
  if (in) {
    in.seekg(static_cast<std::streamoff>(offset_));
    std::string chunk(64 * 1024, '\0');
    while (in) {
      in.read(chunk.data(), static_cast<std::streamsize>(chunk.size()));
      const std::streamsize n = in.gcount();
      if (n <= 0) break;
      offset_ += static_cast<uint64_t>(n);
      for (std::streamsize i = 0; i < n; ++i) {
        const char c = chunk[static_cast<size_t>(i)];
        if (c == '\n' || c == '\r') {
          if (!partial_.empty()) lines.push_back(std::move(partial_));
          partial_.clear();
        } else {
          partial_ += c;
        }
      }
    }
  }
  if (flush && !partial_.empty()) {
    lines.push_back(std::move(partial_));
    partial_.clear();
  }
  return lines;
}

}  // namespace plantnerf

namespace plantnerf {

ColmapStepProgress::ColmapStepProgress(ColmapStep step, const std::string& label,
                                       const fs::path& log_path, int64_t num_images,
                                       ProgressCallback callback, const std::string& unit)
    : parser_(step, step == ColmapStep::kMatch ? 0 : num_images),
      follower_(log_path),
      reporter_(label, step == ColmapStep::kMatch ? 0 : num_images, unit, std::move(callback)) {}

ColmapStepProgress::~ColmapStepProgress() {
  try {
    Read(true);
    reporter_.Finish();
  } catch (...) {
    // Progress is best effort; a log that cannot be read never fails the run.
  }
}

void ColmapStepProgress::Poll() {
  const auto now = std::chrono::steady_clock::now();
  if (now - last_read_ < std::chrono::milliseconds(200)) return;
  last_read_ = now;
  Read(false);
}

void ColmapStepProgress::Read(bool flush) {
  bool changed = false;
  for (const std::string& line : follower_.ReadNewLines(flush)) changed |= parser_.FeedLine(line);
  if (!changed) return;
  if (parser_.total() > 0) reporter_.SetTotal(parser_.total());
  reporter_.Set(parser_.done());
}

}  // namespace plantnerf
