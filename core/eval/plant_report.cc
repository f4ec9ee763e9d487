#include "core/eval/plant_report.h"

#include <fmt/format.h>

#include <cmath>
#include <fstream>
#include <limits>
#include <sstream>

#include "core/conformal/calibration_store.h"
#include "core/conformal/evaluate.h"
#include "core/conformal/metrics.h"
#include "core/conformal/residual_file.h"
#include "core/eval/html_writer.h"
#include "core/eval/protocol_report.h"
#include "core/eval/svg_plot.h"
#include "core/project/layout.h"
#include "core/util/json.h"

namespace plantnerf::eval {
namespace fs = std::filesystem;
namespace {

constexpr double kNaN = std::numeric_limits<double>::quiet_NaN();

bool IsFile(const fs::path& p) {
  std::error_code ec;
  return fs::is_regular_file(p, ec);
}

std::string Text(const Json& v) {
  if (v.is_string()) return v.get<std::string>();
  if (v.is_number_integer()) return std::to_string(v.get<int64_t>());
  if (v.is_number()) return fmt::format("{:.6g}", v.get<double>());
  if (v.is_boolean()) return v.get<bool>() ? "true" : "false";
  if (v.is_null()) return "—";
  std::string s = v.dump();
  return s.size() > 120 ? s.substr(0, 117) + "…" : s;
}

std::string F(double v, int decimals) {
  if (std::isnan(v)) return "n/a";
  if (std::isinf(v)) return v > 0 ? "∞" : "−∞";
  return fmt::format("{:.{}f}", v, decimals);
}

// Reads a JSON file or returns null with `why` set.
Json TryJson(const fs::path& path, std::string* why) {
  if (!IsFile(path)) {
    *why = path.filename().string() + " is missing";
    return nullptr;
  }
  try {
    return ReadJsonFile(path);
  } catch (const std::exception& e) {
    *why = e.what();
    return nullptr;
  }
}

class Builder {
 public:
  explicit Builder(const PlantReportInputs& in)
      : in_(in), doc_(in.title.empty() ? "Plant report" : in.title) {}

  PlantReport Build() {
    Section("Stages", [&] { return Stages(); });
    Section("Training", [&] { return Training(); });
    Section("Uncertainty maps", [&] { return Maps(); });
    Section("Calibration and coverage", [&] { return Calibration(); });
    Section("AUSE sparsification", [&] { return Sparsification(); });
    Section("Mesh and traits", [&] { return Mesh(); });
    Section("Re-capture guidance", [&] { return Guidance(); });
    PlantReport r;
    r.html = doc_.Finish();
    r.sections_run = run_;
    r.sections_missing = missing_;
    r.images = doc_.images();
    r.plots = doc_.plots();
    return r;
  }

 private:
  // Runs one section; its function returns "" when it had content, else why not.
  template <typename Fn>
  void Section(const std::string& name, Fn fn) {
    doc_.Heading(2, name);
    std::string why;
    try {
      why = fn();
    } catch (const std::exception& e) {
      why = std::string("error: ") + e.what();
    }
    if (why.empty()) {
      run_.push_back(name);
    } else {
      doc_.Note("not run: " + why);
      missing_.push_back(name + ": " + why);
    }
  }

  fs::path P(const std::string& rel) const { return in_.project / rel; }

  std::string Stages() {
    std::string why;
    const Json project = TryJson(P("project.json"), &why);
    std::vector<std::vector<std::string>> rows;
    if (project.is_object() && project.contains("stages") && project["stages"].is_object()) {
      for (const auto& [name, s] : project["stages"].items()) {
        std::string message;
        if (s.contains("summary") && s["summary"].is_object() && s["summary"].contains("message")) {
          message = Text(s["summary"]["message"]);
        } else if (s.contains("message")) {
          message = Text(s["message"]);
        }
        if (message.size() > 200) message = message.substr(0, 197) + "…";
        rows.push_back({name, s.contains("status") ? Text(s["status"]) : "?",
                        s.contains("wall_s") && s["wall_s"].is_number()
                            ? F(s["wall_s"].get<double>(), 1)
                            : "—",
                        s.contains("finished") ? Text(s["finished"]) : "—", message});
      }
      doc_.Paragraph("From project.json.");
      doc_.Table({"stage", "status", "wall s", "finished", "summary"}, rows);
      return "";
    }
    // No project.json: what the stage outputs say.
    const std::vector<std::pair<std::string, std::string>> outputs = {
        {"select", "frames/selection.json"},  {"pose", "poses/transforms.json"},
        {"train", "model/train_summary.json"},
        {"uncertainty", project::ProjectLayout().MapsIndexFile().string()},
        {"calibration", "calibration/calibration.json"}, {"mesh", "mesh/traits.json"},
        {"guide", "guidance.json"}};
    for (const auto& [stage, file] : outputs) {
      rows.push_back({stage, IsFile(P(file)) ? "done" : "not run", file});
    }
    doc_.Paragraph("No project.json (" + why + "); stages judged by their output files.");
    doc_.Table({"stage", "status", "output"}, rows);
    return "";
  }

  std::string Training() {
    std::string why;
    const Json summary = TryJson(P("model/train_summary.json"), &why);
    if (summary.is_null()) return why;
    std::vector<std::pair<std::string, std::string>> kv;
    for (const char* key : {"preset", "termination", "iterations", "seconds", "heldout_psnr",
                            "best_heldout_psnr", "final_train_psnr", "iterations_per_second",
                            "occupied_fraction", "rollbacks", "message"}) {
      if (summary.contains(key)) kv.push_back({key, Text(summary[key])});
    }
    doc_.KeyValues(kv);
    CsvColumns log;
    std::string csv_error;
    if (!ReadCsvColumns(P("model/train_log.csv"), &log, &csv_error)) {
      doc_.Note("training curves: " + csv_error);
      return "";
    }
    const int step = log.Index("step");
    if (step < 0) {
      doc_.Note("training curves: model/train_log.csv has no \"step\" column");
      return "";
    }
    PlotOptions o;
    o.x_label = "iteration";
    if (const int loss = log.Index("loss"); loss >= 0) {
      o.title = "training loss";
      o.y_label = "loss";
      PlotSeries s;
      s.label = "loss";
      s.x = log.values[step];
      s.y = log.values[loss];
      doc_.Svg(LinePlotSvg({s}, o));
    }
    std::vector<PlotSeries> psnr;
    for (const char* col : {"train_psnr", "heldout_psnr"}) {
      const int c = log.Index(col);
      if (c < 0) continue;
      PlotSeries s;
      s.label = col;
      s.x = log.values[step];
      s.y = log.values[c];
      s.markers = std::string(col) == "heldout_psnr";
      psnr.push_back(std::move(s));
    }
    if (!psnr.empty()) {
      o.title = "PSNR";
      o.y_label = "PSNR dB";
      doc_.Svg(LinePlotSvg(psnr, o));
    }
    return "";
  }

  std::string Maps() {
    std::string why;
    const fs::path index = project::ProjectLayout(in_.project).MapsIndexFile();
    const Json u = TryJson(index, &why);
    if (u.is_null()) return why;
    if (!u.contains("views") || !u["views"].is_array()) return index.string() + " has no views";
    std::vector<std::vector<std::string>> rows;
    int shown = 0;
    for (const Json& v : u["views"]) {
      rows.push_back({Text(v.value("name", Json(""))), v.value("heldout", false) ? "held-out" : "train",
                      F(v.value("psnr", kNaN), 2), fmt::format("{:.3g}", v.value("mean_u_al", kNaN)),
                      fmt::format("{:.3g}", v.value("mean_u_ep", kNaN)),
                      fmt::format("{:.3g}", v.value("mean_u_total", kNaN))});
    }
    doc_.Table({"view", "split", "PSNR dB", "mean U_al", "mean U_ep", "mean U_total"}, rows);
    for (const Json& v : u["views"]) {
      if (shown >= in_.max_heatmap_views) break;
      if (!v.value("heldout", false)) continue;
      const std::string stem = v.value("stem", "");
      std::vector<Figure> figs;
      for (const char* suffix : {"_rgb.png", "_u_al.png", "_u_ep.png", "_u_total.png"}) {
        Figure f;
        std::string err;
        const auto png = LoadImageAsPng(P("maps") / (stem + suffix), in_.max_image_width / 2, &err);
        f.caption = std::string(suffix).substr(1, std::string(suffix).size() - 5);
        if (png) {
          f.png = *png;
        } else {
          f.caption += " (missing)";
        }
        figs.push_back(std::move(f));
      }
      doc_.Heading(3, "view " + Text(v.value("name", Json(stem))));
      doc_.Figures(figs);
      ++shown;
    }
    if (shown == 0) doc_.Note("no held-out view to show as heatmaps");
    return "";
  }

  std::string Calibration() {
    fs::path store_dir = in_.calibration;
    if (store_dir.empty() && IsFile(P("calibration/calibration.json"))) store_dir = P("calibration");
    if (store_dir.empty()) return "no calibration store was used (run with --calibration DIR)";
    if (!IsFile(conformal::ResidualFilePath(in_.project))) {
      return "maps/residuals.bin is missing (held-out residuals are needed for coverage)";
    }
    const conformal::CalibrationStore store = conformal::LoadCalibrationStore(store_dir);
    const conformal::PlantResiduals plant = conformal::ReadPlantResiduals(in_.project);
    conformal::CoverageOptions options;
    options.alphas = in_.alphas;
    const auto evs = conformal::EvaluateWithStore(store, {plant}, options);
    doc_.Paragraph(fmt::format("Calibration store {} ({} plants, n = {} scores); this plant's {} "
                               "held-out rays.",
                               store_dir.string(), store.metadata.plants.size(), store.metadata.n,
                               plant.size()));
    std::vector<std::vector<std::string>> rows;
    for (const auto& ev : evs) {
      for (const auto& a : ev.at_alpha) {
        rows.push_back({ev.method.name, F(a.alpha, 2), F(100 * (1 - a.alpha), 0),
                        F(a.scale, 4), F(100 * a.coverage.pooled, 2), F(a.mean_width, 4)});
      }
    }
    doc_.Table({"method", "α", "target %", "q", "coverage %", "mean width"}, rows);
    std::vector<PlotSeries> curves;
    for (const auto& ev : evs) {
      PlotSeries s;
      s.label = fmt::format("{} (ECE {:.3f})", ev.method.name, ev.reliability.ece);
      s.x = ev.reliability.nominal;
      s.y = ev.reliability.empirical;
      curves.push_back(std::move(s));
    }
    doc_.Svg(ReliabilityDiagramSvg(curves, "reliability diagram (held-out rays)"));
    return "";
  }

  std::string Sparsification() {
    if (!IsFile(conformal::ResidualFilePath(in_.project))) return "maps/residuals.bin is missing";
    const conformal::PlantResiduals plant = conformal::ReadPlantResiduals(in_.project);
    if (plant.size() == 0) return "maps/residuals.bin has no rays";
    using conformal::UncertaintySource;
    for (auto [source, name] : {std::pair{UncertaintySource::kTotal, "U_total"},
                                std::pair{UncertaintySource::kAleatoric, "U_al"},
                                std::pair{UncertaintySource::kEpistemic, "U_ep"}}) {
      const auto c = conformal::ComputeSparsification(plant.error, plant.Uncertainty(source));
      doc_.Svg(SparsificationPlotSvg(c, name, name));
    }
    return "";
  }

  std::string Mesh() {
    std::string why;
    const Json traits = TryJson(P("mesh/traits.json"), &why);
    fs::path thumb = in_.mesh_thumbnail;
    if (thumb.empty() && IsFile(P("mesh/thumbnail.png"))) thumb = P("mesh/thumbnail.png");
    if (!thumb.empty()) {
      std::string err;
      if (auto png = LoadImageAsPng(thumb, in_.max_image_width, &err)) {
        doc_.Figures({{*png, "mesh thumbnail"}});
      } else {
        doc_.Note("mesh thumbnail: " + err);
      }
    } else if (!traits.is_null()) {
      doc_.Note("no mesh thumbnail: core renders no GL; pass one (ReportStageOptions::mesh_thumbnail "
                "or mesh/thumbnail.png), or open mesh/plant.glb in the viewer");
    }
    if (traits.is_null()) return why;
    const std::string units = traits.value("units", "");
    std::vector<std::vector<std::string>> rows;
    for (const char* key : {"height", "surface_area", "hull_volume"}) {
      const std::string u = std::string(key) == "height"         ? units
                            : std::string(key) == "surface_area" ? traits.value("area_units", "")
                                                                 : traits.value("volume_units", "");
      auto get = [&](const char* part) -> std::string {
        if (traits.contains(part) && traits[part].is_object() && traits[part].contains(key)) {
          return Text(traits[part][key]);
        }
        return "—";
      };
      rows.push_back({key, get("filtered"), get("unfiltered"), u});
    }
    doc_.Table({"trait", "uncertainty-filtered mesh", "unfiltered mesh", "units"}, rows);
    if (traits.contains("summary") && traits["summary"].is_object() &&
        traits["summary"].contains("message")) {
      doc_.Pre(Text(traits["summary"]["message"]));
    }
    if (traits.contains("q_hat")) {
      doc_.Paragraph("q̂ used for the filter: " + Text(traits["q_hat"]) + " (" +
                     Text(traits.value("q_hat_source", Json("?"))) + ")");
    }
    return "";
  }

  std::string Guidance() {
    std::string why;
    const Json g = TryJson(P("guidance.json"), &why);
    std::string err;
    const auto png = LoadImageAsPng(P("guidance.png"), in_.max_image_width, &err);
    if (g.is_null() && !png) return why;
    if (png) doc_.Figures({{*png, "guidance map (azimuth × elevation)"}});
    if (!g.is_null()) {
      if (g.contains("message")) doc_.Pre(Text(g["message"]));
      std::vector<std::vector<std::string>> rows;
      if (g.contains("recommendations") && g["recommendations"].is_array()) {
        for (const Json& r : g["recommendations"]) {
          rows.push_back({Text(r.value("rank", Json(0))), F(r.value("azimuth_deg", kNaN), 0),
                          F(r.value("elevation_deg", kNaN), 0), Text(r.value("advice", Json("")))});
        }
      }
      if (!rows.empty()) doc_.Table({"rank", "azimuth °", "elevation °", "advice"}, rows);
    }
    return "";
  }

  const PlantReportInputs& in_;
  HtmlDocument doc_;
  std::vector<std::string> run_, missing_;
};

double ParseCell(const std::string& cell) {
  if (cell.empty()) return kNaN;
  try {
    size_t used = 0;
    const double v = std::stod(cell, &used);
    return v;
  } catch (const std::exception&) {
    if (cell == "inf") return std::numeric_limits<double>::infinity();
    return kNaN;
  }
}

}  // namespace

int CsvColumns::Index(const std::string& name) const {
  for (size_t i = 0; i < names.size(); ++i) {
    if (names[i] == name) return static_cast<int>(i);
  }
  return -1;
}

bool ReadCsvColumns(const fs::path& path, CsvColumns* out, std::string* error) {
  std::ifstream in(path);
  if (!in) {
    if (error) *error = path.string() + " is missing";
    return false;
  }
  std::string line;
  if (!std::getline(in, line) || line.empty()) {
    if (error) *error = path.string() + ": no header line";
    return false;
  }
  auto split = [](const std::string& l) {
    std::vector<std::string> cells;
    std::stringstream s(l);
    std::string c;
    while (std::getline(s, c, ',')) {
      while (!c.empty() && (c.back() == '\r' || c.back() == ' ')) c.pop_back();
      cells.push_back(c);
    }
    return cells;
  };
  out->names = split(line);
  out->values.assign(out->names.size(), {});
  int row = 1;
  while (std::getline(in, line)) {
    ++row;
    if (line.empty()) continue;
    const auto cells = split(line);
    if (cells.size() != out->names.size()) {
      // A row being written when the file was read (a live log): stop there.
      break;
    }
    for (size_t c = 0; c < cells.size(); ++c) out->values[c].push_back(ParseCell(cells[c]));
  }
  return true;
}

PlantReport BuildPlantReport(const PlantReportInputs& inputs) { return Builder(inputs).Build(); }

}  // namespace plantnerf::eval
