#include "core/conformal/calibration_store.h"

#include <algorithm>
#include <bit>
#include <chrono>
#include <cmath>
#include <cstring>
#include <ctime>
#include <limits>
#include <numeric>

#include "core/util/check.h"
#include "core/util/file.h"

namespace plantnerf::conformal {

namespace {

constexpr char kMagic[8] = {'P', 'N', 'C', 'A', 'L', 'S', 'C', '1'};
constexpr uint32_t kVersion = 1;
constexpr uint32_t kFloat32 = 1;
constexpr size_t kHeaderBytes = 32;
static_assert(std::endian::native == std::endian::little, "scores.bin is little-endian");

std::string NowUtc() {
  const std::time_t t = std::chrono::system_clock::to_time_t(std::chrono::system_clock::now());
  std::tm tm{};
  gmtime_r(&t, &tm);
  char buf[32];
  std::strftime(buf, sizeof(buf), "%Y-%m-%dT%H:%M:%SZ", &tm);
  return buf;
}

Json NumberOrInf(double v) { return std::isfinite(v) ? Json(v) : Json(v > 0 ? "inf" : "-inf"); }

template <typename T>
void Append(std::string* out, const T& v) {
  out->append(reinterpret_cast<const char*>(&v), sizeof(T));
}

template <typename T>
T ReadAt(const std::string& bytes, size_t offset) {
  T v;
  std::memcpy(&v, bytes.data() + offset, sizeof(T));
  return v;
}

ScoreStats ComputeStats(const std::vector<float>& sorted) {
  ScoreStats s;
  if (sorted.empty()) return s;
  s.min = sorted.front();
  s.max = sorted.back();
  double sum = 0.0;
  for (float v : sorted) sum += v;
  s.mean = sum / sorted.size();
  s.median = sorted[(sorted.size() + 1) / 2 - 1];
  return s;
}

}  // namespace

bool CalibrationOptions::IsValid(std::string* error) const {
  auto fail = [&](const std::string& why) {
    if (error) *error = why;
    return false;
  };
  if (!std::isfinite(epsilon) || epsilon <= 0.0 || epsilon > 1.0) {
    return fail(fmt::format("epsilon must be in (0, 1], got {}", epsilon));
  }
  if (frames_per_plant < 0) {
    return fail(fmt::format("frames_per_plant must be >= 0, got {}", frames_per_plant));
  }
  return true;
}

ConformalQuantile CalibrationStore::Quantile() const {
  return ConformalQuantile::FromSorted(sorted_scores, "calibration store");
}

std::vector<PlantScores> CalibrationStore::PerPlantScores() const {
  std::vector<PlantScores> plants(metadata.plants.size());
  for (size_t i = 0; i < plants.size(); ++i) {
    plants[i].plant = metadata.plants[i];
    if (i < metadata.rays_per_plant.size()) plants[i].scores.reserve(metadata.rays_per_plant[i]);
  }
  for (size_t j = 0; j < sorted_scores.size(); ++j) {
    THROW_CHECK_LT(plant_of_score[j], plants.size());
    plants[plant_of_score[j]].scores.push_back(sorted_scores[j]);
  }
  return plants;
}

PlantRiskControl CalibrationStore::RiskControl() const {
  return PlantRiskControl(PerPlantScores());
}

Json CalibrationSummary::ToJson() const {
  Json j;
  j["num_plants"] = num_plants;
  j["num_scores"] = num_scores;
  j["alphas"] = alphas;
  Json q = Json::array();
  Json t = Json::array();
  for (double v : q_hat) q.push_back(NumberOrInf(v));
  for (double v : plant_threshold) t.push_back(NumberOrInf(v));
  j["q_hat"] = q;
  j["plant_threshold"] = t;
  j["message"] = message;
  return j;
}

CalibrationStore BuildCalibrationStore(const std::vector<PlantScores>& plants,
                                       const CalibrationOptions& options) {
  std::string error;
  if (!options.IsValid(&error)) throw UserError("calibration options", error);
  if (plants.size() > std::numeric_limits<uint16_t>::max()) {
    throw UserError("calibration plants", "too many plants", fmt::format("{}", plants.size()),
                    "at most 65535");
  }
  CalibrationStore store;
  CalibrationMetadata& m = store.metadata;
  std::vector<std::pair<float, uint16_t>> pairs;
  for (size_t i = 0; i < plants.size(); ++i) {
    const PlantScores& p = plants[i];
    if (p.scores.empty()) {
      throw UserError(p.plant, "calibration plant has no scores", "0 rays", "at least one ray");
    }
    ValidateScores(p.scores, p.plant);
    m.plants.push_back(p.plant);
    m.rays_per_plant.push_back(static_cast<int64_t>(p.scores.size()));
    for (float s : p.scores) pairs.emplace_back(s, static_cast<uint16_t>(i));
  }
  std::sort(pairs.begin(), pairs.end());  // by score, then plant: deterministic
  store.sorted_scores.reserve(pairs.size());
  store.plant_of_score.reserve(pairs.size());
  for (const auto& [s, i] : pairs) {
    store.sorted_scores.push_back(s);
    store.plant_of_score.push_back(i);
  }
  m.n = static_cast<int64_t>(pairs.size());
  m.epsilon = options.epsilon;
  m.source = options.source;
  m.preset = options.preset;
  m.frames_per_plant = options.frames_per_plant;
  m.stats = ComputeStats(store.sorted_scores);
  m.created_at = NowUtc();
  return store;
}

CalibrationSummary SummarizeCalibration(const CalibrationStore& store,
                                        const std::vector<double>& alphas) {
  CalibrationSummary s;
  s.num_plants = static_cast<int>(store.metadata.plants.size());
  s.num_scores = store.metadata.n;
  const ConformalQuantile q = store.Quantile();
  const PlantRiskControl crc = store.RiskControl();
  s.alphas = alphas;
  for (double a : alphas) {
    s.q_hat.push_back(q.Quantile(a));
    s.plant_threshold.push_back(crc.Threshold(a));
  }
  s.message = fmt::format("calibrated on {} plants, {} scores; q̂(0.1) = {:.4g}", s.num_plants,
                          s.num_scores, q.Quantile(0.1));
  return s;
}

void SaveCalibrationStore(const CalibrationStore& store, const std::filesystem::path& dir) {
  const CalibrationMetadata& m = store.metadata;
  THROW_CHECK_EQ(store.sorted_scores.size(), store.plant_of_score.size());
  THROW_CHECK_EQ(static_cast<int64_t>(store.sorted_scores.size()), m.n);
  std::string bytes;
  bytes.reserve(kHeaderBytes + store.sorted_scores.size() * 6);
  bytes.append(kMagic, sizeof(kMagic));
  Append(&bytes, kVersion);
  Append(&bytes, kFloat32);
  Append(&bytes, static_cast<uint64_t>(m.n));
  Append(&bytes, static_cast<uint32_t>(m.plants.size()));
  Append(&bytes, static_cast<uint32_t>(0));
  THROW_CHECK_EQ(bytes.size(), kHeaderBytes);
  bytes.append(reinterpret_cast<const char*>(store.sorted_scores.data()),
               store.sorted_scores.size() * sizeof(float));
  bytes.append(reinterpret_cast<const char*>(store.plant_of_score.data()),
               store.plant_of_score.size() * sizeof(uint16_t));
  WriteFileAtomic(dir / "scores.bin", bytes);

  Json j;
  j["format"] = "plantnerf-calibration";
  j["version"] = m.version;
  j["scores_file"] = "scores.bin";
  j["n"] = m.n;
  j["epsilon"] = m.epsilon;
  j["uncertainty"] = std::string(UncertaintySourceName(m.source));
  j["preset"] = m.preset;
  j["frames_per_plant"] = m.frames_per_plant;
  Json plants = Json::array();
  for (size_t i = 0; i < m.plants.size(); ++i) {
    plants.push_back({{"name", m.plants[i]}, {"rays", m.rays_per_plant[i]}});
  }
  j["plants"] = plants;
  j["score_stats"] = {{"min", m.stats.min},
                      {"max", m.stats.max},
                      {"mean", m.stats.mean},
                      {"median", m.stats.median}};
  const ConformalQuantile q = store.Quantile();
  Json qj = Json::object();
  for (double a : {0.05, 0.10, 0.15, 0.20})
    qj[fmt::format("{:.2f}", a)] = NumberOrInf(q.Quantile(a));
  j["q_hat"] = qj;  // informative only; Load recomputes from the scores
  j["created_at"] = m.created_at;
  WriteJsonFile(dir / "calibration.json", j);
}

CalibrationStore LoadCalibrationStore(const std::filesystem::path& dir) {
  const std::filesystem::path json_path = dir / "calibration.json";
  const std::filesystem::path bin_path = dir / "scores.bin";
  RequireFile(json_path, "calibration metadata");
  RequireFile(bin_path, "calibration scores");
  const Json j = ReadJsonFile(json_path);
  const std::string ctx = json_path.string();
  CalibrationStore store;
  CalibrationMetadata& m = store.metadata;
  const std::string format = JsonGet<std::string>(j, "format", ctx, "\"plantnerf-calibration\"");
  if (format != "plantnerf-calibration") {
    throw UserError(ctx + ": format", "not a calibration store", format, "plantnerf-calibration");
  }
  m.version = JsonGet<int>(j, "version", ctx, "an integer");
  if (m.version != 1) {
    throw UserError(ctx + ": version", "unsupported store version", fmt::format("{}", m.version),
                    "1");
  }
  m.n = JsonGet<int64_t>(j, "n", ctx, "the number of scores");
  m.epsilon = JsonGetFinite(j, "epsilon", ctx);
  ValidateEpsilon(m.epsilon, ctx + ": epsilon");
  m.source = ParseUncertaintySource(
      JsonGetOr<std::string>(j, "uncertainty", "total", ctx, "a name"), ctx + ": uncertainty");
  m.preset = JsonGetOr<std::string>(j, "preset", "", ctx, "a preset name");
  m.frames_per_plant = JsonGetOr<int>(j, "frames_per_plant", 0, ctx, "an integer");
  m.created_at = JsonGetOr<std::string>(j, "created_at", "", ctx, "a date");
  const Json plants = JsonGet<Json>(j, "plants", ctx, "an array of {name, rays}");
  if (!plants.is_array())
    throw UserError(ctx + ": plants", "not an array", DescribeJson(plants), "an array");
  for (size_t i = 0; i < plants.size(); ++i) {
    const std::string pctx = fmt::format("{}: plants[{}]", ctx, i);
    m.plants.push_back(JsonGet<std::string>(plants[i], "name", pctx, "a plant name"));
    m.rays_per_plant.push_back(JsonGet<int64_t>(plants[i], "rays", pctx, "a ray count"));
  }

  const std::string bytes = ReadFileToString(bin_path);
  const std::string bctx = bin_path.string();
  if (bytes.size() < kHeaderBytes || std::memcmp(bytes.data(), kMagic, sizeof(kMagic)) != 0) {
    throw UserError(bctx, "not a calibration score file (bad header)",
                    fmt::format("{} bytes", bytes.size()), "magic PNCALSC1 and a 32-byte header");
  }
  const uint32_t version = ReadAt<uint32_t>(bytes, 8);
  const uint32_t dtype = ReadAt<uint32_t>(bytes, 12);
  const uint64_t n = ReadAt<uint64_t>(bytes, 16);
  const uint32_t num_plants = ReadAt<uint32_t>(bytes, 24);
  if (version != kVersion || dtype != kFloat32) {
    throw UserError(bctx, "unsupported score file version or value type",
                    fmt::format("version {} type {}", version, dtype), "version 1, float32");
  }
  if (static_cast<int64_t>(n) != m.n || num_plants != m.plants.size()) {
    throw UserError(bctx, "score file does not match calibration.json",
                    fmt::format("{} scores of {} plants", n, num_plants),
                    fmt::format("{} scores of {} plants", m.n, m.plants.size()));
  }
  // A count too large for the file fails here, before n × 6 can overflow the size check.
  constexpr size_t kBytesPerScore = sizeof(float) + sizeof(uint16_t);
  if (n > (bytes.size() - kHeaderBytes) / kBytesPerScore) {
    throw UserError(bctx, "score file has the wrong size (truncated or corrupt)",
                    fmt::format("{} bytes", bytes.size()),
                    fmt::format("{} scores of {} bytes after the {}-byte header", n,
                                kBytesPerScore, kHeaderBytes));
  }
  const size_t expected_bytes = kHeaderBytes + n * kBytesPerScore;
  if (bytes.size() != expected_bytes) {
    throw UserError(bctx, "score file has the wrong size (truncated or corrupt)",
                    fmt::format("{} bytes", bytes.size()), fmt::format("{} bytes", expected_bytes));
  }
  store.sorted_scores.resize(n);
  store.plant_of_score.resize(n);
  std::memcpy(store.sorted_scores.data(), bytes.data() + kHeaderBytes, n * sizeof(float));
  std::memcpy(store.plant_of_score.data(), bytes.data() + kHeaderBytes + n * sizeof(float),
              n * sizeof(uint16_t));
  // Validates finiteness, sign and order, naming the file.
  (void)ConformalQuantile::FromSorted(store.sorted_scores, bctx);
  std::vector<int64_t> counts(num_plants, 0);
  for (uint16_t p : store.plant_of_score) {
    if (p >= num_plants) {
      throw UserError(bctx, "plant index out of range", fmt::format("{}", p),
                      fmt::format("< {}", num_plants));
    }
    ++counts[p];
  }
  if (counts != m.rays_per_plant) {
    throw UserError(bctx, "per-plant score counts do not match calibration.json", "", "");
  }
  m.stats = ComputeStats(store.sorted_scores);
  return store;
}

}  // namespace plantnerf::conformal
