// Small inline-SVG plots for the self-contained reports (report.html): a line plot with axes,
// ticks, legend and optional interval bands, the reliability diagram (nominal vs empirical
// coverage with the diagonal), and a bar chart with error bars. The output is an <svg> element
// without an xmlns attribute (inline SVG in HTML5 needs none), so it contains no URL at all.
#pragma once

#include <string>
#include <vector>

namespace plantnerf::eval {

// One curve of a line plot. Points with a non-finite x or y are skipped (the line breaks there).
struct PlotSeries {
  std::string label;          // legend entry; empty = not in the legend
  std::vector<double> x;      // abscissae
  std::vector<double> y;      // ordinates, one per x
  std::vector<double> lower;  // optional interval (both or neither, one per x): drawn as a band
  std::vector<double> upper;  //   for lines, as error bars when `markers` is set
  bool markers = false;       // draw a dot at each point
  bool dashed = false;        // dashed line
  bool line = true;           // draw the connecting line
  std::string color;          // CSS colour; empty = the next colour of the palette
};

// Axes and size of a plot.
struct PlotOptions {
  int width = 520;       // SVG width, px, ≥ 120
  int height = 340;      // SVG height, px, ≥ 100
  std::string title;     // drawn above the plot
  std::string x_label;   // below the x axis
  std::string y_label;   // left of the y axis (rotated)
  bool fixed_x = false;  // use [x_min, x_max] instead of the data range
  double x_min = 0.0, x_max = 1.0;
  bool fixed_y = false;  // use [y_min, y_max] instead of the data range
  double y_min = 0.0, y_max = 1.0;
  bool diagonal = false;  // draw the y = x reference line (reliability diagrams)

  // True when sizes are large enough and fixed ranges are finite and non-empty; otherwise writes
  // why to `error` (if not null).
  bool IsValid(std::string* error) const;
};

// "Nice" tick positions (steps of 1, 2 or 5 × 10^k) covering [lo, hi], about `target` of them.
std::vector<double> NiceTicks(double lo, double hi, int target = 5);

// A line plot as an <svg> element. Series without finite points draw nothing; no series at all
// draws the axes and "no data". Throws InvariantError for invalid options or mismatched sizes.
std::string LinePlotSvg(const std::vector<PlotSeries>& series, const PlotOptions& options);

// Reliability diagram: nominal confidence (x) vs empirical coverage (y), both on [0, 1], with
// the diagonal of perfect calibration.
std::string ReliabilityDiagramSvg(const std::vector<PlotSeries>& curves, const std::string& title);

// One bar of a bar chart.
struct Bar {
  std::string label;   // category name under the bar
  double value = 0.0;  // bar height (non-finite: the bar is drawn as "n/a")
  double lower = 0.0;  // error bar, when has_interval
  double upper = 0.0;
  bool has_interval = false;
};

// A vertical bar chart (y axis from min(0, data) to the data maximum) with error bars.
std::string BarChartSvg(const std::vector<Bar>& bars, const PlotOptions& options);

}  // namespace plantnerf::eval
