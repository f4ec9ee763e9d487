// Plant and background strata of the protocol: ComputePlantStrata and SummarizeStrata
// (protocol.h).
#include <cmath>
#include <limits>
#include <map>

#include "core/eval/protocol.h"

namespace plantnerf::eval {

std::vector<PlantStratumCoverage> ComputePlantStrata(
    const std::vector<conformal::StratifiedResiduals>& calibration,
    const conformal::StratifiedResiduals& test, const ProtocolOptions& options) {
  if (!test.HasStrata() || !conformal::AllHaveStrata(calibration) || calibration.empty()) return {};
  std::vector<conformal::StratumCoverage> strata = conformal::EvaluatePlantBackgroundStrata(
      calibration, {test}, options.alphas, options.epsilon);
  const auto pooled =
      conformal::EvaluatePooledOnStrata(calibration, {test}, options.alphas, options.epsilon);
  strata.insert(strata.end(), pooled.begin(), pooled.end());
  std::vector<PlantStratumCoverage> out;
  for (const conformal::StratumCoverage& s : strata) {
    PlantStratumCoverage p;
    p.stratum = s.stratum;
    p.rays = s.test_rays;
    p.calibration_rays = s.calibration_rays;
    p.q_hat = s.q_hat;
    for (const conformal::CoverageReport& c : s.coverage) {
      p.coverage.push_back(s.test_rays > 0 ? c.pooled : std::numeric_limits<double>::quiet_NaN());
    }
    out.push_back(std::move(p));
  }
  return out;
}

std::vector<StratumSummary> SummarizeStrata(const ProtocolResult& result) {
  const size_t n_alpha = result.options.alphas.size();
  struct Sum {
    int plants = 0;
    int64_t rays = 0;
    std::vector<double> covered;                 // per α: Σ coverage × rays
    std::vector<std::vector<double>> per_plant;  // per α
  };
  std::vector<std::string> order;
  std::map<std::string, Sum> sums;
  for (const PlantResult& p : result.plants) {
    if (p.config != result.reference_config) continue;
    for (const PlantStratumCoverage& s : p.strata) {
      if (!sums.count(s.stratum)) {
        order.push_back(s.stratum);
        sums[s.stratum].covered.assign(n_alpha, 0.0);
        sums[s.stratum].per_plant.assign(n_alpha, {});
      }
      if (s.rays == 0) continue;
      Sum& sum = sums[s.stratum];
      ++sum.plants;
      sum.rays += s.rays;
      for (size_t a = 0; a < n_alpha && a < s.coverage.size(); ++a) {
        sum.covered[a] += s.coverage[a] * static_cast<double>(s.rays);
        sum.per_plant[a].push_back(s.coverage[a]);
      }
    }
  }
  std::vector<StratumSummary> out;
  for (const std::string& name : order) {
    const Sum& sum = sums[name];
    StratumSummary s;
    s.stratum = name;
    s.plants = sum.plants;
    s.rays = sum.rays;
    for (size_t a = 0; a < n_alpha; ++a) {
      s.pooled_coverage.push_back(sum.rays > 0 ? sum.covered[a] / static_cast<double>(sum.rays)
                                               : std::numeric_limits<double>::quiet_NaN());
      s.coverage.push_back(SummarizeOverPlants(sum.per_plant[a], result.options.bootstrap));
    }
    out.push_back(std::move(s));
  }
  return out;
}

}  // namespace plantnerf::eval
