// Per-region statistics (paper Table 11): ComputeRegionStats and SummarizeRegions (protocol.h).
#include <cmath>
#include <map>

#include "core/eval/protocol.h"
#include "core/synth/regions.h"
#include "core/util/check.h"

namespace plantnerf::eval {

std::vector<RegionStats> ComputeRegionStats(const conformal::PlantResiduals& residuals,
                                            const std::vector<uint8_t>& regions,
                                            const PlantMethodMetrics& conformal, double epsilon) {
  if (regions.empty()) return {};
  THROW_CHECK_EQ(regions.size(), residuals.size());
  struct Sum {
    int64_t rays = 0;
    double u_al = 0, u_ep = 0;
    std::vector<int64_t> covered;
  };
  const size_t n_alpha = conformal.scale.size();
  std::map<int, Sum> sums;
  for (size_t j = 0; j < regions.size(); ++j) {
    Sum& s = sums[regions[j]];
    if (s.covered.empty()) s.covered.assign(n_alpha, 0);
    ++s.rays;
    s.u_al += residuals.u_al[j];
    s.u_ep += residuals.u_ep[j];
    // Covered iff the score e / sqrt(U_total + ε) is ≤ q (scores.h).
    const double half = std::sqrt(double(residuals.u_al[j]) + residuals.u_ep[j] + epsilon);
    for (size_t a = 0; a < n_alpha; ++a) {
      if (residuals.error[j] <= conformal.scale[a] * half) ++s.covered[a];
    }
  }
  std::vector<RegionStats> out;
  for (const auto& [label, s] : sums) {
    RegionStats r;
    r.label = label;
    r.rays = s.rays;
    r.mean_u_al = s.u_al / s.rays;
    r.mean_u_ep = s.u_ep / s.rays;
    for (int64_t c : s.covered) r.coverage.push_back(double(c) / s.rays);
    out.push_back(std::move(r));
  }
  return out;
}

std::vector<RegionSummary> SummarizeRegions(const ProtocolResult& result) {
  const int a10 = result.AlphaIndex(0.10);
  struct PerPlant {
    int64_t rays = 0;
    std::vector<double> u_al, u_ep, fraction, coverage;
  };
  std::map<int, PerPlant> by_label;
  for (const PlantResult& p : result.plants) {
    if (p.config != result.reference_config) continue;
    for (const RegionStats& r : p.regions) {
      PerPlant& s = by_label[r.label];
      s.rays += r.rays;
      s.u_al.push_back(r.mean_u_al);
      s.u_ep.push_back(r.mean_u_ep);
      const double total = r.mean_u_al + r.mean_u_ep;
      s.fraction.push_back(total > 0 ? r.mean_u_ep / total : NAN);
      s.coverage.push_back(r.coverage[a10]);
    }
  }
  std::vector<RegionSummary> out;
  const BootstrapOptions& b = result.options.bootstrap;
  // Plant regions first (1 … 5), background (0) last.
  for (int label : {1, 2, 3, 4, 5, 0}) {
    const auto it = by_label.find(label);
    if (it == by_label.end()) continue;
    RegionSummary s;
    s.label = label;
    s.name = label == 0 ? "background (no plant)" : synth::RegionName(static_cast<synth::RegionLabel>(label));
    s.rays = it->second.rays;
    s.u_al = SummarizeOverPlants(it->second.u_al, b);
    s.u_ep = SummarizeOverPlants(it->second.u_ep, b);
    s.epistemic_fraction = SummarizeOverPlants(it->second.fraction, b);
    s.coverage = SummarizeOverPlants(it->second.coverage, b);
    out.push_back(std::move(s));
  }
  return out;
}

}  // namespace plantnerf::eval
