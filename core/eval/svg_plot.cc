#include "core/eval/svg_plot.h"

#include <fmt/format.h>

#include <algorithm>
#include <cmath>
#include <limits>

#include "core/eval/html_writer.h"
#include "core/util/check.h"

namespace plantnerf::eval {
namespace {

// Tableau-like palette, readable on white.
const char* const kPalette[] = {"#1f77b4", "#d62728", "#2ca02c", "#ff7f0e",
                                "#9467bd", "#8c564b", "#e377c2", "#17becf"};

struct Frame {
  double left = 64, right = 16, top = 30, bottom = 48;  // margins, px
  double width = 0, height = 0;                          // SVG size
  double x0 = 0, x1 = 1, y0 = 0, y1 = 1;                 // data range
  double Px(double x) const { return left + (x - x0) / (x1 - x0) * (width - left - right); }
  double Py(double y) const { return height - bottom - (y - y0) / (y1 - y0) * (height - top - bottom); }
};

std::string Num(double v) { return fmt::format("{:.1f}", v); }

std::string TickLabel(double v, double step) {
  if (v == 0.0) return "0";
  const double a = std::abs(v);
  if (a >= 1e5 || a < 1e-3) return fmt::format("{:.2g}", v);
  const int decimals = std::max(0, static_cast<int>(std::ceil(-std::log10(step) - 1e-9)));
  return fmt::format("{:.{}f}", v, std::min(decimals, 6));
}

void Range(double& lo, double& hi) {
  if (!std::isfinite(lo) || !std::isfinite(hi)) {
    lo = 0.0;
    hi = 1.0;
  }
  if (hi <= lo) {
    const double pad = lo == 0.0 ? 1.0 : std::abs(lo) * 0.1;
    lo -= pad;
    hi += pad;
  }
}

// Axes, grid, ticks, labels and the title. Leaves the plot area to the caller.
std::string Axes(const Frame& f, const PlotOptions& o, bool x_ticks) {
  std::string s = fmt::format(
      "<svg class=\"plot\" width=\"{}\" height=\"{}\" viewBox=\"0 0 {} {}\" role=\"img\">"
      "<rect x=\"0\" y=\"0\" width=\"{}\" height=\"{}\" fill=\"#ffffff\"/>",
      o.width, o.height, o.width, o.height, o.width, o.height);
  if (!o.title.empty()) {
    s += fmt::format("<text x=\"{}\" y=\"18\" text-anchor=\"middle\" font-size=\"13\" "
                     "font-weight=\"bold\">{}</text>",
                     Num(o.width / 2.0), HtmlEscape(o.title));
  }
  const double step_y = [&] {
    const auto t = NiceTicks(f.y0, f.y1);
    return t.size() > 1 ? t[1] - t[0] : 1.0;
  }();
  for (double t : NiceTicks(f.y0, f.y1)) {
    if (t < f.y0 - 1e-12 * std::abs(f.y1 - f.y0) || t > f.y1 + 1e-12 * std::abs(f.y1 - f.y0)) continue;
    const double y = f.Py(t);
    s += fmt::format("<line x1=\"{}\" y1=\"{}\" x2=\"{}\" y2=\"{}\" stroke=\"#e5e5e5\"/>",
                     Num(f.left), Num(y), Num(f.width - f.right), Num(y));
    s += fmt::format("<text x=\"{}\" y=\"{}\" text-anchor=\"end\" font-size=\"10\">{}</text>",
                     Num(f.left - 4), Num(y + 3), TickLabel(t, step_y));
  }
  if (x_ticks) {
    const auto tx = NiceTicks(f.x0, f.x1);
    const double step_x = tx.size() > 1 ? tx[1] - tx[0] : 1.0;
    for (double t : tx) {
      if (t < f.x0 - 1e-12 * std::abs(f.x1 - f.x0) || t > f.x1 + 1e-12 * std::abs(f.x1 - f.x0)) continue;
      const double x = f.Px(t);
      s += fmt::format("<line x1=\"{}\" y1=\"{}\" x2=\"{}\" y2=\"{}\" stroke=\"#e5e5e5\"/>",
                       Num(x), Num(f.top), Num(x), Num(f.height - f.bottom));
      s += fmt::format("<text x=\"{}\" y=\"{}\" text-anchor=\"middle\" font-size=\"10\">{}</text>",
                       Num(x), Num(f.height - f.bottom + 14), TickLabel(t, step_x));
    }
  }
  s += fmt::format("<rect x=\"{}\" y=\"{}\" width=\"{}\" height=\"{}\" fill=\"none\" "
                   "stroke=\"#333333\"/>",
                   Num(f.left), Num(f.top), Num(f.width - f.left - f.right),
                   Num(f.height - f.top - f.bottom));
  if (!o.x_label.empty()) {
    s += fmt::format("<text x=\"{}\" y=\"{}\" text-anchor=\"middle\" font-size=\"11\">{}</text>",
                     Num((f.left + f.width - f.right) / 2), Num(f.height - 10),
                     HtmlEscape(o.x_label));
  }
  if (!o.y_label.empty()) {
    const double cy = (f.top + f.height - f.bottom) / 2;
    s += fmt::format("<text x=\"14\" y=\"{}\" text-anchor=\"middle\" font-size=\"11\" "
                     "transform=\"rotate(-90 14 {})\">{}</text>",
                     Num(cy), Num(cy), HtmlEscape(o.y_label));
  }
  return s;
}

bool Finite(double a, double b) { return std::isfinite(a) && std::isfinite(b); }

}  // namespace

bool PlotOptions::IsValid(std::string* error) const {
  auto fail = [&](const std::string& why) {
    if (error) *error = why;
    return false;
  };
  if (width < 120 || height < 100) {
    return fail(fmt::format("plot size {}x{} is too small (need at least 120x100)", width, height));
  }
  if (fixed_x && !(std::isfinite(x_min) && std::isfinite(x_max) && x_max > x_min)) {
    return fail(fmt::format("x range [{}, {}] is not a finite, non-empty interval", x_min, x_max));
  }
  if (fixed_y && !(std::isfinite(y_min) && std::isfinite(y_max) && y_max > y_min)) {
    return fail(fmt::format("y range [{}, {}] is not a finite, non-empty interval", y_min, y_max));
  }
  return true;
}

std::vector<double> NiceTicks(double lo, double hi, int target) {
  std::vector<double> ticks;
  if (!Finite(lo, hi) || hi <= lo || target < 1) return ticks;
  const double raw = (hi - lo) / target;
  const double mag = std::pow(10.0, std::floor(std::log10(raw)));
  double step = mag;
  for (double m : {1.0, 2.0, 5.0, 10.0}) {
    step = m * mag;
    if (step >= raw) break;
  }
  // Tick i is k·m·10^e; computing it as an integer over 10^-e (for e < 0) keeps 0.6 exactly 0.6.
  const double m = std::round(step / mag);
  const double e = std::round(std::log10(mag));
  const auto value = [&](double k) {
    return e < 0 ? k * m / std::pow(10.0, -e) : k * m * std::pow(10.0, e);
  };
  for (double k = std::ceil(lo / step - 1e-9); value(k) <= hi + step * 1e-9; k += 1.0) {
    ticks.push_back(k == 0.0 ? 0.0 : value(k));
    if (ticks.size() > 100) break;
  }
  return ticks;
}

std::string LinePlotSvg(const std::vector<PlotSeries>& series, const PlotOptions& options) {
  std::string error;
  THROW_CHECK_MSG(options.IsValid(&error), "{}", error);
  double xmin = std::numeric_limits<double>::infinity(), xmax = -xmin, ymin = xmin, ymax = -xmin;
  bool any = false;
  for (const PlotSeries& s : series) {
    THROW_CHECK_EQ(s.x.size(), s.y.size());
    const bool has_band = !s.lower.empty() || !s.upper.empty();
    if (has_band) {
      THROW_CHECK_EQ(s.lower.size(), s.x.size());
      THROW_CHECK_EQ(s.upper.size(), s.x.size());
    }
    for (size_t i = 0; i < s.x.size(); ++i) {
      if (!Finite(s.x[i], s.y[i])) continue;
      any = true;
      xmin = std::min(xmin, s.x[i]);
      xmax = std::max(xmax, s.x[i]);
      ymin = std::min(ymin, s.y[i]);
      ymax = std::max(ymax, s.y[i]);
      if (has_band && Finite(s.lower[i], s.upper[i])) {
        ymin = std::min(ymin, s.lower[i]);
        ymax = std::max(ymax, s.upper[i]);
      }
    }
  }
  Frame f;
  f.width = options.width;
  f.height = options.height;
  if (options.fixed_x) {
    xmin = options.x_min;
    xmax = options.x_max;
  }
  if (options.fixed_y) {
    ymin = options.y_min;
    ymax = options.y_max;
  } else if (any) {
    const double pad = 0.05 * (ymax - ymin);
    ymin -= pad;
    ymax += pad;
  }
  Range(xmin, xmax);
  Range(ymin, ymax);
  f.x0 = xmin;
  f.x1 = xmax;
  f.y0 = ymin;
  f.y1 = ymax;
  std::string s = Axes(f, options, true);
  if (options.diagonal) {
    const double a = std::max(f.x0, f.y0), b = std::min(f.x1, f.y1);
    if (b > a) {
      s += fmt::format("<line x1=\"{}\" y1=\"{}\" x2=\"{}\" y2=\"{}\" stroke=\"#888888\" "
                       "stroke-dasharray=\"4 3\"/>",
                       Num(f.Px(a)), Num(f.Py(a)), Num(f.Px(b)), Num(f.Py(b)));
    }
  }
  if (!any) {
    s += fmt::format("<text x=\"{}\" y=\"{}\" text-anchor=\"middle\" font-size=\"12\" "
                     "fill=\"#888888\">no data</text>",
                     Num(options.width / 2.0), Num(options.height / 2.0));
  }
  int legend_row = 0;
  for (size_t k = 0; k < series.size(); ++k) {
    const PlotSeries& ser = series[k];
    const std::string color = ser.color.empty() ? kPalette[k % 8] : ser.color;
    const bool has_band = !ser.lower.empty();
    if (has_band && !ser.markers) {
      // Band: upper edge left to right, lower edge back.
      std::string pts;
      std::vector<size_t> idx;
      for (size_t i = 0; i < ser.x.size(); ++i) {
        if (std::isfinite(ser.x[i]) && Finite(ser.lower[i], ser.upper[i])) idx.push_back(i);
      }
      for (size_t i : idx) pts += Num(f.Px(ser.x[i])) + "," + Num(f.Py(ser.upper[i])) + " ";
      for (auto it = idx.rbegin(); it != idx.rend(); ++it) {
        pts += Num(f.Px(ser.x[*it])) + "," + Num(f.Py(ser.lower[*it])) + " ";
      }
      if (idx.size() >= 2) {
        s += fmt::format("<polygon points=\"{}\" fill=\"{}\" fill-opacity=\"0.18\" "
                         "stroke=\"none\"/>",
                         pts, color);
      }
    }
    if (ser.line) {
      std::string path;
      bool pen_down = false;
      for (size_t i = 0; i < ser.x.size(); ++i) {
        if (!Finite(ser.x[i], ser.y[i])) {
          pen_down = false;
          continue;
        }
        path += fmt::format("{}{},{} ", pen_down ? "L" : "M", Num(f.Px(ser.x[i])),
                            Num(f.Py(ser.y[i])));
        pen_down = true;
      }
      if (!path.empty()) {
        s += fmt::format("<path d=\"{}\" fill=\"none\" stroke=\"{}\" stroke-width=\"1.8\"{}/>",
                         path, color, ser.dashed ? " stroke-dasharray=\"6 4\"" : "");
      }
    }
    if (ser.markers) {
      for (size_t i = 0; i < ser.x.size(); ++i) {
        if (!Finite(ser.x[i], ser.y[i])) continue;
        const double px = f.Px(ser.x[i]);
        if (has_band && Finite(ser.lower[i], ser.upper[i])) {
          s += fmt::format("<line x1=\"{0}\" y1=\"{1}\" x2=\"{0}\" y2=\"{2}\" stroke=\"{3}\"/>",
                           Num(px), Num(f.Py(ser.lower[i])), Num(f.Py(ser.upper[i])), color);
        }
        s += fmt::format("<circle cx=\"{}\" cy=\"{}\" r=\"3\" fill=\"{}\"/>", Num(px),
                         Num(f.Py(ser.y[i])), color);
      }
    }
    if (!ser.label.empty()) {
      const double lx = f.left + 8, ly = f.top + 12 + 14 * legend_row++;
      s += fmt::format("<line x1=\"{}\" y1=\"{}\" x2=\"{}\" y2=\"{}\" stroke=\"{}\" "
                       "stroke-width=\"2.5\"{}/>",
                       Num(lx), Num(ly - 3), Num(lx + 16), Num(ly - 3), color,
                       ser.dashed ? " stroke-dasharray=\"4 2\"" : "");
      s += fmt::format("<text x=\"{}\" y=\"{}\" font-size=\"10\">{}</text>", Num(lx + 20),
                       Num(ly), HtmlEscape(ser.label));
    }
  }
  s += "</svg>";
  return s;
}

std::string ReliabilityDiagramSvg(const std::vector<PlotSeries>& curves, const std::string& title) {
  PlotOptions o;
  o.width = 380;
  o.height = 360;
  o.title = title;
  o.x_label = "nominal coverage 1 − α";
  o.y_label = "empirical coverage";
  o.fixed_x = o.fixed_y = true;
  o.x_min = o.y_min = 0.0;
  o.x_max = o.y_max = 1.0;
  o.diagonal = true;
  return LinePlotSvg(curves, o);
}

std::string BarChartSvg(const std::vector<Bar>& bars, const PlotOptions& options) {
  std::string error;
  THROW_CHECK_MSG(options.IsValid(&error), "{}", error);
  double ymin = 0.0, ymax = -std::numeric_limits<double>::infinity();
  for (const Bar& b : bars) {
    if (!std::isfinite(b.value)) continue;
    ymin = std::min(ymin, b.value);
    ymax = std::max(ymax, b.value);
    if (b.has_interval && Finite(b.lower, b.upper)) {
      ymin = std::min(ymin, b.lower);
      ymax = std::max(ymax, b.upper);
    }
  }
  if (options.fixed_y) {
    ymin = options.y_min;
    ymax = options.y_max;
  } else if (std::isfinite(ymax)) {
    ymax += 0.05 * (ymax - ymin);
  }
  Range(ymin, ymax);
  Frame f;
  f.width = options.width;
  f.height = options.height;
  f.x0 = 0.0;
  f.x1 = std::max<double>(1.0, static_cast<double>(bars.size()));
  f.y0 = ymin;
  f.y1 = ymax;
  std::string s = Axes(f, options, false);
  const double slot = (f.width - f.left - f.right) / f.x1;
  for (size_t i = 0; i < bars.size(); ++i) {
    const Bar& b = bars[i];
    const double cx = f.Px(i + 0.5);
    s += fmt::format("<text x=\"{}\" y=\"{}\" text-anchor=\"middle\" font-size=\"10\">{}</text>",
                     Num(cx), Num(f.height - f.bottom + 14), HtmlEscape(b.label));
    if (!std::isfinite(b.value)) {
      s += fmt::format("<text x=\"{}\" y=\"{}\" text-anchor=\"middle\" font-size=\"10\" "
                       "fill=\"#888888\">n/a</text>",
                       Num(cx), Num(f.Py(f.y0) - 4));
      continue;
    }
    const double y_top = f.Py(std::max(b.value, 0.0)), y_bot = f.Py(std::min(b.value, 0.0));
    s += fmt::format("<rect x=\"{}\" y=\"{}\" width=\"{}\" height=\"{}\" fill=\"{}\"/>",
                     Num(cx - 0.35 * slot), Num(y_top), Num(0.7 * slot),
                     Num(std::max(0.5, y_bot - y_top)), kPalette[i % 8]);
    if (b.has_interval && Finite(b.lower, b.upper)) {
      const double w = 0.12 * slot;
      s += fmt::format("<path d=\"M{0},{1} L{0},{2} M{3},{1} L{4},{1} M{3},{2} L{4},{2}\" "
                       "stroke=\"#222222\" fill=\"none\"/>",
                       Num(cx), Num(f.Py(b.lower)), Num(f.Py(b.upper)), Num(cx - w), Num(cx + w));
    }
  }
  s += "</svg>";
  return s;
}

}  // namespace plantnerf::eval
