// The report stage of one plant project: writes `<project>/report.html`,
// one self-contained HTML file (inline SVG plots, images as base64 PNG data URIs, no external
// reference) with the summary of every stage, the training curves, heatmaps of a few held-out
// views, the reliability diagram and coverage table when a calibration is used, the AUSE curve,
// the mesh thumbnail, the guidance map and the traits. Stages that did not run are shown as
// "not run"; the report never fails because a stage is missing.
//
// It reads `<project>/project.json` when present (per-stage summaries written by the pipeline),
// otherwise the stage outputs directly: model/train_summary.json, model/train_log.csv, maps/*
// (uncertainty.json, *_rgb.png, *_u_al.png, *_u_ep.png, *_u_total.png, residuals.bin),
// mesh/traits.json, guidance.json, guidance.png.
#pragma once

#include <filesystem>
#include <string>
#include <vector>

#include "core/util/json.h"

namespace plantnerf::pipeline {

// Options of the report stage.
struct ReportStageOptions {
  // Output file; empty (default) = `<project>/report.html`.
  std::filesystem::path html;
  // A calibration store folder (core/conformal/calibration_store.h) applied to this plant's
  // held-out residuals for the reliability diagram and the coverage table; empty (default) = the
  // store named in project.json if any, else `<project>/calibration` if it exists, else none.
  std::filesystem::path calibration;
  // A mesh thumbnail PNG rendered by the caller (core has no GL); empty (default) =
  // `<project>/mesh/thumbnail.png` if it exists, else the report says why there is none.
  std::filesystem::path mesh_thumbnail;
  // Report title; empty (default) = the project folder's name.
  std::string title;
  // How many held-out views get a heatmap row (rgb | U_al | U_ep | U_total); default 3, ≥ 0.
  int max_heatmap_views = 3;
  // Miscoverage levels of the coverage table; each in (0, 1); default the paper's four.
  std::vector<double> alphas = {0.05, 0.10, 0.15, 0.20};
  // Images wider than this are downscaled before embedding (keeps the file small); default
  // 480 px, ≥ 16.
  int max_image_width = 480;

  // True when the options are usable; otherwise writes why to `error` (if not null).
  bool IsValid(std::string* error = nullptr) const;
  // The options as JSON (for project.json and the resume check).
  Json ToJson() const;
};

// What the report stage did.
struct ReportStageSummary {
  std::filesystem::path html;              // the file written
  int64_t bytes = 0;                       // its size
  std::vector<std::string> sections_run;   // sections with content
  std::vector<std::string> sections_missing;  // sections shown as "not run" (with why)
  int images_embedded = 0;                 // <img> data URIs in the file
  int plots = 0;                           // inline SVG plots
  double seconds = 0.0;                    // wall time
  std::string message;                     // one line for the CLI

  // JSON object with every field.
  Json ToJson() const;
};

// Writes the report of `project` (a plant project folder) atomically. Throws UserError when the
// options are invalid or `project` is not a folder; a missing or unreadable stage output is
// reported inside the HTML ("not run" / the error), never thrown.
ReportStageSummary RunReportStage(const std::filesystem::path& project,
                                  const ReportStageOptions& options);

}  // namespace plantnerf::pipeline
