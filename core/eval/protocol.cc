#include "core/eval/protocol.h"
#include "core/eval/protocol_internal.h"

#include <fmt/format.h>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <limits>
#include <map>
#include <numeric>
#include <set>

#include "core/conformal/baselines.h"
#include "core/conformal/evaluate.h"
#include "core/conformal/residual_file.h"
#include "core/util/check.h"
#include "core/util/file.h"
#include "core/util/rng.h"

namespace plantnerf::eval {
namespace fs = std::filesystem;
namespace {

constexpr double kNaN = std::numeric_limits<double>::quiet_NaN();

// Mean of curves of equal length (empty input: empty curve).
conformal::SparsificationCurve MeanCurve(
    const std::vector<const conformal::SparsificationCurve*>& curves) {
  conformal::SparsificationCurve mean;
  if (curves.empty()) return mean;
  const size_t n = curves.front()->fraction_removed.size();
  mean.fraction_removed = curves.front()->fraction_removed;
  mean.by_uncertainty.assign(n, 0.0);
  mean.oracle.assign(n, 0.0);
  for (const auto* c : curves) {
    THROW_CHECK_EQ(c->by_uncertainty.size(), n);
    for (size_t i = 0; i < n; ++i) {
      mean.by_uncertainty[i] += c->by_uncertainty[i] / curves.size();
      mean.oracle[i] += c->oracle[i] / curves.size();
    }
    mean.ause += c->ause / curves.size();
  }
  return mean;
}

}  // namespace

PlantQuality ReadPlantQuality(const fs::path& dir, bool compute_ssim) {
  PlantQuality q;
  q.psnr = q.ssim = q.train_seconds = kNaN;
  const fs::path summary = dir / "model" / "train_summary.json";
  std::error_code ec;
  if (fs::is_regular_file(summary, ec)) {
    try {
      const Json j = ReadJsonFile(summary);
      const std::string where = summary.string();
      if (j.contains("heldout_psnr") && j["heldout_psnr"].is_number()) {
        q.psnr = j["heldout_psnr"].get<double>();
      }
      if (j.contains("seconds") && j["seconds"].is_number()) q.train_seconds = j["seconds"].get<double>();
      q.iterations = JsonGetOr<int64_t>(j, "iterations", 0, where, "an integer");
      q.preset = JsonGetOr<std::string>(j, "preset", "", where, "a string");
    } catch (const std::exception& e) {
      q.note = e.what();
    }
  } else {
    q.note = "no model/train_summary.json";
  }
  if (compute_ssim || !std::isfinite(q.psnr)) {
    const HeldoutImageMetrics m = ComputeHeldoutImageMetrics(dir);
    if (compute_ssim) {
      q.ssim = m.ssim;
      q.ssim_views = m.views;
    }
    if (!std::isfinite(q.psnr)) q.psnr = m.psnr;
    if (!m.note.empty()) q.note += (q.note.empty() ? "" : "; ") + m.note;
  }
  return q;
}

PlantMethodMetrics MetricsOf(const conformal::MethodEvaluation& ev) {
  PlantMethodMetrics m;
  m.method = ev.method.name;
  for (const auto& a : ev.at_alpha) {
    m.coverage.push_back(a.coverage.pooled);
    m.width.push_back(a.mean_width);
    m.scale.push_back(a.scale);
  }
  m.reliability = ev.reliability.empirical;
  m.ece = ev.reliability.ece;
  m.ause = ev.ause;
  m.nll = ev.nll;
  return m;
}

std::string FieldText(const Json& j) {
  if (j.is_string()) return j.get<std::string>();
  if (j.is_number_integer()) return std::to_string(j.get<int64_t>());
  if (j.is_number()) return fmt::format("{:g}", j.get<double>());
  if (j.is_boolean()) return j.get<bool>() ? "true" : "false";
  return j.dump();
}

bool IsPlantProject(const fs::path& dir) {
  std::error_code ec;
  return fs::is_directory(dir / "model", ec) || fs::is_directory(dir / "maps", ec) ||
         fs::is_regular_file(dir / "project.json", ec);
}

Benchmark LoadBenchmark(const fs::path& dir) {
  RequireDirectory(dir, "benchmark folder");
  Benchmark bench;
  bench.dir = dir;
  bench.name = fs::weakly_canonical(dir).filename().string();
  const fs::path manifest = dir / "manifest.json";
  std::error_code ec;
  if (fs::is_regular_file(manifest, ec)) {
    bench.has_manifest = true;
    const Json j = ReadJsonFile(manifest);
    const std::string where = manifest.string();
    bench.name = JsonGetOr<std::string>(j, "name", bench.name, where, "a string");
    const Json defaults = j.contains("defaults") ? j["defaults"] : Json::object();
    if (!defaults.is_object()) {
      throw UserError(where, "key \"defaults\" has the wrong type", DescribeJson(defaults),
                      "an object of default plant options");
    }
    const Json plants = JsonGet<Json>(j, "plants", where, "an array of {\"name\", \"role\", …}");
    if (!plants.is_array()) {
      throw UserError(where, "key \"plants\" has the wrong type", DescribeJson(plants),
                      "an array of {\"name\", \"role\", …}");
    }
    std::set<std::string> seen;
    for (size_t i = 0; i < plants.size(); ++i) {
      const std::string ctx = fmt::format("{}: plants[{}]", where, i);
      BenchmarkPlant p;
      p.name = JsonGet<std::string>(plants[i], "name", ctx, "a plant name (its folder)");
      if (p.name.empty() || p.name.find('/') != std::string::npos || p.name == "." || p.name == "..") {
        throw UserError(ctx, "bad plant name", "\"" + p.name + "\"", "a folder name inside the benchmark");
      }
      if (!seen.insert(p.name).second) {
        throw UserError(ctx, "duplicate plant name", "\"" + p.name + "\"", "unique names");
      }
      p.role = JsonGetOr<std::string>(plants[i], "role", "", ctx, "\"train\", \"calibration\" or \"test\"");
      p.fields = defaults;
      for (const auto& [k, v] : plants[i].items()) p.fields[k] = v;
      p.dir = dir / p.name;
      p.has_residuals = fs::is_regular_file(conformal::ResidualFilePath(p.dir), ec);
      bench.plants.push_back(std::move(p));
    }
    if (bench.plants.empty()) {
      throw UserError(where, "the manifest lists no plants", "\"plants\": []", "at least one plant");
    }
  } else {
    std::vector<fs::path> dirs;
    for (const auto& entry : fs::directory_iterator(dir, ec)) {
      if (entry.is_directory() && IsPlantProject(entry.path())) dirs.push_back(entry.path());
    }
    std::sort(dirs.begin(), dirs.end());
    for (const fs::path& d : dirs) {
      BenchmarkPlant p;
      p.name = d.filename().string();
      p.dir = d;
      p.fields = Json::object();
      p.has_residuals = fs::is_regular_file(conformal::ResidualFilePath(d), ec);
      bench.plants.push_back(std::move(p));
    }
    if (bench.plants.empty()) {
      throw UserError(dir.string(), "empty benchmark: no manifest.json and no plant projects", "",
                      "a batch folder with manifest.json, or subfolders with model/, maps/ or "
                      "project.json");
    }
  }
  return bench;
}

bool ProtocolOptions::IsValid(std::string* error) const {
  auto fail = [&](const std::string& why) {
    if (error) *error = why;
    return false;
  };
  if (folds < 2) return fail(fmt::format("folds must be at least 2 (got {})", folds));
  if (alphas.empty()) return fail("no alpha levels");
  for (double a : alphas) {
    if (!(a > 0.0 && a < 1.0)) return fail(fmt::format("alpha {} is not in (0, 1)", a));
  }
  if (!(epsilon > 0.0 && epsilon <= 1.0)) return fail(fmt::format("epsilon {} is not in (0, 1]", epsilon));
  std::string why;
  if (!bootstrap.IsValid(&why)) return fail("bootstrap: " + why);
  if (sparsification_steps < 2) {
    return fail(fmt::format("sparsification_steps must be ≥ 2 (got {})", sparsification_steps));
  }
  return true;
}

Json ProtocolOptions::ToJson() const {
  return {{"folds", folds},
          {"alphas", alphas},
          {"epsilon", epsilon},
          {"seed", seed},
          {"bootstrap", {{"resamples", bootstrap.resamples},
                         {"confidence", bootstrap.confidence},
                         {"seed", bootstrap.seed}}},
          {"group_fields", group_fields},
          {"compute_ssim", compute_ssim},
          {"sparsification_steps", sparsification_steps}};
}

std::vector<int> AssignFolds(int n, int k, uint64_t seed) {
  THROW_CHECK_GE(n, 0);
  THROW_CHECK_GE(k, 1);
  std::vector<int> order(n);
  std::iota(order.begin(), order.end(), 0);
  Rng rng(seed);
  for (int i = n - 1; i > 0; --i) {
    std::swap(order[i], order[rng.UniformInt(static_cast<uint32_t>(i + 1))]);
  }
  const int folds = std::min(k, std::max(n, 1));
  std::vector<int> fold(n, 0);
  for (int i = 0; i < n; ++i) fold[order[i]] = i % folds;
  return fold;
}

std::vector<double> ParseAlphaList(const std::string& text, const std::string& option) {
  std::vector<double> alphas;
  size_t begin = 0;
  while (begin <= text.size()) {
    const size_t end = std::min(text.find(',', begin), text.size());
    const std::string item = text.substr(begin, end - begin);
    size_t used = 0;
    double value = 0.0;
    try {
      value = std::stod(item, &used);
    } catch (const std::exception&) {
      used = std::string::npos;
    }
    if (used != item.size()) {
      throw UserError(option, "not a number", "\"" + item + "\"",
                      "comma-separated levels in (0, 1), e.g. 0.05,0.1,0.15,0.2");
    }
    alphas.push_back(value);
    begin = end + 1;
  }
  return alphas;
}

OverPlants SummarizeOverPlants(const std::vector<double>& values, const BootstrapOptions& options) {
  std::vector<double> finite;
  for (double v : values) {
    if (std::isfinite(v)) finite.push_back(v);
  }
  OverPlants o;
  o.n = static_cast<int>(finite.size());
  if (finite.empty()) {
    o.mean.estimate = o.mean.lower = o.mean.upper = o.min = o.max = kNaN;
    return o;
  }
  o.mean = BootstrapMeanCi(finite, options);
  o.min = *std::min_element(finite.begin(), finite.end());
  o.max = *std::max_element(finite.begin(), finite.end());
  return o;
}

int ProtocolResult::MethodIndex(const std::string& name) const {
  for (size_t i = 0; i < methods.size(); ++i) {
    if (methods[i].method == name) return static_cast<int>(i);
  }
  return -1;
}

int ProtocolResult::AlphaIndex(double alpha) const {
  int best = 0;
  for (size_t i = 0; i < options.alphas.size(); ++i) {
    if (std::abs(options.alphas[i] - alpha) < std::abs(options.alphas[best] - alpha)) best = static_cast<int>(i);
  }
  return best;
}

namespace {

// "n_frames=30 preset=fast": the configuration fields a plant has, in options order.
std::string ConfigOf(const Json& fields, const ProtocolOptions& options) {
  std::string config;
  for (const std::string& f : options.config_fields) {
    if (!fields.is_object() || !fields.contains(f)) continue;
    config += (config.empty() ? "" : " ") + f + "=" + FieldText(fields[f]);
  }
  return config.empty() ? "(all)" : config;
}

// The reference configuration: the one that matches options.reference in every field it has;
// else the one with the most plants (first on ties).
std::string ReferenceConfig(const ProtocolResult& r, const ProtocolOptions& options,
                            std::vector<std::string>* notes) {
  std::map<std::string, int> count;
  for (const PlantResult& p : r.plants) ++count[p.config];
  for (const std::string& c : r.configs) {
    const PlantResult* any = nullptr;
    for (const PlantResult& p : r.plants) {
      if (p.config == c) any = &p;
    }
    bool match = true;
    for (const auto& [field, value] : options.reference) {
      if (any->fields.is_object() && any->fields.contains(field)) {
        match = match && FieldText(any->fields[field]) == value;
      }
    }
    if (match) return c;
  }
  std::string best = r.configs.front();
  for (const std::string& c : r.configs) {
    if (count[c] > count[best]) best = c;
  }
  notes->push_back(fmt::format("no configuration matches the reference; using the largest, {}", best));
  return best;
}

// The fold of each base plant (first-appearance order of `bases`).
std::map<std::string, int> FoldsOfBases(const std::vector<std::string>& bases, int folds,
                                        uint64_t seed) {
  const std::vector<int> fold = AssignFolds(static_cast<int>(bases.size()), folds, seed);
  std::map<std::string, int> of;
  for (size_t i = 0; i < bases.size(); ++i) of[bases[i]] = fold[i];
  return of;
}

// Method summaries over `tested` (plants with methods), as in paper Tables 5 and 9.
std::vector<MethodSummary> SummarizeMethods(const std::vector<const PlantResult*>& tested,
                                            const std::vector<std::string>& method_names,
                                            const ProtocolOptions& options) {
  std::vector<MethodSummary> out;
  const int mc_index = static_cast<int>(
      std::find(method_names.begin(), method_names.end(), "mc_dropout") - method_names.begin());
  const bool have_mc = mc_index < static_cast<int>(method_names.size());
  for (size_t m = 0; m < method_names.size(); ++m) {
    MethodSummary ms;
    ms.method = method_names[m];
    for (size_t a = 0; a < options.alphas.size(); ++a) {
      MethodAlphaSummary s;
      s.alpha = options.alphas[a];
      std::vector<double> cov, width, dev, dev_mc;
      double covered = 0.0, rays = 0.0;
      int within = 0;
      for (const PlantResult* pr : tested) {
        const PlantMethodMetrics& pm = pr->methods[m];
        cov.push_back(pm.coverage[a]);
        covered += pm.coverage[a] * pr->rays;
        rays += pr->rays;
        if (std::isfinite(pm.width[a])) {
          width.push_back(pm.width[a]);
        } else {
          ++s.infinite_width_plants;
        }
        if (pm.coverage[a] >= 1.0 - s.alpha - 0.05) ++within;
        dev.push_back(std::abs(pm.coverage[a] - (1.0 - s.alpha)));
        if (have_mc) dev_mc.push_back(std::abs(pr->methods[mc_index].coverage[a] - (1.0 - s.alpha)));
      }
      s.pooled_coverage = rays > 0 ? covered / rays : kNaN;
      s.coverage = SummarizeOverPlants(cov, options.bootstrap);
      s.width = SummarizeOverPlants(width, options.bootstrap);
      s.plants_within_5_points = tested.empty() ? kNaN : double(within) / tested.size();
      if (have_mc && static_cast<int>(m) != mc_index) s.vs_uncalibrated = WilcoxonSignedRank(dev, dev_mc);
      ms.at_alpha.push_back(s);
    }
    std::vector<double> ece, ause, nll;
    const size_t levels = tested.empty() ? 0 : tested.front()->methods[m].reliability.size();
    ms.mean_reliability.assign(levels, 0.0);
    for (const PlantResult* pr : tested) {
      const PlantMethodMetrics& pm = pr->methods[m];
      ece.push_back(pm.ece);
      ause.push_back(pm.ause);
      nll.push_back(pm.nll);
      for (size_t l = 0; l < levels; ++l) ms.mean_reliability[l] += pm.reliability[l] / tested.size();
    }
    ms.ece = SummarizeOverPlants(ece, options.bootstrap);
    ms.ause = SummarizeOverPlants(ause, options.bootstrap);
    ms.nll = SummarizeOverPlants(nll, options.bootstrap);
    out.push_back(std::move(ms));
  }
  return out;
}

// One test plant: every method calibrated on `calibration`, sparsification, regions.
void TestPlant(const std::vector<conformal::PlantResiduals>& calibration,
               const conformal::PlantResiduals& r, const std::vector<uint8_t>& regions,
               const std::vector<conformal::StratifiedResiduals>& calibration_strata,
               const conformal::StratifiedResiduals& test_strata,
               const ProtocolOptions& options, PlantResult* pr,
               std::vector<std::string>* method_names) {
  pr->strata = ComputePlantStrata(calibration_strata, test_strata, options);
  conformal::CoverageOptions cov;
  cov.alphas = options.alphas;
  cov.epsilon = options.epsilon;
  const auto evs = conformal::EvaluateMethods(calibration, {r}, cov);
  for (const auto& ev : evs) pr->methods.push_back(MetricsOf(ev));
  if (method_names->empty()) {
    for (const auto& ev : evs) method_names->push_back(ev.method.name);
  }
  using conformal::UncertaintySource;
  const int steps = options.sparsification_steps;
  pr->sparsification_total =
      conformal::ComputeSparsification(r.error, r.Uncertainty(UncertaintySource::kTotal), steps);
  pr->sparsification_aleatoric =
      conformal::ComputeSparsification(r.error, r.Uncertainty(UncertaintySource::kAleatoric), steps);
  pr->sparsification_epistemic =
      conformal::ComputeSparsification(r.error, r.Uncertainty(UncertaintySource::kEpistemic), steps);
  for (const PlantMethodMetrics& m : pr->methods) {
    if (m.method == "conformal") pr->regions = ComputeRegionStats(r, regions, m, options.epsilon);
  }
}

}  // namespace

ProtocolResult RunProtocol(const Benchmark& benchmark, const ProtocolOptions& options,
                           const ProtocolProgress& progress) {
  std::string error;
  if (!options.IsValid(&error)) throw UserError("evaluation protocol options", error);
  const auto start = std::chrono::steady_clock::now();
  auto say = [&](const std::string& line) {
    if (progress) progress(line);
  };
  ProtocolResult result;
  result.benchmark = benchmark.name;
  result.benchmark_dir = benchmark.dir;
  result.options = options;

  // Per plant: configuration, base plant, quality, residuals.
  std::vector<conformal::PlantResiduals> residuals;
  std::vector<std::vector<uint8_t>> region_labels;
  std::vector<std::vector<uint8_t>> plant_flags;  // per ray 1 plant / 0 background; empty: none
  std::vector<int> residual_plant;  // index into result.plants
  std::vector<std::string> bases;   // base plants with residuals, first-appearance order
  for (const BenchmarkPlant& bp : benchmark.plants) {
    PlantResult pr;
    pr.name = bp.name;
    pr.role = bp.role;
    pr.fields = bp.fields;
    pr.config = ConfigOf(bp.fields, options);
    pr.base = bp.fields.is_object() && bp.fields.contains(options.pair_field)
                  ? FieldText(bp.fields[options.pair_field])
                  : bp.name;
    if (std::find(result.configs.begin(), result.configs.end(), pr.config) == result.configs.end()) {
      result.configs.push_back(pr.config);
    }
    std::error_code ec;
    if (!fs::is_directory(bp.dir, ec)) {
      pr.quality.psnr = pr.quality.ssim = pr.quality.train_seconds = kNaN;
      pr.quality.note = "plant folder missing";
      result.notes.push_back(fmt::format("{}: folder {} is missing (not run yet?)", bp.name, bp.dir.string()));
      result.plants.push_back(std::move(pr));
      continue;
    }
    say(fmt::format("plant {}: reading", bp.name));
    pr.quality = ReadPlantQuality(bp.dir, options.compute_ssim);
    if (bp.has_residuals) {
      conformal::ResidualFileData d = conformal::ReadPlantResidualData(bp.dir);
      d.residuals.plant = bp.name;
      if (d.residuals.size() == 0) {
        result.notes.push_back(fmt::format("{}: maps/residuals.bin has no rays", bp.name));
      } else {
        pr.rays = static_cast<int64_t>(d.residuals.size());
        plant_flags.push_back(conformal::PlantFlagsOf(d));
        if (!plant_flags.back().empty()) {
          pr.plant_rays = std::count(plant_flags.back().begin(), plant_flags.back().end(), 1);
        }
        residual_plant.push_back(static_cast<int>(result.plants.size()));
        residuals.push_back(std::move(d.residuals));
        region_labels.push_back(std::move(d.regions));
        if (std::find(bases.begin(), bases.end(), pr.base) == bases.end()) bases.push_back(pr.base);
      }
    } else {
      result.notes.push_back(fmt::format("{}: no maps/residuals.bin (image metrics only)", bp.name));
    }
    result.plants.push_back(std::move(pr));
  }
  if (!result.configs.empty()) result.reference_config = ReferenceConfig(result, options, &result.notes);

  // Folds by base plant; calibration and test within each configuration.
  const int n_res = static_cast<int>(residuals.size());
  std::vector<std::string> method_names;
  if (n_res >= 2 && bases.size() >= 2) {
    result.folds_used = std::min<int>(options.folds, static_cast<int>(bases.size()));
    if (result.folds_used < options.folds) {
      result.notes.push_back(fmt::format("only {} base plants have residuals: {} folds instead of {}",
                                         bases.size(), result.folds_used, options.folds));
    }
    const auto fold_of = FoldsOfBases(bases, result.folds_used, options.seed);
    for (const std::string& config : result.configs) {
      for (int k = 0; k < result.folds_used; ++k) {
        std::vector<conformal::PlantResiduals> calibration;
        std::vector<conformal::StratifiedResiduals> calibration_strata;
        std::vector<int> test;
        for (int i = 0; i < n_res; ++i) {
          const PlantResult& pr = result.plants[residual_plant[i]];
          if (pr.config != config) continue;
          if (fold_of.at(pr.base) == k) {
            test.push_back(i);
          } else {
            calibration.push_back(residuals[i]);
            calibration_strata.push_back({residuals[i], plant_flags[i]});
          }
        }
        if (test.empty()) continue;
        if (calibration.empty()) {
          result.notes.push_back(fmt::format("{}, fold {}: no calibration plant in the configuration; "
                                             "{} plant(s) untested", config, k + 1, test.size()));
          continue;
        }
        say(fmt::format("{}, fold {}/{}: {} test plants, {} calibration plants", config, k + 1,
                        result.folds_used, test.size(), calibration.size()));
        for (int i : test) {
          PlantResult& pr = result.plants[residual_plant[i]];
          pr.fold = k;
          TestPlant(calibration, residuals[i], region_labels[i], calibration_strata,
                    {residuals[i], plant_flags[i]}, options, &pr, &method_names);
        }
      }
    }
  } else {
    result.notes.push_back(fmt::format(
        "{} plant(s) with residuals: the calibration protocol needs at least 2 (one to calibrate, "
        "one to test)",
        n_res));
  }

  // Method summaries and image quality over the reference configuration.
  std::vector<const PlantResult*> tested;
  std::vector<double> psnr, ssim;
  for (const PlantResult& pr : result.plants) {
    if (pr.config != result.reference_config) continue;
    if (!pr.methods.empty()) tested.push_back(&pr);
    psnr.push_back(pr.quality.psnr);
    ssim.push_back(pr.quality.ssim);
  }
  result.methods = SummarizeMethods(tested, method_names, options);
  {
    std::vector<const conformal::SparsificationCurve*> t, al, ep;
    for (const PlantResult* pr : tested) {
      t.push_back(&pr->sparsification_total);
      al.push_back(&pr->sparsification_aleatoric);
      ep.push_back(&pr->sparsification_epistemic);
    }
    result.mean_sparsification_total = MeanCurve(t);
    result.mean_sparsification_aleatoric = MeanCurve(al);
    result.mean_sparsification_epistemic = MeanCurve(ep);
  }
  result.psnr = SummarizeOverPlants(psnr, options.bootstrap);
  result.ssim = SummarizeOverPlants(ssim, options.bootstrap);
  result.groupings = ComputeGroupings(result);
  result.regions = SummarizeRegions(result);
  result.strata = SummarizeStrata(result);

  // Real projects: within-scene split and the reference plants across domains.
  std::vector<conformal::PlantResiduals> reference_residuals;
  for (int i = 0; i < n_res; ++i) {
    if (result.plants[residual_plant[i]].config == result.reference_config) {
      reference_residuals.push_back(residuals[i]);
    }
  }
  for (const BenchmarkPlant& bp : benchmark.real) {
    say(fmt::format("real project {}: reading", bp.name));
    result.real.push_back(EvaluateRealProject(bp, reference_residuals, options));
  }
  result.seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
  return result;
}

}  // namespace plantnerf::eval
