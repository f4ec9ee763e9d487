#include "core/frames/frame_selection.h"

#include <fmt/ranges.h>

#include <Eigen/Core>
#include <algorithm>
#include <cmath>
#include <numeric>

#include "core/util/check.h"

namespace plantnerf::frames {

std::string StrategyName(SelectionStrategy strategy) {
  return strategy == SelectionStrategy::kUniform ? "uniform" : "visar";
}

SelectionStrategy ParseStrategy(const std::string& name, const std::string& where) {
  if (name == "visar") return SelectionStrategy::kVisar;
  if (name == "uniform") return SelectionStrategy::kUniform;
  throw UserError(where, "unknown frame-selection strategy", "\"" + name + "\"",
                  "\"visar\" or \"uniform\"");
}

std::string NormalizationName(ScoreNormalization normalization) {
  return normalization == ScoreNormalization::kRank ? "rank" : "robust_minmax";
}

ScoreNormalization ParseNormalization(const std::string& name, const std::string& where) {
  if (name == "robust_minmax") return ScoreNormalization::kRobustMinMax;
  if (name == "rank") return ScoreNormalization::kRank;
  throw UserError(where, "unknown score normalisation", "\"" + name + "\"",
                  "\"robust_minmax\" or \"rank\"");
}

std::string VerdictName(FrameVerdict verdict) {
  switch (verdict) {
    case FrameVerdict::kKept:
      return "kept";
    case FrameVerdict::kDuplicate:
      return "duplicate";
    case FrameVerdict::kBlurred:
      return "blurred";
    case FrameVerdict::kNms:
      return "nms";
    case FrameVerdict::kRank:
      return "rank";
    case FrameVerdict::kUniform:
      return "uniform";
    case FrameVerdict::kSpacing:
      return "spacing";
  }
  return "unknown";
}

bool FrameSelectionOptions::IsValid(std::string* error) const {
  auto fail = [&](const std::string& message) {
    if (error != nullptr) *error = message;
    return false;
  };
  if (num_frames < 3) {
    return fail(
        fmt::format("num_frames = {}: must be at least 3 (structure from motion needs "
                    "three views)",
                    num_frames));
  }
  double weight_sum = 0.0;
  for (double w : weights) {
    if (!std::isfinite(w) || w < 0.0) {
      return fail(fmt::format("weights = {}: each weight must be finite and >= 0",
                              fmt::join(weights, ",")));
    }
    weight_sum += w;
  }
  if (!(weight_sum > 0.0)) return fail("weights: at least one weight must be > 0 (got 0,0,0)");
  if (nms_window < 1) return fail(fmt::format("nms_window = {}: must be >= 1", nms_window));
  if (max_gap < 0) return fail(fmt::format("max_gap = {}: must be >= 0 (0: automatic)", max_gap));
  if (sharpness_max_side != 0 && sharpness_max_side < 32) {
    return fail(
        fmt::format("sharpness_max_side = {}: must be 0 (full size) or >= 32", sharpness_max_side));
  }
  if (flow_max_side < 32 || flow_max_side > 4096) {
    return fail(fmt::format("flow_max_side = {}: must be in [32, 4096]", flow_max_side));
  }
  if (coverage_span < 1)
    return fail(fmt::format("coverage_span = {}: must be >= 1", coverage_span));
  if (!std::isfinite(duplicate_max_motion) || duplicate_max_motion < 0.0) {
    return fail(
        fmt::format("duplicate_max_motion = {}: must be finite and >= 0", duplicate_max_motion));
  }
  if (!std::isfinite(duplicate_relative_motion) || duplicate_relative_motion < 0.0 ||
      duplicate_relative_motion >= 1.0) {
    return fail(fmt::format("duplicate_relative_motion = {}: must be in [0, 1)",
                            duplicate_relative_motion));
  }
  if (!std::isfinite(blur_ratio) || blur_ratio < 0.0 || blur_ratio >= 1.0) {
    return fail(fmt::format("blur_ratio = {}: must be in [0, 1)", blur_ratio));
  }
  if (blur_window < 1) return fail(fmt::format("blur_window = {}: must be >= 1", blur_window));
  if (num_threads < 0) return fail(fmt::format("num_threads = {}: must be >= 0", num_threads));
  if (batch_size < 2 || batch_size > 4096) {
    return fail(fmt::format("batch_size = {}: must be in [2, 4096]", batch_size));
  }
  if (image_format != "png" && image_format != "jpg") {
    return fail(fmt::format("image_format = \"{}\": must be \"png\" or \"jpg\"", image_format));
  }
  return true;
}

Json FrameSelectionOptions::ToJson() const {
  return Json{{"num_frames", num_frames},
              {"strategy", StrategyName(strategy)},
              {"weights", weights},
              {"nms_window", nms_window},
              {"normalization", NormalizationName(normalization)},
              {"sharpness_max_side", sharpness_max_side},
              {"flow_max_side", flow_max_side},
              {"coverage_span", coverage_span},
              {"duplicate_max_motion", duplicate_max_motion},
              {"duplicate_relative_motion", duplicate_relative_motion},
              {"blur_ratio", blur_ratio},
              {"blur_window", blur_window},
              {"relax_nms_when_short", relax_nms_when_short},
              {"max_gap", max_gap},
              {"image_format", image_format}};
}

void ComposeCoverage(int span, std::vector<RawFrameScores>* scores) {
  THROW_CHECK_GE(span, 1);
  using Mat3 = Eigen::Matrix<double, 3, 3, Eigen::RowMajor>;
  const int64_t n = static_cast<int64_t>(scores->size());
  for (int64_t t = 0; t < n; ++t) {
    Mat3 h = Mat3::Identity();
    // H(t ← t−span) = H(t ← t−1) · H(t−1 ← t−2) · … ; stops at the first frame.
    for (int64_t k = t; k > std::max<int64_t>(0, t - span); --k) {
      const auto& step = (*scores)[static_cast<size_t>(k)].homography_from_previous;
      h = h * Eigen::Map<const Mat3>(step.data());
      if (std::abs(h(2, 2)) > 1e-12) h /= h(2, 2);
    }
    double coverage = (h - Mat3::Identity()).norm();
    if (!std::isfinite(coverage)) coverage = 0.0;
    (*scores)[static_cast<size_t>(t)].coverage = coverage;
  }
}

namespace {

double Percentile(std::vector<double> values, double p) {
  THROW_CHECK(!values.empty());
  std::sort(values.begin(), values.end());
  const double pos = p * static_cast<double>(values.size() - 1);
  const size_t lo = static_cast<size_t>(std::floor(pos));
  const size_t hi = std::min(values.size() - 1, lo + 1);
  const double frac = pos - static_cast<double>(lo);
  return values[lo] * (1.0 - frac) + values[hi] * frac;
}

double Median(std::vector<double> values) { return Percentile(std::move(values), 0.5); }

}  // namespace

std::vector<double> NormalizeScores(const std::vector<double>& values,
                                    ScoreNormalization normalization) {
  const size_t n = values.size();
  std::vector<double> out(n, 0.0);
  if (n == 0) return out;
  if (normalization == ScoreNormalization::kRank) {
    if (n == 1) return out;
    std::vector<size_t> order(n);
    std::iota(order.begin(), order.end(), 0);
    std::stable_sort(order.begin(), order.end(),
                     [&](size_t a, size_t b) { return values[a] < values[b]; });
    for (size_t i = 0; i < n;) {
      size_t j = i;
      while (j + 1 < n && values[order[j + 1]] == values[order[i]]) ++j;
      const double mean_rank = 0.5 * static_cast<double>(i + j);
      for (size_t k = i; k <= j; ++k) out[order[k]] = mean_rank / static_cast<double>(n - 1);
      i = j + 1;
    }
    return out;
  }
  const double lo = Percentile(values, 0.05);
  const double hi = Percentile(values, 0.95);
  if (!(hi > lo)) return out;  // constant scores carry no information
  for (size_t i = 0; i < n; ++i) {
    out[i] = std::clamp((values[i] - lo) / (hi - lo), 0.0, 1.0);
  }
  return out;
}

int ResolvedMaxGap(const FrameSelectionOptions& options, int64_t num_decoded) {
  if (options.max_gap > 0) return options.max_gap;
  const int64_t n = std::max(1, options.num_frames);
  return static_cast<int>(std::max<int64_t>(1, (3 * num_decoded + 2 * n - 1) / (2 * n)));
}

namespace {

// The spacing rule: while two neighbouring kept frames (or a video end and its nearest kept
// frame) lie more than g frames apart, keep the best usable frame that splits the gap into parts
// of at most g (else the usable frame nearest its middle), and, when that makes more than
// n, drop the lowest-scored kept frame whose removal opens no gap wider than g. A gap without a
// usable frame, or one that no removal can pay for, is left as it is.
void EnforceMaxGap(int g, int omega, int64_t n, std::vector<bool>* kept_flags,
                   SelectionResult* result) {
  std::vector<bool>& kept = *kept_flags;
  auto& decisions = result->decisions;
  const int64_t t = static_cast<int64_t>(kept.size());
  const auto usable = [&](int64_t i) {
    const FrameVerdict v = decisions[static_cast<size_t>(i)].verdict;
    return !kept[i] && (v == FrameVerdict::kNms || v == FrameVerdict::kRank ||
                        v == FrameVerdict::kSpacing);
  };
  // The gap (a, b) around position i: a = previous kept frame (or −1 meaning "the start"), b =
  // next kept frame (or t, "the end"). Its width in frames: b − a, with an end counting as one
  // frame beyond the video so that a kept first frame makes a start gap of 1.
  const auto too_wide = [&](int64_t a, int64_t b) { return b - a > g; };
  std::vector<bool> hopeless(static_cast<size_t>(t + 1), false);  // by gap start a + 1
  for (int64_t round = 0; round < 4 * t; ++round) {
    // The widest fixable gap.
    int64_t best_a = 0, best_b = 0;
    for (int64_t a = -1, i = 0; i <= t; ++i) {
      if (i < t && !kept[i]) continue;
      if (too_wide(a, i) && !hopeless[static_cast<size_t>(a + 1)] && i - a > best_b - best_a) {
        best_a = a;
        best_b = i;
      }
      a = i;
    }
    if (best_b - best_a <= 0) break;
    // The frame that closes it.
    // Preference: splits the gap, then keeps ω from the gap's kept ends (NMS), then the higher
    // score (splitting frames) or the nearer to the middle (others).
    int64_t pick = -1;
    bool pick_splits = false, pick_spaced = false;
    const double middle = 0.5 * static_cast<double>(best_a + best_b);
    for (int64_t c = best_a + 1; c < best_b; ++c) {
      if (!usable(c)) continue;
      const bool splits = !too_wide(best_a, c) && !too_wide(c, best_b);
      const bool spaced = (best_a < 0 || c - best_a >= omega) && (best_b >= t || best_b - c >= omega);
      const auto better = [&] {
        if (pick < 0) return true;
        if (splits != pick_splits) return splits;
        if (spaced != pick_spaced) return spaced;
        if (splits) return decisions[static_cast<size_t>(c)].score > decisions[static_cast<size_t>(pick)].score;
        return std::abs(c - middle) < std::abs(pick - middle);
      };
      if (better()) {
        pick = c;
        pick_splits = splits;
        pick_spaced = spaced;
      }
    }
    if (pick < 0) {
      hopeless[static_cast<size_t>(best_a + 1)] = true;
      continue;
    }
    kept[pick] = true;
    int64_t count = std::count(kept.begin(), kept.end(), true);
    if (count > n) {
      // The lowest-scored kept frame whose neighbours stay within g of each other.
      int64_t drop = -1;
      for (int64_t k = 0, prev = -1; k < t; ++k) {
        if (!kept[k]) continue;
        int64_t next = k + 1;
        while (next < t && !kept[next]) ++next;
        if (k != pick && !too_wide(prev, next) &&
            (drop < 0 || decisions[static_cast<size_t>(k)].score < decisions[static_cast<size_t>(drop)].score)) {
          drop = k;
        }
        prev = k;
      }
      if (drop < 0) {
        kept[pick] = false;
        hopeless[static_cast<size_t>(best_a + 1)] = true;
        continue;
      }
      kept[drop] = false;
      auto& dropped = decisions[static_cast<size_t>(drop)];
      dropped.verdict = FrameVerdict::kSpacing;
      if (dropped.kept_for_spacing) --result->spacing_added;
      dropped.kept_by_relaxed_nms = dropped.kept_for_spacing = false;
    }
    auto& d = decisions[static_cast<size_t>(pick)];
    d.verdict = FrameVerdict::kKept;
    d.kept_for_spacing = true;
    ++result->spacing_added;
  }
}

SelectionResult SelectUniform(const std::vector<RawFrameScores>& scores,
                              const FrameSelectionOptions& options, SelectionResult result) {
  const int64_t t = static_cast<int64_t>(scores.size());
  const int64_t n = options.num_frames;
  for (auto& d : result.decisions) d.verdict = FrameVerdict::kUniform;
  for (int64_t k = 0; k < n; ++k) {
    // Evenly spaced, first and last frame included; distinct because n <= t.
    const int64_t index = n == 1 ? 0 : (k * (t - 1) + (n - 1) / 2) / (n - 1);
    result.decisions[static_cast<size_t>(index)].verdict = FrameVerdict::kKept;
  }
  for (int64_t i = 0; i < t; ++i) {
    if (result.decisions[static_cast<size_t>(i)].verdict == FrameVerdict::kKept) {
      result.kept.push_back(i);
    }
  }
  THROW_CHECK_EQ(static_cast<int64_t>(result.kept.size()), n);
  return result;
}

}  // namespace

SelectionResult SelectFromScores(const std::vector<RawFrameScores>& scores,
                                 const FrameSelectionOptions& options) {
  std::string error;
  THROW_CHECK_MSG(options.IsValid(&error), "{}", error);
  const int64_t t = static_cast<int64_t>(scores.size());
  if (t < options.num_frames) {
    throw UserError("num_frames",
                    fmt::format("asked for more frames than the input has ({} decoded)", t),
                    std::to_string(options.num_frames), fmt::format("at most {}", t));
  }

  // Raw scores; the first frame has no motion/coverage measurement and gets the video's median
  // (neutral), so it is neither favoured nor punished.
  std::vector<double> sharp(t), motion(t), coverage(t);
  std::vector<double> measured_motion, measured_coverage, measured_peak;
  for (int64_t i = 0; i < t; ++i) {
    const auto& s = scores[static_cast<size_t>(i)];
    sharp[i] = std::isfinite(s.sharpness) ? s.sharpness : 0.0;
    motion[i] = std::isfinite(s.motion) ? s.motion : 0.0;
    coverage[i] = std::isfinite(s.coverage) ? s.coverage : 0.0;
    if (s.has_previous) {
      measured_motion.push_back(motion[i]);
      measured_coverage.push_back(coverage[i]);
      measured_peak.push_back(std::isfinite(s.motion_p90) ? s.motion_p90 : 0.0);
    }
  }
  const double median_motion = measured_motion.empty() ? 0.0 : Median(measured_motion);
  const double median_coverage = measured_coverage.empty() ? 0.0 : Median(measured_coverage);
  for (int64_t i = 0; i < t; ++i) {
    if (!scores[static_cast<size_t>(i)].has_previous) {
      motion[i] = median_motion;
      coverage[i] = median_coverage;
    }
  }

  SelectionResult result;
  result.decisions.resize(static_cast<size_t>(t));
  const auto sharp_n = NormalizeScores(sharp, options.normalization);
  const auto motion_n = NormalizeScores(motion, options.normalization);
  const auto coverage_n = NormalizeScores(coverage, options.normalization);
  const auto& w = options.weights;
  for (int64_t i = 0; i < t; ++i) {
    auto& d = result.decisions[static_cast<size_t>(i)];
    d.raw = scores[static_cast<size_t>(i)];
    d.sharpness = sharp_n[i];
    d.motion = motion_n[i];
    d.coverage = coverage_n[i];
    d.score = w[0] * d.sharpness + w[1] * d.motion + w[2] * d.coverage;
    d.verdict = FrameVerdict::kRank;
  }
  if (options.strategy == SelectionStrategy::kUniform) {
    return SelectUniform(scores, options, std::move(result));
  }

  // Hard rules: duplicates (no motion since the previous frame), then blur (far below the local
  // median sharpness of the non-duplicate neighbours).
  const double median_peak = measured_peak.empty() ? 0.0 : Median(measured_peak);
  const double duplicate_threshold =
      std::max(options.duplicate_max_motion, options.duplicate_relative_motion * median_peak);
  std::vector<bool> duplicate(t, false);
  for (int64_t i = 0; i < t; ++i) {
    const auto& s = scores[static_cast<size_t>(i)];
    const double peak = std::isfinite(s.motion_p90) ? s.motion_p90 : 0.0;
    duplicate[i] = s.has_previous && peak < duplicate_threshold;
  }
  for (int64_t i = 0; i < t; ++i) {
    auto& d = result.decisions[static_cast<size_t>(i)];
    if (duplicate[i]) {
      d.verdict = FrameVerdict::kDuplicate;
      ++result.num_duplicates;
      continue;
    }
    if (options.blur_ratio > 0.0) {
      std::vector<double> local;
      for (int64_t j = std::max<int64_t>(0, i - options.blur_window);
           j <= std::min<int64_t>(t - 1, i + options.blur_window); ++j) {
        if (!duplicate[j]) local.push_back(sharp[j]);
      }
      if (sharp[i] < options.blur_ratio * Median(local)) {
        d.verdict = FrameVerdict::kBlurred;
        ++result.num_blurred;
      }
    }
  }

  // Temporal NMS by decreasing score (ties: earlier frame first, so results are reproducible).
  std::vector<int64_t> order;
  for (int64_t i = 0; i < t; ++i) {
    if (result.decisions[static_cast<size_t>(i)].verdict == FrameVerdict::kRank) order.push_back(i);
  }
  std::stable_sort(order.begin(), order.end(), [&](int64_t a, int64_t b) {
    return result.decisions[static_cast<size_t>(a)].score >
           result.decisions[static_cast<size_t>(b)].score;
  });
  std::vector<bool> kept(t, false);
  auto near_kept = [&](int64_t i) {
    for (int64_t j = std::max<int64_t>(0, i - options.nms_window + 1);
         j <= std::min<int64_t>(t - 1, i + options.nms_window - 1); ++j) {
      if (kept[j]) return true;
    }
    return false;
  };
  int64_t num_kept = 0;
  for (int64_t i : order) {
    auto& d = result.decisions[static_cast<size_t>(i)];
    if (near_kept(i)) {
      d.verdict = FrameVerdict::kNms;
    } else if (num_kept < options.num_frames) {
      d.verdict = FrameVerdict::kKept;
      kept[i] = true;
      ++num_kept;
    }  // else stays kRank
  }
  if (num_kept < options.num_frames && options.relax_nms_when_short) {
    for (int64_t i : order) {
      if (num_kept >= options.num_frames) break;
      auto& d = result.decisions[static_cast<size_t>(i)];
      if (d.verdict != FrameVerdict::kNms) continue;
      d.verdict = FrameVerdict::kKept;
      d.kept_by_relaxed_nms = true;
      kept[i] = true;
      ++num_kept;
      result.nms_relaxed = true;
    }
  }
  result.max_gap = ResolvedMaxGap(options, t);
  EnforceMaxGap(result.max_gap, options.nms_window, options.num_frames, &kept, &result);
  for (int64_t i = 0; i < t; ++i) {
    if (kept[i]) result.kept.push_back(i);
  }
  num_kept = static_cast<int64_t>(result.kept.size());
  for (size_t k = 1; k < result.kept.size(); ++k) {
    result.widest_gap = std::max<int>(result.widest_gap, static_cast<int>(result.kept[k] - result.kept[k - 1]));
  }
  if (num_kept < 3) {
    throw UserError(
        "frame selection",
        fmt::format("only {} usable frame(s) out of {} ({} duplicates of a previous frame, {} "
                    "blurred); the camera barely moved",
                    num_kept, t, result.num_duplicates, result.num_blurred),
        std::to_string(num_kept),
        "at least 3 distinct sharp frames: film the plant while moving around it");
  }
  if (num_kept < options.num_frames) {
    result.message = fmt::format(
        "kept {} of the {} frames asked for: the other frames are duplicates ({}) or blurred "
        "({}); film longer or move more steadily",
        num_kept, options.num_frames, result.num_duplicates, result.num_blurred);
  }
  return result;
}

}  // namespace plantnerf::frames
