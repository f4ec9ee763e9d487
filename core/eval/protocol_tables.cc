#include "core/eval/protocol_tables.h"

#include <fmt/format.h>

#include <array>
#include <cmath>
#include <limits>
#include <set>

#include "core/eval/statistics.h"

namespace plantnerf::eval {
namespace {

std::string F(double v, int decimals) {
  if (std::isnan(v)) return "n/a";
  if (std::isinf(v)) return v > 0 ? "∞" : "−∞";
  return fmt::format("{:.{}f}", v, decimals);
}

std::string P(double p) {
  if (std::isnan(p)) return "n/a";
  return p < 0.001 ? fmt::format("{:.1e}", p) : fmt::format("{:.3f}", p);
}

const char* kCi = "mean [95 % bootstrap CI over plants]";

// Values of `field` over the plants (as text), to explain a missing grouping.
std::set<std::string> FieldValues(const ProtocolResult& r, const std::string& field) {
  std::set<std::string> values;
  for (const PlantResult& p : r.plants) {
    if (p.fields.is_object() && p.fields.contains(field)) {
      const Json& v = p.fields[field];
      values.insert(v.is_string() ? v.get<std::string>() : v.dump());
    }
  }
  return values;
}

const Grouping* FindGrouping(const ProtocolResult& r, const std::string& field) {
  for (const Grouping& g : r.groupings) {
    if (g.field == field) return &g;
  }
  return nullptr;
}

std::string WhyNoGrouping(const ProtocolResult& r, const std::string& field) {
  const auto values = FieldValues(r, field);
  if (values.empty()) return fmt::format("No data: no plant's manifest entry has \"{}\".", field);
  return fmt::format("No data: every plant has {} = {}; the benchmark has no other value to compare.",
                     field, *values.begin());
}

std::string Wilcoxon(const WilcoxonResult& w) {
  if (w.n == 0) return w.num_zeros > 0 ? "p = 1 (all ties)" : "—";
  return fmt::format("p = {} (n = {}, W+ = {:g})", P(w.p_value), w.n, w.w_plus);
}

// "−0.52 [−0.80, −0.20], p = 0.004 (n = 10), Holm p = 0.016": a paired difference, its
// signed-rank test and the Holm-adjusted p (`holm_p`; omitted when NaN); "ref" for the reference
// row, "—" when nothing pairs.
std::string PairedCell(const GroupRow& row, const PairedComparison& c, int decimals, bool percent,
                       double holm_p) {
  if (row.reference) return "ref";
  if (c.pairs == 0) return "— (no paired base plant)";
  std::string cell = FormatOverPlants(c.difference, decimals, percent) + ", " + Wilcoxon(c.wilcoxon);
  if (!std::isnan(holm_p)) cell += ", Holm p = " + P(holm_p);
  return cell;
}

// Holm-adjusted p-values of a grouping's paired tests (ΔPSNR and Δcoverage of every non-reference
// row with at least one non-zero difference: one family per grouping): per row, {PSNR, coverage};
// NaN where a cell has no test.
std::vector<std::array<double, 2>> HolmOfGrouping(const Grouping& g) {
  std::vector<double> raw;
  std::vector<std::pair<size_t, int>> where;
  for (size_t i = 0; i < g.rows.size(); ++i) {
    const GroupRow& row = g.rows[i];
    if (row.reference) continue;
    const PairedComparison* cells[2] = {&row.psnr_vs_reference, &row.coverage_vs_reference};
    for (int k = 0; k < 2; ++k) {
      if (cells[k]->pairs == 0 || cells[k]->wilcoxon.n == 0) continue;
      raw.push_back(cells[k]->wilcoxon.p_value);
      where.emplace_back(i, k);
    }
  }
  const double nan = std::numeric_limits<double>::quiet_NaN();
  std::vector<std::array<double, 2>> out(g.rows.size(), {nan, nan});
  const AdjustedPValues adjusted = HolmAdjust(raw);
  for (size_t j = 0; j < where.size(); ++j) out[where[j].first][where[j].second] = adjusted.adjusted[j];
  return out;
}

// Header cells of the paired comparisons.
const std::vector<std::string> kPairedHeader = {"Δ PSNR dB vs ref, Wilcoxon", "Δ conformal cov. % vs ref, Wilcoxon"};

// Notes of the paired columns.
std::string PairedNote(const ProtocolResult& r, const std::string& field) {
  return fmt::format("Rows: plants that agree with the reference configuration ({}) in every "
                     "configuration field but {}; calibrated and tested within their own "
                     "configuration. Δ = row − reference per base plant (\"{}\"), mean [95 % "
                     "bootstrap CI]; Wilcoxon: two-sided signed-rank test of the paired values; "
                     "Holm p: adjusted over this grouping's paired tests (both columns, every row).",
                     r.reference_config, field, r.options.pair_field);
}

void GroupTable(const ProtocolResult& r, const std::string& field, bool with_time, TextTable& t) {
  const Grouping* g = FindGrouping(r, field);
  if (!g) {
    t.notes.push_back(WhyNoGrouping(r, field));
    return;
  }
  const std::vector<std::array<double, 2>> holm = HolmOfGrouping(*g);
  for (size_t i = 0; i < g->rows.size(); ++i) {
    const GroupRow& row = g->rows[i];
    std::vector<std::string> cells = {row.value, std::to_string(row.plants),
                                      FormatOverPlants(row.psnr, 2), FormatOverPlants(row.ssim, 3)};
    if (with_time) cells.push_back(FormatOverPlants(row.train_seconds, 0));
    cells.push_back(FormatOverPlants(row.conformal_coverage, 1, true));
    cells.push_back(FormatOverPlants(row.mc_dropout_coverage, 1, true));
    cells.push_back(PairedCell(row, row.psnr_vs_reference, 2, false, holm[i][0]));
    cells.push_back(PairedCell(row, row.coverage_vs_reference, 1, true, holm[i][1]));
    t.rows.push_back(cells);
  }
  t.notes.push_back(PairedNote(r, field));
}

// Header with the paired columns appended.
std::vector<std::string> WithPaired(std::vector<std::string> header) {
  header.insert(header.end(), kPairedHeader.begin(), kPairedHeader.end());
  return header;
}

TextTable NewTable(std::string id, std::string title, std::vector<std::string> header) {
  TextTable t;
  t.id = std::move(id);
  t.title = std::move(title);
  t.header = std::move(header);
  return t;
}

// Width cell: mean [CI] over plants with a finite width, and how many plants had none.
std::string WidthCell(const MethodAlphaSummary& s) {
  std::string width = FormatOverPlants(s.width, 4);
  if (s.infinite_width_plants > 0) width += fmt::format(" ({} plants ∞)", s.infinite_width_plants);
  return width;
}

// The real projects: one row per project, calibration and method; cov. % / width per α.
TextTable RealTable(const ProtocolResult& r) {
  std::vector<std::string> header = {"project", "held-out views", "PSNR dB", "SSIM", "calibration",
                                     "method"};
  for (double a : r.options.alphas) header.push_back(fmt::format("α={:.2f} cov. % / width", a));
  TextTable t = NewTable("real", "Real data — held-out quality and coverage", header);
  for (const RealPlantResult& p : r.real) {
    for (const auto* c : {&p.within, &p.cross}) {
      const std::string which = c == &p.within ? "within scene" : "synth → real";
      if (c->methods.empty()) {
        t.rows.push_back({p.name, std::to_string(p.heldout_views), F(p.quality.psnr, 2),
                          F(p.quality.ssim, 3), which, "— (" + c->note + ")"});
        continue;
      }
      for (const PlantMethodMetrics& m : c->methods) {
        std::vector<std::string> cells = {p.name, std::to_string(p.heldout_views),
                                          F(p.quality.psnr, 2), F(p.quality.ssim, 3), which, m.method};
        for (size_t a = 0; a < m.coverage.size(); ++a) {
          cells.push_back(F(100 * m.coverage[a], 1) + " / " + F(m.width[a], 4));
        }
        t.rows.push_back(cells);
      }
    }
  }
  if (r.real.empty()) t.notes.push_back("No real projects (`plantnerf eval … --real P`).");
  for (const RealPlantResult& p : r.real) {
    t.notes.push_back(fmt::format("{}: within scene = {} ({} → {} rays); synth → real = {} ({} → {} "
                                  "rays).", p.name, p.within.description, p.within.calibration_rays,
                                  p.within.test_rays, p.cross.description, p.cross.calibration_rays,
                                  p.cross.test_rays));
  }
  t.notes.push_back("PSNR: model/train_summary.json held-out PSNR; SSIM of the K-pass mean colour "
                    "maps. Width: mean ball diameter 2·q·sqrt(U_total+ε) (colour units); "
                    "mc_dropout is the uncalibrated Gaussian interval of U_total. Real scenes have "
                    "no ground-truth regions or mesh beyond what their dataset provides.");
  return t;
}

// Plant and background strata over the reference configuration's test plants, per α.
TextTable StrataTable(const ProtocolResult& r) {
  TextTable t = NewTable("strata", "Plant and background rays — Mondrian split conformal",
                         {"stratum", "q̂ from", "α", "target %", "plants", "rays",
                          "pooled coverage %", "per-plant coverage %", "per-plant min–max %"});
  for (const StratumSummary& s : r.strata) {
    const bool pooled_q = s.stratum.find("_pooled_q") != std::string::npos;
    const std::string name = pooled_q ? s.stratum.substr(0, s.stratum.find("_pooled_q")) : s.stratum;
    for (size_t a = 0; a < r.options.alphas.size(); ++a) {
      const OverPlants& c = s.coverage[a];
      t.rows.push_back({name, pooled_q ? "all rays (pooled)" : name + " rays",
                        F(r.options.alphas[a], 2), F(100 * (1 - r.options.alphas[a]), 1),
                        std::to_string(s.plants), std::to_string(s.rays),
                        F(100 * s.pooled_coverage[a], 2), FormatOverPlants(c, 1, true),
                        F(100 * c.min, 1) + "–" + F(100 * c.max, 1)});
    }
  }
  if (r.strata.empty()) {
    t.notes.push_back("No data: no test plant's maps/residuals.bin has plant flags (version 3, "
                      "from plant masks) or region labels (version 2, synth).");
  }
  t.notes.push_back("Stratum of a ray: its plant flag (the view's plant mask), else its synth "
                    "region label (> 0: the ray hits the plant). q̂ from \"plant rays\": the fold's "
                    "calibration plants' plant rays only (likewise background); \"all rays "
                    "(pooled)\": one q̂ from every calibration ray, as before strata. Pooled "
                    "coverage: covered / rays over all test plants of the reference configuration; "
                    "per-plant: " + std::string(kCi) + ". Guarantee per stratum s (exchangeable "
                    "plants): coverage in [1−α, 1−α + 1/(n_s+1)] in expectation.");
  return t;
}

// Per plant: each stratum's coverage under its own q̂ and under the pooled q̂.
TextTable PlantStrataTable(const ProtocolResult& r) {
  std::vector<std::string> header = {"plant", "fold", "plant rays", "background rays"};
  for (double a : r.options.alphas) header.push_back(fmt::format("plant α={:.2f} %", a));
  for (double a : r.options.alphas) header.push_back(fmt::format("background α={:.2f} %", a));
  header.push_back("plant, pooled q̂, α=0.10 %");
  TextTable t = NewTable("plant_strata", "Per plant — plant and background strata", header);
  const int a10 = r.AlphaIndex(0.10);
  for (const PlantResult& p : r.plants) {
    if (p.strata.empty()) continue;
    auto find = [&](const std::string& name) -> const PlantStratumCoverage* {
      for (const PlantStratumCoverage& s : p.strata) {
        if (s.stratum == name) return &s;
      }
      return nullptr;
    };
    const PlantStratumCoverage* plant = find("plant");
    const PlantStratumCoverage* bg = find("background");
    const PlantStratumCoverage* pooled = find("plant_pooled_q");
    std::vector<std::string> row = {p.name, p.fold >= 0 ? std::to_string(p.fold + 1) : "—",
                                    plant ? std::to_string(plant->rays) : "—",
                                    bg ? std::to_string(bg->rays) : "—"};
    for (const PlantStratumCoverage* s : {plant, bg}) {
      for (size_t a = 0; a < r.options.alphas.size(); ++a) {
        row.push_back(s && a < s->coverage.size() ? F(100 * s->coverage[a], 1) : "—");
      }
    }
    row.push_back(pooled && a10 >= 0 ? F(100 * pooled->coverage[a10], 1) : "—");
    t.rows.push_back(std::move(row));
  }
  if (t.rows.empty()) t.notes.push_back("No data: no plant flags (see the strata table).");
  t.notes.push_back("Each plant as a test plant of its fold; coverage under the q̂ of the same "
                    "stratum of the fold's calibration plants (last column: today's pooled q̂ on "
                    "the plant rays). Per-plant coverage is conditional on the plant and has no "
                    "guarantee.");
  return t;
}

}  // namespace

std::string FormatOverPlants(const OverPlants& o, int decimals, bool percent) {
  if (o.n == 0 || !std::isfinite(o.mean.estimate)) return "n/a";
  const double s = percent ? 100.0 : 1.0;
  if (o.n == 1) return F(s * o.mean.estimate, decimals) + " (1 plant)";
  return fmt::format("{} [{}, {}]", F(s * o.mean.estimate, decimals), F(s * o.mean.lower, decimals),
                     F(s * o.mean.upper, decimals));
}

std::vector<TextTable> ProtocolTables(const ProtocolResult& r) {
  std::vector<TextTable> tables;
  const int a10 = r.AlphaIndex(0.10);
  const double alpha10 = r.options.alphas[a10];
  const std::string cov_at = fmt::format("cov. α={:.2f} %", alpha10);

  // Table 3: reconstruction quality.
  {
    TextTable t = NewTable("table3", "Table 3 — reconstruction quality on held-out views",
                           {"plants", "n", "PSNR dB", "SSIM"});
    int n_ssim = 0;
    for (const auto& p : r.plants) n_ssim += std::isfinite(p.quality.ssim) ? 1 : 0;
    t.rows.push_back({"all", std::to_string(r.psnr.n), FormatOverPlants(r.psnr, 2),
                      FormatOverPlants(r.ssim, 3)});
    if (const Grouping* g = FindGrouping(r, "species")) {
      for (const GroupRow& row : g->rows) {
        t.rows.push_back({"species " + row.value, std::to_string(row.psnr.n),
                          FormatOverPlants(row.psnr, 2), FormatOverPlants(row.ssim, 3)});
      }
    }
    t.notes.push_back(std::string("Cells: ") + kCi +
                      ". PSNR: model/train_summary.json held-out PSNR; SSIM: maps/<view>_rgb.tiff "
                      "(K-pass mean colour) against the held-out image, Wang et al. 2004, 11×11 "
                      "Gaussian window.");
    if (n_ssim == 0) t.notes.push_back("SSIM: no plant has held-out maps with their images.");
    t.notes.push_back("Paper baselines (vanilla NeRF, Instant-NGP, …) are not re-run here; the rows "
                      "are ours only.");
    tables.push_back(std::move(t));
  }

  // Tables 3, 5, 9 and 11 are over the reference configuration when there are several.
  const std::string ref_note =
      r.configs.size() > 1
          ? fmt::format("Plants: the reference configuration ({}) only; the benchmark has {} "
                        "configurations (Tables 6, 7, 10 compare them).",
                        r.reference_config, r.configs.size())
          : "";
  // Table 5 and 9 need the methods.
  const bool have_methods = !r.methods.empty();
  const std::string no_methods =
      "No data: fewer than 2 plants have maps/residuals.bin, so there is nothing to calibrate on "
      "and test on.";
  {
    TextTable t = NewTable("table5", fmt::format("Table 5 — interval methods at α = {:.2f} (target {:.0f} %), plant-wise "
                          "{}-fold",
                          alpha10, 100 * (1 - alpha10), r.folds_used),
                           {"method",    "pooled cov. %", "per-plant cov. %", "min–max %", "plants ≥ target−5",
                "width",     "ECE",           "AUSE",             "NLL",       "Wilcoxon |cov−target| vs mc_dropout"});
    for (const MethodSummary& m : r.methods) {
      const MethodAlphaSummary& s = m.at_alpha[a10];
      const std::string width = WidthCell(s);
      t.rows.push_back({m.method, F(100 * s.pooled_coverage, 1),
                        FormatOverPlants(s.coverage, 1, true),
                        F(100 * s.coverage.min, 1) + "–" + F(100 * s.coverage.max, 1),
                        F(100 * s.plants_within_5_points, 0) + " %", width,
                        FormatOverPlants(m.ece, 4), FormatOverPlants(m.ause, 4),
                        FormatOverPlants(m.nll, 3), Wilcoxon(s.vs_uncalibrated)});
    }
    if (!have_methods) t.notes.push_back(no_methods);
    t.notes.push_back(std::string("Per-plant cells: ") + kCi +
                      "; every plant is a test plant once (its fold), calibrated on the plants of "
                      "the other folds. Pooled = covered rays / rays over all test plants. Width = "
                      "mean ball diameter 2·q·sqrt(U+ε) (colour units). ECE over 1−α = 0.01…0.99; "
                      "AUSE of the method's U (100 steps); Gaussian NLL (nats/ray). Wilcoxon: "
                      "two-sided signed-rank test over plants of |coverage − (1−α)| against "
                      "uncalibrated MC-Dropout.");
    tables.push_back(std::move(t));
  }

  // Table 6: PSNR/SSIM vs N.
  {
    TextTable t = NewTable("table6", "Table 6 — quality and coverage vs number of frames N",
                           WithPaired({"N", "plants", "PSNR dB", "SSIM", "train s",
                                       "conformal " + cov_at, "mc_dropout " + cov_at}));
    GroupTable(r, "n_frames", true, t);
    t.notes.push_back(std::string("Cells: ") + kCi + ".");
    tables.push_back(std::move(t));
  }

  // Table 7: component ablation.
  {
    TextTable t = NewTable("table7", fmt::format("Table 7 — component ablation (α = {:.2f})", alpha10),
                           {"variant", "plants", "PSNR dB", "SSIM", "per-plant cov. %", "width", "AUSE",
                "paired test vs full"});
    const int full = r.MethodIndex("conformal");
    auto per_plant = [&](int m, bool width) {
      std::vector<double> v;
      // The method rows' cells are over the reference configuration's plants: pair over the same.
      for (const PlantResult& p : r.plants) {
        if (p.methods.empty() || p.config != r.reference_config) continue;
        v.push_back(width ? p.methods[m].width[a10] : p.methods[m].coverage[a10]);
      }
      return v;
    };
    if (full >= 0) {
      const std::vector<std::pair<std::string, std::string>> variants = {
          {"conformal", "full: conformal on U_total = U_al + U_ep"},
          {"conformal_aleatoric", "− epistemic (conformal on U_al only)"},
          {"conformal_epistemic", "− aleatoric (conformal on U_ep only)"},
          {"mc_dropout", "− calibration (uncalibrated MC-Dropout)"}};
      const std::vector<double> full_width = per_plant(full, true);
      for (const auto& [name, label] : variants) {
        const int m = r.MethodIndex(name);
        if (m < 0) continue;
        const MethodSummary& ms = r.methods[m];
        std::string test = "—";
        if (m != full) {
          const auto w = per_plant(m, true);
          bool finite = true;
          for (size_t i = 0; i < w.size(); ++i) finite = finite && std::isfinite(w[i]) && std::isfinite(full_width[i]);
          if (finite && !w.empty()) {
            const WilcoxonResult wr = WilcoxonSignedRank(w, full_width);
            test = "width: " + Wilcoxon(wr);
          }
        }
        t.rows.push_back({label, std::to_string(ms.at_alpha[a10].coverage.n),
                          FormatOverPlants(r.psnr, 2), FormatOverPlants(r.ssim, 3),
                          FormatOverPlants(ms.at_alpha[a10].coverage, 1, true),
                          FormatOverPlants(ms.at_alpha[a10].width, 4), FormatOverPlants(ms.ause, 4),
                          test});
      }
    } else {
      t.notes.push_back(no_methods);
    }
    // Training components and frame selection: other configurations, paired by base plant.
    for (const auto& [field, label] : std::vector<std::pair<std::string, std::string>>{
             {"variant", "training: "}, {"selection", "frames: "}}) {
      const Grouping* g = FindGrouping(r, field);
      if (!g) {
        t.notes.push_back(label + WhyNoGrouping(r, field));
        continue;
      }
      const std::vector<std::array<double, 2>> holm = HolmOfGrouping(*g);
      for (size_t i = 0; i < g->rows.size(); ++i) {
        const GroupRow& row = g->rows[i];
        t.rows.push_back({label + row.value, std::to_string(row.plants),
                          FormatOverPlants(row.psnr, 2), FormatOverPlants(row.ssim, 3),
                          FormatOverPlants(row.conformal_coverage, 1, true),
                          FormatOverPlants(row.conformal_width, 4), FormatOverPlants(row.ause, 4),
                          row.reference ? "ref"
                                        : "PSNR: " + PairedCell(row, row.psnr_vs_reference, 2, false, holm[i][0]) +
                                              "; cov.: " + PairedCell(row, row.coverage_vs_reference, 1, true, holm[i][1])});
      }
      t.notes.push_back(PairedNote(r, field));
    }
    t.notes.push_back("Interval rows (full … − calibration): the reference configuration's plants; "
                      "PSNR/SSIM are the same (the variants differ only in the interval); paired "
                      "test: two-sided Wilcoxon signed-rank over plants of the per-plant mean width "
                      "against the full method. Training and frame rows: width = conformal mean "
                      "width, AUSE of U_total. The CLIP semantic loss of the paper is not built "
                      "(README), so it has no row.");
    tables.push_back(std::move(t));
  }

  // Table 9: across α.
  {
    TextTable t = NewTable("table9", "Table 9 — coverage and interval width across α",
                           {"method", "α", "target %", "pooled cov. %", "per-plant cov. %", "width",
                "Wilcoxon |cov−target| vs mc_dropout"});
    for (const MethodSummary& m : r.methods) {
      for (const MethodAlphaSummary& s : m.at_alpha) {
        const std::string width = WidthCell(s);
        t.rows.push_back({m.method, F(s.alpha, 2), F(100 * (1 - s.alpha), 0),
                          F(100 * s.pooled_coverage, 1), FormatOverPlants(s.coverage, 1, true),
                          width, Wilcoxon(s.vs_uncalibrated)});
      }
    }
    if (!have_methods) t.notes.push_back(no_methods);
    t.notes.push_back(std::string("Per-plant cells: ") + kCi + ".");
    tables.push_back(std::move(t));
  }

  // Table 10: presets.
  {
    TextTable t = NewTable("table10", "Table 10 — presets: speed and accuracy",
                           WithPaired({"preset", "plants", "PSNR dB", "SSIM", "train s",
                                       "conformal " + cov_at, "mc_dropout " + cov_at}));
    GroupTable(r, "preset", true, t);
    if (t.rows.empty()) {
      // Fall back to the preset recorded by the trainer.
      std::set<std::string> presets;
      for (const auto& p : r.plants) {
        if (!p.quality.preset.empty()) presets.insert(p.quality.preset);
      }
      if (presets.size() == 1) {
        t.notes.push_back(fmt::format("(train_summary.json: every plant was trained with preset "
                                      "\"{}\".) docs/performance.md has the three presets' "
                                      "speed–accuracy curve on single plants.",
                                      *presets.begin()));
      }
    }
    t.notes.push_back(std::string("Cells: ") + kCi + "; train s on a loaded machine.");
    tables.push_back(std::move(t));
  }

  // Table 11: per region.
  {
    TextTable t = NewTable("table11", "Table 11 — uncertainty per plant region (held-out rays)",
                           {"region", "plants", "rays", "mean U_al", "mean U_ep", "U_ep share",
                            "conformal " + cov_at});
    for (const RegionSummary& s : r.regions) {
      t.rows.push_back({s.name, std::to_string(s.u_al.n), std::to_string(s.rays),
                        FormatOverPlants(s.u_al, 5), FormatOverPlants(s.u_ep, 5),
                        FormatOverPlants(s.epistemic_fraction, 3), FormatOverPlants(s.coverage, 1, true)});
    }
    if (r.regions.empty()) {
      t.notes.push_back("No data: no test plant's maps/residuals.bin has region labels (version 2, "
                        "written by `plantnerf uncertainty` for synth plants with gt_mesh.ply).");
    }
    t.notes.push_back(std::string("Cells: ") + kCi + " of per-plant means over the rays of the region. "
                      "Region of a ray: the first ground-truth triangle it hits (core/synth/"
                      "region_rays.h; occluded = seen by < 2 of the synth's region cameras). "
                      "U_ep share = mean U_ep / (mean U_al + mean U_ep). Coverage: the plant's "
                      "fold's conformal q (calibrated on all rays of the other plants) on the "
                      "region's rays — conditional coverage, not guaranteed per region.");
    tables.push_back(std::move(t));
  }

  tables.push_back(StrataTable(r));
  tables.push_back(PlantStrataTable(r));
  tables.push_back(RealTable(r));

  // Per-plant.
  {
    const bool configs = r.configs.size() > 1;
    std::vector<std::string> header = {"plant", "role", "fold", "rays", "PSNR dB", "SSIM", "train s",
                                       "conformal " + cov_at, "mc_dropout " + cov_at, "AUSE U_total"};
    if (configs) header.insert(header.begin() + 1, "configuration");
    TextTable t = NewTable("plants", "Per plant", header);
    const int c = r.MethodIndex("conformal"), mc = r.MethodIndex("mc_dropout");
    for (const PlantResult& p : r.plants) {
      const bool m = !p.methods.empty();
      t.rows.push_back({p.name, p.role.empty() ? "—" : p.role,
                        p.fold >= 0 ? std::to_string(p.fold + 1) : "—", std::to_string(p.rays),
                        F(p.quality.psnr, 2), F(p.quality.ssim, 3), F(p.quality.train_seconds, 0),
                        m && c >= 0 ? F(100 * p.methods[c].coverage[a10], 1) : "—",
                        m && mc >= 0 ? F(100 * p.methods[mc].coverage[a10], 1) : "—",
                        m ? F(p.sparsification_total.ause, 4) : "—"});
      if (configs) t.rows.back().insert(t.rows.back().begin() + 1, p.config);
    }
    tables.push_back(std::move(t));
  }
  for (TextTable& t : tables) {
    if (!ref_note.empty() && (t.id == "table3" || t.id == "table5" || t.id == "table9" || t.id == "table11")) {
      t.notes.push_back(ref_note);
    }
  }
  return tables;
}

std::string TablesMarkdown(const ProtocolResult& r, const std::vector<TextTable>& tables,
                           const std::string& command) {
  int with_res = 0;
  for (const auto& p : r.plants) with_res += p.methods.empty() ? 0 : 1;
  std::string md = fmt::format("# Evaluation of benchmark \"{}\"\n\n", r.benchmark);
  md += fmt::format("```\n{}\n```\n\n", command);
  md += fmt::format("{} plants, {} with residuals, {} folds (seed {}), α = {}, bootstrap B = {}; "
                    "{:.1f} s.\n\n",
                    r.plants.size(), with_res, r.folds_used, r.options.seed,
                    fmt::join(r.options.alphas, ", "), r.options.bootstrap.resamples, r.seconds);
  for (const std::string& n : r.notes) md += "- " + n + "\n";
  if (!r.notes.empty()) md += "\n";
  for (const TextTable& t : tables) {
    md += "## " + t.title + "\n\n";
    if (!t.rows.empty()) {
      md += "|";
      for (const auto& h : t.header) md += " " + h + " |";
      md += "\n|";
      for (size_t i = 0; i < t.header.size(); ++i) md += "---|";
      md += "\n";
      for (const auto& row : t.rows) {
        md += "|";
        for (size_t i = 0; i < t.header.size(); ++i) md += " " + (i < row.size() ? row[i] : "") + " |";
        md += "\n";
      }
      md += "\n";
    }
    for (const auto& n : t.notes) md += n + "\n\n";
  }
  return md;
}

}  // namespace plantnerf::eval
