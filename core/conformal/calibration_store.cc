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
#include "core/util/logging.h"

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

// The bytes of a score file (scores.bin or scores_<stratum>.bin).
std::string EncodeScoreFile(const std::vector<float>& sorted, const std::vector<uint16_t>& plant_of,
                            size_t num_plants) {
  THROW_CHECK_EQ(sorted.size(), plant_of.size());
  std::string out;
  out.reserve(kHeaderBytes + sorted.size() * 6);
  out.append(kMagic, sizeof(kMagic));
  Append(&out, kVersion);
  Append(&out, kFloat32);
  Append(&out, static_cast<uint64_t>(sorted.size()));
  Append(&out, static_cast<uint32_t>(num_plants));
  Append(&out, static_cast<uint32_t>(0));
  THROW_CHECK_EQ(out.size(), kHeaderBytes);
  out.append(reinterpret_cast<const char*>(sorted.data()), sorted.size() * sizeof(float));
  out.append(reinterpret_cast<const char*>(plant_of.data()), plant_of.size() * sizeof(uint16_t));
  return out;
}

// Reads and validates a score file of `n_expected` scores of `num_plants_expected` plants;
// returns the score count of each plant.
std::vector<int64_t> ReadScoreFile(const std::filesystem::path& path, int64_t n_expected,
                                   size_t num_plants_expected, std::vector<float>* sorted,
                                   std::vector<uint16_t>* plant_of) {
  RequireFile(path, "calibration scores");
  const std::string raw = ReadFileToString(path);
  const std::string bctx = path.string();
  if (raw.size() < kHeaderBytes || std::memcmp(raw.data(), kMagic, sizeof(kMagic)) != 0) {
    throw UserError(bctx, "not a calibration score file (bad header)",
                    fmt::format("{} bytes", raw.size()), "magic PNCALSC1 and a 32-byte header");
  }
  const uint32_t version = ReadAt<uint32_t>(raw, 8);
  const uint32_t dtype = ReadAt<uint32_t>(raw, 12);
  const uint64_t n = ReadAt<uint64_t>(raw, 16);
  const uint32_t num_plants = ReadAt<uint32_t>(raw, 24);
  if (version != kVersion || dtype != kFloat32) {
    throw UserError(bctx, "unsupported score file version or value type",
                    fmt::format("version {} type {}", version, dtype), "version 1, float32");
  }
  if (static_cast<int64_t>(n) != n_expected || num_plants != num_plants_expected) {
    throw UserError(bctx, "score file does not match calibration.json",
                    fmt::format("{} scores of {} plants", n, num_plants),
                    fmt::format("{} scores of {} plants", n_expected, num_plants_expected));
  }
  // A count too large for the file fails here, before n × 6 can overflow the size check.
  constexpr size_t kBytesPerScore = sizeof(float) + sizeof(uint16_t);
  if (n > (raw.size() - kHeaderBytes) / kBytesPerScore) {
    throw UserError(bctx, "score file has the wrong size (truncated or corrupt)",
                    fmt::format("{} bytes", raw.size()),
                    fmt::format("{} scores of {} bytes after the {}-byte header", n,
                                kBytesPerScore, kHeaderBytes));
  }
  const size_t expected_bytes = kHeaderBytes + n * kBytesPerScore;
  if (raw.size() != expected_bytes) {
    throw UserError(bctx, "score file has the wrong size (truncated or corrupt)",
                    fmt::format("{} bytes", raw.size()), fmt::format("{} bytes", expected_bytes));
  }
  sorted->resize(n);
  plant_of->resize(n);
  std::memcpy(sorted->data(), raw.data() + kHeaderBytes, n * sizeof(float));
  std::memcpy(plant_of->data(), raw.data() + kHeaderBytes + n * sizeof(float),
              n * sizeof(uint16_t));
  // Validates finiteness, sign and order, naming the file.
  (void)ConformalQuantile::FromSorted(*sorted, bctx);
  std::vector<int64_t> counts(num_plants, 0);
  for (uint16_t p : *plant_of) {
    if (p >= num_plants) {
      throw UserError(bctx, "plant index out of range", fmt::format("{}", p),
                      fmt::format("< {}", num_plants));
    }
    ++counts[p];
  }
  return counts;
}

// Sorted (score, plant) pairs of `plants` (scores validated), by score then plant.
void SortScores(const std::vector<PlantScores>& plants, std::vector<float>* sorted,
                std::vector<uint16_t>* plant_of) {
  std::vector<std::pair<float, uint16_t>> pairs;
  for (size_t i = 0; i < plants.size(); ++i) {
    ValidateScores(plants[i].scores, plants[i].plant);
    for (float s : plants[i].scores) pairs.emplace_back(s, static_cast<uint16_t>(i));
  }
  std::sort(pairs.begin(), pairs.end());  // by score, then plant: deterministic
  sorted->clear();
  plant_of->clear();
  sorted->reserve(pairs.size());
  plant_of->reserve(pairs.size());
  for (const auto& [s, i] : pairs) {
    sorted->push_back(s);
    plant_of->push_back(i);
  }
}

// q̂ at the table's α values, for calibration.json (informative only).
Json QuantileTable(const ConformalQuantile& q) {
  Json qj = Json::object();
  for (double a : {0.05, 0.10, 0.15, 0.20}) qj[fmt::format("{:.2f}", a)] = NumberOrInf(q.Quantile(a));
  return qj;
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

std::vector<std::string> CalibrationStore::StratumNames() const {
  std::vector<std::string> names = {metadata.stratum};
  for (const ScoreStratum& s : other_strata) names.push_back(s.name);
  return names;
}

ConformalQuantile CalibrationStore::StratumQuantile(const std::string& name) const {
  if (name == metadata.stratum) return Quantile();
  for (const ScoreStratum& s : other_strata) {
    if (s.name == name) return ConformalQuantile::FromSorted(s.sorted_scores, "stratum " + name);
  }
  std::string have;
  for (const std::string& n : StratumNames()) have += (have.empty() ? "" : ", ") + n;
  throw UserError("calibration store", "no such stratum", name, "one of: " + have);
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
  j["stratum"] = stratum;
  Json strata_json = Json::array();
  for (size_t i = 0; i < strata.size(); ++i) {
    Json sq = Json::array();
    for (double v : strata_q_hat[i]) sq.push_back(NumberOrInf(v));
    strata_json.push_back({{"name", strata[i]}, {"n", strata_n[i]}, {"q_hat", sq}});
  }
  j["strata"] = strata_json;
  j["note"] = note;
  j["message"] = message;
  return j;
}

CalibrationStore BuildCalibrationStore(const std::vector<PlantScores>& plants,
                                       const CalibrationOptions& options,
                                       const std::string& stratum) {
  std::string error;
  if (!options.IsValid(&error)) throw UserError("calibration options", error);
  if (plants.size() > std::numeric_limits<uint16_t>::max()) {
    throw UserError("calibration plants", "too many plants", fmt::format("{}", plants.size()),
                    "at most 65535");
  }
  CalibrationStore store;
  CalibrationMetadata& m = store.metadata;
  for (const PlantScores& p : plants) {
    if (p.scores.empty()) {
      throw UserError(p.plant, "calibration plant has no scores", "0 rays", "at least one ray");
    }
    m.plants.push_back(p.plant);
    m.rays_per_plant.push_back(static_cast<int64_t>(p.scores.size()));
  }
  SortScores(plants, &store.sorted_scores, &store.plant_of_score);
  m.n = static_cast<int64_t>(store.sorted_scores.size());
  m.stratum = stratum;
  m.epsilon = options.epsilon;
  m.source = options.source;
  m.preset = options.preset;
  m.frames_per_plant = options.frames_per_plant;
  m.stats = ComputeStats(store.sorted_scores);
  m.created_at = NowUtc();
  return store;
}

void AddStratum(CalibrationStore* store, const std::string& name,
                const std::vector<PlantScores>& plants) {
  const CalibrationMetadata& m = store->metadata;
  if (plants.size() != m.plants.size()) {
    throw UserError("stratum " + name, "plants do not match the store's",
                    fmt::format("{} plants", plants.size()), fmt::format("{}", m.plants.size()));
  }
  for (const std::string& existing : store->StratumNames()) {
    if (existing == name) {
      throw UserError("stratum " + name, "the store already has it", name, "a new name");
    }
  }
  ScoreStratum s;
  s.name = name;
  for (size_t i = 0; i < plants.size(); ++i) {
    if (plants[i].plant != m.plants[i]) {
      throw UserError("stratum " + name, "plants do not match the store's", plants[i].plant,
                      m.plants[i]);
    }
    s.rays_per_plant.push_back(static_cast<int64_t>(plants[i].scores.size()));
  }
  SortScores(plants, &s.sorted_scores, &s.plant_of_score);
  store->other_strata.push_back(std::move(s));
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
  s.stratum = store.metadata.stratum;
  s.note = store.metadata.note;
  for (const std::string& name : store.StratumNames()) {
    const ConformalQuantile sq = store.StratumQuantile(name);
    s.strata.push_back(name);
    s.strata_n.push_back(sq.n());
    std::vector<double> qs;
    for (double a : alphas) qs.push_back(sq.Quantile(a));
    s.strata_q_hat.push_back(std::move(qs));
  }
  s.message = fmt::format("calibrated on {} plants, {} {} rays; q̂(0.1) = {:.4g}", s.num_plants,
                          s.num_scores, s.stratum, q.Quantile(0.1));
  for (size_t i = 1; i < s.strata.size(); ++i) {
    s.message += fmt::format("; stratum {}: {} rays, q̂(0.1) = {:.4g}", s.strata[i], s.strata_n[i],
                             store.StratumQuantile(s.strata[i]).Quantile(0.1));
  }
  if (!s.note.empty()) s.message += " (" + s.note + ")";
  return s;
}

void SaveCalibrationStore(const CalibrationStore& store, const std::filesystem::path& dir) {
  const CalibrationMetadata& m = store.metadata;
  THROW_CHECK_EQ(store.sorted_scores.size(), store.plant_of_score.size());
  THROW_CHECK_EQ(static_cast<int64_t>(store.sorted_scores.size()), m.n);
  WriteFileAtomic(dir / "scores.bin",
                  EncodeScoreFile(store.sorted_scores, store.plant_of_score, m.plants.size()));
  for (const ScoreStratum& st : store.other_strata) {
    WriteFileAtomic(dir / ("scores_" + st.name + ".bin"),
                    EncodeScoreFile(st.sorted_scores, st.plant_of_score, m.plants.size()));
  }

  Json j;
  j["format"] = "plantnerf-calibration";
  j["version"] = 2;
  j["scores_file"] = "scores.bin";
  j["stratum"] = m.stratum;
  j["variance_convention"] = m.variance_convention;
  j["note"] = m.note;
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
  j["q_hat"] = QuantileTable(store.Quantile());  // informative only; Load recomputes from the scores
  Json strata = Json::array();
  strata.push_back({{"name", m.stratum},
                    {"n", m.n},
                    {"scores_file", "scores.bin"},
                    {"rays_per_plant", m.rays_per_plant},
                    {"q_hat", QuantileTable(store.Quantile())}});
  for (const ScoreStratum& st : store.other_strata) {
    strata.push_back({{"name", st.name},
                      {"n", static_cast<int64_t>(st.sorted_scores.size())},
                      {"scores_file", "scores_" + st.name + ".bin"},
                      {"rays_per_plant", st.rays_per_plant},
                      {"q_hat", QuantileTable(store.StratumQuantile(st.name))}});
  }
  j["strata"] = strata;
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
  if (m.version != 1 && m.version != 2) {
    throw UserError(ctx + ": version", "unsupported store version", fmt::format("{}", m.version),
                    "1 or 2");
  }
  if (m.version == 1) {
    m.stratum = "all";
    m.variance_convention = "";
    m.note = "version 1 store: pooled, variance convention unknown";
  } else {
    m.stratum = JsonGet<std::string>(j, "stratum", ctx, "a stratum name");
    (void)ParseStratum(m.stratum, ctx + ": stratum");
    m.variance_convention = JsonGetOr<std::string>(j, "variance_convention", "", ctx, "a name");
    m.note = JsonGetOr<std::string>(j, "note", "", ctx, "a note");
  }
  if (m.variance_convention != kVarianceConventionPerChannel) {
    LogWarning("{}: the store's variance convention is \"{}\", not \"{}\" (a store from an older "
               "convention: its U's may be sums over RGB); recalibrate with this build",
               ctx, m.variance_convention, kVarianceConventionPerChannel);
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

  const std::vector<int64_t> counts = ReadScoreFile(bin_path, m.n, m.plants.size(),
                                                    &store.sorted_scores, &store.plant_of_score);
  if (counts != m.rays_per_plant) {
    throw UserError(bin_path.string(), "per-plant score counts do not match calibration.json", "",
                    "");
  }
  if (m.version >= 2) {
    const Json strata = JsonGetOr<Json>(j, "strata", Json::array(), ctx, "an array of strata");
    if (!strata.is_array())
      throw UserError(ctx + ": strata", "not an array", DescribeJson(strata), "an array");
    for (size_t i = 1; i < strata.size(); ++i) {  // [0] is the main stratum (scores.bin)
      const std::string sctx = fmt::format("{}: strata[{}]", ctx, i);
      ScoreStratum st;
      st.name = JsonGet<std::string>(strata[i], "name", sctx, "a stratum name");
      (void)ParseStratum(st.name, sctx + ": name");
      for (const std::string& seen : store.StratumNames()) {
        if (seen == st.name) {
          throw UserError(sctx + ": name", "stratum given twice", st.name, "each stratum once");
        }
      }
      const int64_t n = JsonGet<int64_t>(strata[i], "n", sctx, "the number of scores");
      st.rays_per_plant =
          JsonGet<std::vector<int64_t>>(strata[i], "rays_per_plant", sctx, "a count per plant");
      const std::filesystem::path file = dir / ("scores_" + st.name + ".bin");
      if (ReadScoreFile(file, n, m.plants.size(), &st.sorted_scores, &st.plant_of_score) !=
          st.rays_per_plant) {
        throw UserError(file.string(), "per-plant score counts do not match calibration.json", "",
                        "");
      }
      store.other_strata.push_back(std::move(st));
    }
  }
  m.stats = ComputeStats(store.sorted_scores);
  return store;
}

}  // namespace plantnerf::conformal
