// Per-region uncertainty decomposition (paper Table 11): mean U_al and U_ep of the pixels (or
// points) of each labelled region — leaf surface, leaf edge, stem, fruit/flower, occluded for
// synth plants (core/synth/regions.h), organ masks for ROMI — and the epistemic share
// U_ep / (U_al + U_ep). Accumulates over any number of views.
#pragma once

#include <cstdint>
#include <map>
#include <string>
#include <vector>

#include "core/util/json.h"

namespace plantnerf::guidance {

// One row of the table.
struct RegionUncertainty {
  int label = 0;            // region label
  std::string name;         // its name ("leaf_surface", …; the label number when unnamed)
  int64_t count = 0;        // pixels / points
  double mean_u_al = 0.0;   // mean aleatoric variance
  double mean_u_ep = 0.0;   // mean epistemic variance
  double mean_u_total = 0.0;  // mean_u_al + mean_u_ep
  double epistemic_fraction = 0.0;  // mean_u_ep / mean_u_total (0 when the total is 0)
  std::string dominant;     // "epistemic" or "aleatoric"
};

// Sums per label; labels < 0 (and `ignore_label`) are skipped.
class RegionAccumulator {
 public:
  // `ignore_label`: background / no-label value that is not a region (default 0).
  explicit RegionAccumulator(int ignore_label = 0) : ignore_label_(ignore_label) {}
  // Adds n samples (labels, u_al, u_ep of the same pixels). Non-finite values are skipped.
  void Add(const int* labels, const float* u_al, const float* u_ep, int64_t n);
  // The table, in label order. `names` maps labels to names.
  std::vector<RegionUncertainty> Result(const std::map<int, std::string>& names = {}) const;

 private:
  struct Sum {
    int64_t count = 0;
    double u_al = 0, u_ep = 0;
  };
  int ignore_label_;
  std::map<int, Sum> sums_;
};

// Names of the synth region labels (core/synth/regions.h RegionLabel).
std::map<int, std::string> SynthRegionNames();

// The table as JSON (an array of rows).
Json RegionTableToJson(const std::vector<RegionUncertainty>& rows);

}  // namespace plantnerf::guidance
