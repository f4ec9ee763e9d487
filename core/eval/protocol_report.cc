#include "core/eval/protocol_report.h"

#include <fmt/format.h>

#include <cmath>

#include "core/conformal/metrics.h"
#include "core/eval/html_writer.h"
#include "core/eval/svg_plot.h"
#include "core/project/project_files.h"
#include "core/util/json.h"

namespace plantnerf::eval {
namespace {

// The methods drawn in the plots (all seven clutter them).
const std::vector<std::string> kPlotted = {"conformal", "conformal_plant", "mc_dropout",
                                           "conformal_aleatoric", "conformal_epistemic"};

void CoveragePlot(HtmlDocument& doc, const ProtocolResult& r) {
  std::vector<PlotSeries> series;
  for (const std::string& name : kPlotted) {
    const int m = r.MethodIndex(name);
    if (m < 0) continue;
    PlotSeries s;
    s.label = name;
    s.markers = true;
    for (const MethodAlphaSummary& a : r.methods[m].at_alpha) {
      s.x.push_back(1.0 - a.alpha);
      s.y.push_back(a.coverage.mean.estimate);
      s.lower.push_back(a.coverage.mean.lower);
      s.upper.push_back(a.coverage.mean.upper);
    }
    series.push_back(std::move(s));
  }
  PlotOptions o;
  o.title = "per-plant coverage vs nominal (95 % bootstrap CI)";
  o.x_label = "nominal coverage 1 − α";
  o.y_label = "mean per-plant coverage";
  o.diagonal = true;
  double lo = 1.0;
  for (double a : r.options.alphas) lo = std::min(lo, 1.0 - a);
  o.fixed_x = true;
  o.x_min = std::max(0.0, lo - 0.05);
  o.x_max = 1.0;
  doc.Svg(LinePlotSvg(series, o));
}

void ReliabilityPlot(HtmlDocument& doc, const ProtocolResult& r) {
  const std::vector<double> levels = conformal::ConfidenceLevels();
  std::vector<PlotSeries> series;
  for (const std::string& name : kPlotted) {
    const int m = r.MethodIndex(name);
    if (m < 0 || r.methods[m].mean_reliability.size() != levels.size()) continue;
    PlotSeries s;
    s.label = fmt::format("{} (ECE {:.3f})", name, r.methods[m].ece.mean.estimate);
    s.x = levels;
    s.y = r.methods[m].mean_reliability;
    series.push_back(std::move(s));
  }
  doc.Svg(ReliabilityDiagramSvg(series, "reliability diagram (mean over test plants)"));
}

// One held-out view (the first in maps/uncertainty.json) of up to `max_plants` plants:
// rgb | U_al | U_ep | U_total heatmaps as written by the uncertainty stage.
void Heatmaps(HtmlDocument& doc, const ProtocolResult& r, int max_plants) {
  int shown = 0;
  for (const PlantResult& p : r.plants) {
    if (shown >= max_plants) break;
    const project::ProjectLayout layout(r.benchmark_dir / p.name);
    const std::filesystem::path maps = layout.MapsDir();
    std::error_code ec;
    if (!std::filesystem::is_regular_file(layout.MapsIndexFile(), ec)) continue;
    try {
      for (const project::MapsIndexView& v : project::ReadMapsIndex(layout).HeldoutViews()) {
        const std::string& stem = v.stem;
        std::vector<Figure> figs;
        for (const char* suffix : {"_rgb.png", "_u_al.png", "_u_ep.png", "_u_total.png"}) {
          Figure f;
          f.caption = p.name + " " + std::string(suffix).substr(1, std::string(suffix).size() - 5);
          if (auto png = LoadImageAsPng(maps / (stem + suffix), 240)) f.png = *png;
          figs.push_back(std::move(f));
        }
        doc.Figures(figs);
        ++shown;
        break;
      }
    } catch (const std::exception& e) {
      doc.Note(p.name + ": " + e.what());
    }
  }
  if (shown == 0) {
    doc.Note("not run: no plant has a maps index (" + project::ProjectLayout().MapsIndexFile().string() +
             ") with a held-out view");
  }
}

}  // namespace

std::string SparsificationPlotSvg(const conformal::SparsificationCurve& c, const std::string& title,
                                  const std::string& uncertainty) {
  PlotSeries by_u, oracle;
  by_u.label = fmt::format("by {} (AUSE {:.4f})", uncertainty, c.ause);
  by_u.x = oracle.x = c.fraction_removed;
  by_u.y = c.by_uncertainty;
  oracle.label = "oracle (by error)";
  oracle.y = c.oracle;
  oracle.dashed = true;
  PlotOptions o;
  o.width = 360;
  o.height = 300;
  o.title = title;
  o.x_label = "fraction of rays removed";
  o.y_label = "RMSE of kept rays";
  return LinePlotSvg({by_u, oracle}, o);
}

void AddTable(HtmlDocument& doc, const TextTable& t) {
  doc.Heading(3, t.title);
  if (!t.rows.empty()) doc.Table(t.header, t.rows);
  for (const std::string& n : t.notes) doc.Note(n);
}

std::string BenchmarkReportHtml(const ProtocolResult& r, const std::vector<TextTable>& tables,
                                const std::string& command) {
  HtmlDocument doc("Benchmark evaluation: " + r.benchmark);
  int with_res = 0;
  for (const auto& p : r.plants) with_res += p.methods.empty() ? 0 : 1;
  doc.KeyValues({{"benchmark folder", r.benchmark_dir.string()},
                 {"command", command},
                 {"plants", std::to_string(r.plants.size())},
                 {"plants with residuals (tested)", std::to_string(with_res)},
                 {"folds", std::to_string(r.folds_used)},
                 {"α levels", fmt::format("{}", fmt::join(r.options.alphas, ", "))},
                 {"bootstrap resamples", std::to_string(r.options.bootstrap.resamples)},
                 {"protocol time", fmt::format("{:.1f} s", r.seconds)}});
  for (const std::string& n : r.notes) doc.Note(n);

  doc.Heading(2, "Calibration");
  if (r.methods.empty()) {
    doc.Note("not run: fewer than 2 plants have maps/residuals.bin");
  } else {
    CoveragePlot(doc, r);
    ReliabilityPlot(doc, r);
  }
  doc.Heading(2, "AUSE sparsification curves");
  if (r.mean_sparsification_total.fraction_removed.empty()) {
    doc.Note("not run: no plant has residuals");
  } else {
    doc.Svg(SparsificationPlotSvg(r.mean_sparsification_total, "U_total (mean over plants)", "U_total"));
    doc.Svg(SparsificationPlotSvg(r.mean_sparsification_aleatoric, "U_al (mean over plants)", "U_al"));
    doc.Svg(SparsificationPlotSvg(r.mean_sparsification_epistemic, "U_ep (mean over plants)", "U_ep"));
  }

  doc.Heading(2, "Reconstruction quality");
  {
    std::vector<Bar> bars;
    for (const PlantResult& p : r.plants) {
      Bar b;
      b.label = p.name;
      b.value = p.quality.psnr;
      bars.push_back(b);
    }
    PlotOptions o;
    o.width = std::max(360, 60 * static_cast<int>(bars.size()) + 80);
    o.title = "held-out PSNR per plant";
    o.y_label = "PSNR dB";
    doc.Svg(BarChartSvg(bars, o));
  }
  for (const Grouping& g : r.groupings) {
    if (g.field != "n_frames" && g.field != "preset" && g.field != "selection") continue;
    std::vector<Bar> bars;
    for (const GroupRow& row : g.rows) {
      Bar b;
      b.label = row.value;
      b.value = row.psnr.mean.estimate;
      b.lower = row.psnr.mean.lower;
      b.upper = row.psnr.mean.upper;
      b.has_interval = row.psnr.n > 1;
      bars.push_back(b);
    }
    PlotOptions o;
    o.width = 360;
    o.title = "PSNR vs " + g.field + " (95 % CI)";
    o.x_label = g.field;
    o.y_label = "PSNR dB";
    doc.Svg(BarChartSvg(bars, o));
    if (g.field == "preset") {
      PlotSeries s;
      s.label = "presets";
      s.markers = true;
      s.line = false;
      for (const GroupRow& row : g.rows) {
        s.x.push_back(row.train_seconds.mean.estimate);
        s.y.push_back(row.psnr.mean.estimate);
      }
      PlotOptions so;
      so.title = "speed–accuracy of the presets";
      so.x_label = "train seconds";
      so.y_label = "PSNR dB";
      doc.Svg(LinePlotSvg({s}, so));
    }
  }

  doc.Heading(2, "Heatmaps of a few held-out views");
  Heatmaps(doc, r, 3);

  doc.Heading(2, "Tables");
  for (const TextTable& t : tables) AddTable(doc, t);
  return doc.Finish();
}

}  // namespace plantnerf::eval
