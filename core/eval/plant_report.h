// The report of one plant project (the content of `<project>/report.html`; the pipeline's
// report stage, core/pipeline/report_stage.h, writes it). Every section reads its stage's
// outputs; a missing or unreadable output makes that section say "not run" (or the error) and
// never stops the report. Output is one self-contained HTML document (core/eval/html_writer.h).
#pragma once

#include <filesystem>
#include <string>
#include <vector>

namespace plantnerf::eval {

// What to put into a plant report.
struct PlantReportInputs {
  std::filesystem::path project;         // the plant project folder
  std::filesystem::path calibration;     // calibration store folder; empty: none
  std::filesystem::path mesh_thumbnail;  // thumbnail PNG; empty: none
  std::string title;                     // page title
  int max_heatmap_views = 3;             // held-out views with a heatmap row
  std::vector<double> alphas = {0.05, 0.10, 0.15, 0.20};  // coverage table levels
  int max_image_width = 480;             // embedded images are downscaled to this width
};

// The document and what went into it.
struct PlantReport {
  std::string html;                           // the document
  std::vector<std::string> sections_run;      // sections with content
  std::vector<std::string> sections_missing;  // "<section>: <why>"
  int images = 0;                             // embedded images
  int plots = 0;                              // SVG plots
};

// Builds the report. Never throws for missing or malformed stage outputs (they are reported in
// the document); throws only for programming errors.
PlantReport BuildPlantReport(const PlantReportInputs& inputs);

// A CSV file with a header line as columns of numbers ("nan", "inf" and empty cells are NaN /
// ±∞ / NaN). Returns false and writes why to `error` when the file is missing or malformed.
struct CsvColumns {
  std::vector<std::string> names;           // header
  std::vector<std::vector<double>> values;  // values[c][row]
  // Column index of `name`, or -1.
  int Index(const std::string& name) const;
};
bool ReadCsvColumns(const std::filesystem::path& path, CsvColumns* out, std::string* error);

}  // namespace plantnerf::eval
