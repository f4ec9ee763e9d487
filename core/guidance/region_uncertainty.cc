#include "core/guidance/region_uncertainty.h"

#include <cmath>

namespace plantnerf::guidance {

void RegionAccumulator::Add(const int* labels, const float* u_al, const float* u_ep, int64_t n) {
  for (int64_t i = 0; i < n; ++i) {
    if (labels[i] < 0 || labels[i] == ignore_label_) continue;
    if (!std::isfinite(u_al[i]) || !std::isfinite(u_ep[i])) continue;
    Sum& s = sums_[labels[i]];
    ++s.count;
    s.u_al += u_al[i];
    s.u_ep += u_ep[i];
  }
}

std::vector<RegionUncertainty> RegionAccumulator::Result(const std::map<int, std::string>& names) const {
  std::vector<RegionUncertainty> rows;
  for (const auto& [label, s] : sums_) {
    RegionUncertainty r;
    r.label = label;
    auto it = names.find(label);
    r.name = it != names.end() ? it->second : std::to_string(label);
    r.count = s.count;
    r.mean_u_al = s.u_al / s.count;
    r.mean_u_ep = s.u_ep / s.count;
    r.mean_u_total = r.mean_u_al + r.mean_u_ep;
    r.epistemic_fraction = r.mean_u_total > 0 ? r.mean_u_ep / r.mean_u_total : 0.0;
    r.dominant = r.mean_u_ep > r.mean_u_al ? "epistemic" : "aleatoric";
    rows.push_back(r);
  }
  return rows;
}

std::map<int, std::string> SynthRegionNames() {
  return {{1, "leaf_surface"}, {2, "leaf_edge"}, {3, "stem"}, {4, "fruit_flower"}, {5, "occluded"}};
}

Json RegionTableToJson(const std::vector<RegionUncertainty>& rows) {
  Json j = Json::array();
  for (const auto& r : rows) {
    j.push_back({{"label", r.label}, {"region", r.name}, {"count", r.count},
                 {"u_al", r.mean_u_al}, {"u_ep", r.mean_u_ep}, {"u_total", r.mean_u_total},
                 {"epistemic_fraction", r.epistemic_fraction}, {"dominant", r.dominant}});
  }
  return j;
}

}  // namespace plantnerf::guidance
