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
    for (const PlantMethodMetrics& m : p.methods) {
      Json cov = Json::array(), width = Json::array(), scale = Json::array();
      for (size_t a = 0; a < m.coverage.size(); ++a) {
        cov.push_back(Num(m.coverage[a]));
        width.push_back(Num(m.width[a]));
        scale.push_back(Num(m.scale[a]));
      }
      mj[m.method] = {{"coverage", cov}, {"width", width}, {"scale", scale},
                      {"ece", Num(m.ece)},  {"ause", Num(m.ause)}, {"nll", Num(m.nll)}};
    }
    pj["methods"] = mj;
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
        sj["wilcoxon_abs_coverage_error_vs_mc_dropout"] = {
            {"n", s.vs_uncalibrated.n},
            {"w_plus", s.vs_uncalibrated.w_plus},
            {"w_minus", s.vs_uncalibrated.w_minus},
            {"p_value", Num(s.vs_uncalibrated.p_value)},
            {"exact", s.vs_uncalibrated.exact}};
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
                      {"psnr", OverPlantsJson(r.psnr)},
                      {"ssim", OverPlantsJson(r.ssim)},
                      {"train_seconds", OverPlantsJson(r.train_seconds)},
                      {"conformal_coverage", OverPlantsJson(r.conformal_coverage)},
                      {"mc_dropout_coverage", OverPlantsJson(r.mc_dropout_coverage)}});
    }
    groups.push_back({{"field", g.field}, {"rows", rows}});
  }
  j["groupings"] = groups;
  return j;
}

}  // namespace plantnerf::eval
