#include "core/pipeline/report_stage.h"

#include <fmt/format.h>

#include <chrono>
#include <cmath>

#include "core/eval/plant_report.h"
#include "core/util/check.h"
#include "core/util/file.h"

namespace plantnerf::pipeline {
namespace fs = std::filesystem;

bool ReportStageOptions::IsValid(std::string* error) const {
  auto fail = [&](const std::string& why) {
    if (error) *error = why;
    return false;
  };
  if (max_heatmap_views < 0) {
    return fail(fmt::format("max_heatmap_views must be ≥ 0 (got {})", max_heatmap_views));
  }
  if (max_image_width < 16) {
    return fail(fmt::format("max_image_width must be ≥ 16 px (got {})", max_image_width));
  }
  if (alphas.empty()) return fail("no alpha levels for the coverage table");
  for (double a : alphas) {
    if (!(a > 0.0 && a < 1.0)) return fail(fmt::format("alpha {} is not in (0, 1)", a));
  }
  return true;
}

Json ReportStageOptions::ToJson() const {
  auto abs = [](const fs::path& p) { return p.empty() ? std::string() : fs::absolute(p).string(); };
  return {{"html", abs(html)},
          {"calibration", abs(calibration)},
          {"mesh_thumbnail", abs(mesh_thumbnail)},
          {"title", title},
          {"max_heatmap_views", max_heatmap_views},
          {"alphas", alphas},
          {"max_image_width", max_image_width}};
}

Json ReportStageSummary::ToJson() const {
  return {{"html", html.string()},
          {"bytes", bytes},
          {"sections_run", sections_run},
          {"sections_missing", sections_missing},
          {"images_embedded", images_embedded},
          {"plots", plots},
          {"seconds", seconds},
          {"message", message}};
}

ReportStageSummary RunReportStage(const fs::path& project, const ReportStageOptions& options) {
  const auto start = std::chrono::steady_clock::now();
  std::string error;
  if (!options.IsValid(&error)) throw UserError("report options", error);
  RequireDirectory(project, "plant project");
  eval::PlantReportInputs in;
  in.project = project;
  in.calibration = options.calibration;
  if (!in.calibration.empty() && !fs::exists(in.calibration / "calibration.json")) {
    in.calibration.clear();  // e.g. the pipeline's <project>/calibration when none was applied
  }
  in.mesh_thumbnail = options.mesh_thumbnail;
  in.title = options.title.empty()
                 ? "Plant report: " + fs::weakly_canonical(project).filename().string()
                 : options.title;
  in.max_heatmap_views = options.max_heatmap_views;
  in.alphas = options.alphas;
  in.max_image_width = options.max_image_width;
  const eval::PlantReport report = eval::BuildPlantReport(in);

  ReportStageSummary summary;
  summary.html = options.html.empty() ? project / "report.html" : options.html;
  WriteFileAtomic(summary.html, report.html);
  summary.bytes = static_cast<int64_t>(report.html.size());
  summary.sections_run = report.sections_run;
  summary.sections_missing = report.sections_missing;
  summary.images_embedded = report.images;
  summary.plots = report.plots;
  summary.seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
  summary.message = fmt::format("report: {} ({:.0f} kB), {} sections, {} not run, {} images, {} "
                                "plots, {:.1f} s",
                                summary.html.string(), summary.bytes / 1024.0,
                                summary.sections_run.size(), summary.sections_missing.size(),
                                summary.images_embedded, summary.plots, summary.seconds);
  return summary;
}

}  // namespace plantnerf::pipeline
