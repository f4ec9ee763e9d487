// ComputeGroupings (protocol.h): the rows of paper Tables 6, 7 and 10, each against the
// reference configuration, paired by base plant.
#include <fmt/format.h>

#include <algorithm>
#include <cmath>
#include <map>

#include "core/eval/protocol.h"

namespace plantnerf::eval {
namespace {

// The text of `field` of a plant ("" when it has none).
std::string ValueOf(const PlantResult& p, const std::string& field) {
  if (!p.fields.is_object() || !p.fields.contains(field)) return "";
  return FieldText(p.fields[field]);
}

// True when `p` agrees with `ref` in every configuration field except `field`.
bool SameConfigExcept(const PlantResult& p, const PlantResult& ref, const std::string& field,
                      const ProtocolOptions& options) {
  for (const std::string& f : options.config_fields) {
    if (f != field && ValueOf(p, f) != ValueOf(ref, f)) return false;
  }
  return true;
}

double Coverage(const PlantResult& p, int method, int a) {
  return method >= 0 && !p.methods.empty() ? p.methods[method].coverage[a] : NAN;
}

// Row − reference per base plant present in both with finite values, and their signed-rank test.
PairedComparison Paired(const std::vector<const PlantResult*>& row,
                        const std::vector<const PlantResult*>& reference,
                        double (*value)(const PlantResult&, int, int), int method, int a,
                        const BootstrapOptions& bootstrap) {
  std::map<std::string, double> ref;
  for (const PlantResult* p : reference) ref[p->base] = value(*p, method, a);
  std::vector<double> x, y, d;
  for (const PlantResult* p : row) {
    const auto it = ref.find(p->base);
    const double v = value(*p, method, a);
    if (it == ref.end() || !std::isfinite(v) || !std::isfinite(it->second)) continue;
    x.push_back(v);
    y.push_back(it->second);
    d.push_back(v - it->second);
  }
  PairedComparison c;
  c.pairs = static_cast<int>(d.size());
  c.difference = SummarizeOverPlants(d, bootstrap);
  if (!d.empty()) c.wilcoxon = WilcoxonSignedRank(x, y);
  return c;
}

double Psnr(const PlantResult& p, int, int) { return p.quality.psnr; }

}  // namespace

std::vector<Grouping> ComputeGroupings(const ProtocolResult& r) {
  const ProtocolOptions& options = r.options;
  const int a10 = r.AlphaIndex(0.10);
  const int conf = r.MethodIndex("conformal");
  const int mc = r.MethodIndex("mc_dropout");
  const PlantResult* ref = nullptr;
  for (const PlantResult& p : r.plants) {
    if (p.config == r.reference_config) {
      ref = &p;
      break;
    }
  }
  std::vector<Grouping> out;
  if (!ref) return out;
  // Method indices refer to result.methods; plants store methods in the same order.
  for (const std::string& field : options.group_fields) {
    const bool config_field = std::find(options.config_fields.begin(), options.config_fields.end(),
                                        field) != options.config_fields.end();
    std::map<std::string, std::vector<const PlantResult*>> by_value;
    bool numeric = true;
    for (const PlantResult& p : r.plants) {
      if (!p.fields.is_object() || !p.fields.contains(field)) continue;
      const bool candidate = config_field ? SameConfigExcept(p, *ref, field, options)
                                          : p.config == r.reference_config;
      if (!candidate) continue;
      numeric = numeric && p.fields[field].is_number();
      by_value[FieldText(p.fields[field])].push_back(&p);
    }
    if (by_value.size() < 2) continue;
    Grouping g;
    g.field = field;
    g.reference_value = config_field ? ValueOf(*ref, field) : "";
    const auto ref_it = by_value.find(g.reference_value);
    for (const auto& [value, plants] : by_value) {
      GroupRow row;
      row.value = value;
      row.plants = static_cast<int>(plants.size());
      row.reference = config_field && value == g.reference_value;
      std::vector<double> p, s, t, cc, mcc, w, ause;
      for (const PlantResult* pr : plants) {
        p.push_back(pr->quality.psnr);
        s.push_back(pr->quality.ssim);
        t.push_back(pr->quality.train_seconds);
        cc.push_back(Coverage(*pr, conf, a10));
        mcc.push_back(Coverage(*pr, mc, a10));
        if (conf >= 0 && !pr->methods.empty()) w.push_back(pr->methods[conf].width[a10]);
        if (!pr->methods.empty()) ause.push_back(pr->sparsification_total.ause);
      }
      row.psnr = SummarizeOverPlants(p, options.bootstrap);
      row.ssim = SummarizeOverPlants(s, options.bootstrap);
      row.train_seconds = SummarizeOverPlants(t, options.bootstrap);
      row.conformal_coverage = SummarizeOverPlants(cc, options.bootstrap);
      row.mc_dropout_coverage = SummarizeOverPlants(mcc, options.bootstrap);
      row.conformal_width = SummarizeOverPlants(w, options.bootstrap);
      row.ause = SummarizeOverPlants(ause, options.bootstrap);
      if (config_field && !row.reference && ref_it != by_value.end()) {
        row.psnr_vs_reference = Paired(plants, ref_it->second, Psnr, -1, 0, options.bootstrap);
        row.coverage_vs_reference = Paired(plants, ref_it->second, Coverage, conf, a10, options.bootstrap);
      }
      g.rows.push_back(std::move(row));
    }
    if (numeric) {
      std::sort(g.rows.begin(), g.rows.end(), [](const GroupRow& a, const GroupRow& b) {
        return std::stod(a.value) < std::stod(b.value);
      });
    }
    out.push_back(std::move(g));
  }
  return out;
}

}  // namespace plantnerf::eval
