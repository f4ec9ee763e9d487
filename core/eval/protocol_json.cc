// ProtocolResult::ToJson (protocol.h): results.json of `plantnerf eval`.
#include <cmath>

#include "core/conformal/metrics.h"
#include "core/eval/protocol.h"

namespace plantnerf::eval {
namespace {

Json Num(double v) {
  if (std::isnan(v)) return nullptr;
  if (std::isinf(v)) return v > 0 ? "inf" : "-inf";
  return v;
}

Json OverPlantsJson(const OverPlants& o) {
  return {{"mean", Num(o.mean.estimate)}, {"lower", Num(o.mean.lower)},
          {"upper", Num(o.mean.upper)},   {"min", Num(o.min)},
          {"max", Num(o.max)},            {"n", o.n}};
}

Json CurveJson(const conformal::SparsificationCurve& c) {
  return {{"fraction_removed", c.fraction_removed},
          {"by_uncertainty", c.by_uncertainty},
          {"oracle", c.oracle},
          {"ause", Num(c.ause)}};
}

Json WilcoxonJson(const WilcoxonResult& w) {
  return {{"n", w.n}, {"w_plus", w.w_plus}, {"w_minus", w.w_minus},
          {"p_value", Num(w.p_value)}, {"exact", w.exact}};
}

Json PairedJson(const PairedComparison& c) {
  return {{"pairs", c.pairs}, {"difference", OverPlantsJson(c.difference)},
          {"wilcoxon", WilcoxonJson(c.wilcoxon)}};
}

Json MethodMetricsJson(const PlantMethodMetrics& m) {
  Json cov = Json::array(), width = Json::array(), scale = Json::array();
  for (size_t a = 0; a < m.coverage.size(); ++a) {
    cov.push_back(Num(m.coverage[a]));
    width.push_back(Num(m.width[a]));
    scale.push_back(Num(m.scale[a]));
  }
  return {{"coverage", cov}, {"width", width}, {"scale", scale},
          {"ece", Num(m.ece)},  {"ause", Num(m.ause)}, {"nll", Num(m.nll)}};
}

Json RealCalibrationJson(const RealCalibration& c) {
  Json methods = Json::object();
  for (const PlantMethodMetrics& m : c.methods) methods[m.method] = MethodMetricsJson(m);
  return {{"description", c.description}, {"calibration_rays", c.calibration_rays},
          {"test_rays", c.test_rays}, {"methods", methods}, {"note", c.note}};
}

Json ExtrasJson(const ProtocolResult& r) {
  Json j;
  j["reference_config"] = r.reference_config;
  j["configs"] = r.configs;
  Json regions = Json::array();
  for (const RegionSummary& s : r.regions) {
    regions.push_back({{"label", s.label}, {"name", s.name}, {"rays", s.rays},
                       {"u_al", OverPlantsJson(s.u_al)}, {"u_ep", OverPlantsJson(s.u_ep)},
                       {"epistemic_fraction", OverPlantsJson(s.epistemic_fraction)},
                       {"conformal_coverage", OverPlantsJson(s.coverage)}});
  }
  j["regions"] = regions;
  Json strata = Json::array();
  for (const StratumSummary& st : r.strata) {
    Json pooled = Json::array(), cov = Json::array();
    for (double v : st.pooled_coverage) pooled.push_back(Num(v));
    for (const OverPlants& o : st.coverage) cov.push_back(OverPlantsJson(o));
    strata.push_back({{"stratum", st.stratum}, {"plants", st.plants}, {"rays", st.rays},
                      {"pooled_coverage", pooled}, {"coverage_per_plant", cov}});
  }
  j["strata"] = strata;
  Json real = Json::array();
  for (const RealPlantResult& p : r.real) {
    real.push_back({{"name", p.name}, {"dir", p.dir.string()}, {"rays", p.rays},
                    {"heldout_views", p.heldout_views}, {"psnr", Num(p.quality.psnr)},
                    {"ssim", Num(p.quality.ssim)}, {"note", p.quality.note},
                    {"within_scene", RealCalibrationJson(p.within)},
                    {"cross_domain", RealCalibrationJson(p.cross)}});
  }
  j["real"] = real;
  return j;
}

}  // namespace

Json ProtocolResult::ToJson() const {
  Json j;
  j["benchmark"] = benchmark;
  j["benchmark_dir"] = benchmark_dir.string();
  j["options"] = options.ToJson();
  j["folds_used"] = folds_used;
  j["seconds"] = seconds;
  j["notes"] = notes;
  j["psnr"] = OverPlantsJson(psnr);
  j["ssim"] = OverPlantsJson(ssim);
  Json plants_json = Json::array();
  for (const PlantResult& p : plants) {
    Json pj = {{"name", p.name},
               {"role", p.role},
               {"config", p.config},
               {"base", p.base},
               {"fields", p.fields},
               {"fold", p.fold},
               {"rays", p.rays},
               {"psnr", Num(p.quality.psnr)},
               {"ssim", Num(p.quality.ssim)},
               {"ssim_views", p.quality.ssim_views},
               {"train_seconds", Num(p.quality.train_seconds)},
               {"iterations", p.quality.iterations},
               {"preset", p.quality.preset},
               {"note", p.quality.note}};
    Json mj = Json::object();
    for (const PlantMethodMetrics& m : p.methods) mj[m.method] = MethodMetricsJson(m);
    pj["methods"] = mj;
    Json rj = Json::array();
    for (const RegionStats& s : p.regions) {
      rj.push_back({{"label", s.label}, {"rays", s.rays}, {"mean_u_al", s.mean_u_al},
                    {"mean_u_ep", s.mean_u_ep}, {"conformal_coverage", s.coverage}});
    }
    if (!p.regions.empty()) pj["regions"] = rj;
    pj["plant_rays"] = p.plant_rays;
    Json sj = Json::array();
    for (const PlantStratumCoverage& st : p.strata) {
      Json cov = Json::array(), q = Json::array();
      for (double v : st.coverage) cov.push_back(Num(v));
      for (double v : st.q_hat) q.push_back(Num(v));
      sj.push_back({{"stratum", st.stratum}, {"rays", st.rays},
                    {"calibration_rays", st.calibration_rays}, {"coverage", cov}, {"q_hat", q}});
    }
    if (!p.strata.empty()) pj["strata"] = sj;
    if (!p.methods.empty()) {
      pj["ause_total"] = Num(p.sparsification_total.ause);
      pj["ause_aleatoric"] = Num(p.sparsification_aleatoric.ause);
      pj["ause_epistemic"] = Num(p.sparsification_epistemic.ause);
    }
    plants_json.push_back(pj);
  }
  j["plants"] = plants_json;
  Json methods_json = Json::array();
  for (const MethodSummary& m : methods) {
    Json at = Json::array();
    for (const MethodAlphaSummary& s : m.at_alpha) {
      Json sj = {{"alpha", s.alpha},
                 {"pooled_coverage", Num(s.pooled_coverage)},
                 {"coverage", OverPlantsJson(s.coverage)},
                 {"width", OverPlantsJson(s.width)},
                 {"infinite_width_plants", s.infinite_width_plants},
                 {"plants_within_5_points", Num(s.plants_within_5_points)}};
      if (s.vs_uncalibrated.n > 0 || s.vs_uncalibrated.num_zeros > 0) {
        sj["wilcoxon_abs_coverage_error_vs_mc_dropout"] = WilcoxonJson(s.vs_uncalibrated);
      }
      at.push_back(sj);
    }
    methods_json.push_back({{"method", m.method},
                            {"at_alpha", at},
                            {"ece", OverPlantsJson(m.ece)},
                            {"ause", OverPlantsJson(m.ause)},
                            {"nll", OverPlantsJson(m.nll)},
                            {"mean_reliability", m.mean_reliability}});
  }
  j["methods"] = methods_json;
  j["confidence_levels"] = conformal::ConfidenceLevels();
  j["sparsification"] = {{"total", CurveJson(mean_sparsification_total)},
                         {"aleatoric", CurveJson(mean_sparsification_aleatoric)},
                         {"epistemic", CurveJson(mean_sparsification_epistemic)}};
  Json groups = Json::array();
  for (const Grouping& g : groupings) {
    Json rows = Json::array();
    for (const GroupRow& r : g.rows) {
      rows.push_back({{"value", r.value},
                      {"plants", r.plants},
                      {"reference", r.reference},
                      {"conformal_width", OverPlantsJson(r.conformal_width)},
                      {"ause", OverPlantsJson(r.ause)},
                      {"psnr_vs_reference", PairedJson(r.psnr_vs_reference)},
                      {"coverage_vs_reference", PairedJson(r.coverage_vs_reference)},
                      {"psnr", OverPlantsJson(r.psnr)},
                      {"ssim", OverPlantsJson(r.ssim)},
                      {"train_seconds", OverPlantsJson(r.train_seconds)},
                      {"conformal_coverage", OverPlantsJson(r.conformal_coverage)},
                      {"mc_dropout_coverage", OverPlantsJson(r.mc_dropout_coverage)}});
    }
    groups.push_back({{"field", g.field}, {"reference_value", g.reference_value}, {"rows", rows}});
  }
  j["groupings"] = groups;
  j.update(ExtrasJson(*this));
  return j;
}

}  // namespace plantnerf::eval
