// Colormaps and heatmap pictures (core/io/heatmap).
#include "core/io/heatmap.h"

#include <gtest/gtest.h>

#include <cmath>
#include <limits>
#include <opencv2/imgcodecs.hpp>
#include <vector>

#include "core/util/check.h"
#include "tests/testing.h"

namespace plantnerf {
namespace {

void ExpectNear(const Rgb8& got, const Rgb8& expected, int tolerance = 2) {
  for (int c = 0; c < 3; ++c) EXPECT_NEAR(got[c], expected[c], tolerance) << "channel " << c;
}

double Luminance(const Rgb8& c) { return 0.2126 * c[0] + 0.7152 * c[1] + 0.0722 * c[2]; }

TEST(Colormap, KnownEndpoints) {
  // matplotlib viridis / magma and Google turbo end colours.
  ExpectNear(ColormapColor(Colormap::kViridis, 0.0), {68, 1, 84});
  ExpectNear(ColormapColor(Colormap::kViridis, 1.0), {253, 231, 37});
  ExpectNear(ColormapColor(Colormap::kMagma, 0.0), {0, 0, 4});
  ExpectNear(ColormapColor(Colormap::kMagma, 1.0), {252, 253, 191});
  ExpectNear(ColormapColor(Colormap::kTurbo, 0.0), {48, 18, 59});
  ExpectNear(ColormapColor(Colormap::kTurbo, 1.0), {122, 4, 3});
  // Viridis and magma get lighter monotonically (perceptual ordering).
  for (Colormap m : {Colormap::kViridis, Colormap::kMagma}) {
    for (int i = 8; i < 256; i += 8) {
      EXPECT_GT(Luminance(ColormapTable(m)[i]), Luminance(ColormapTable(m)[i - 8]));
    }
  }
  EXPECT_EQ(ParseColormap("turbo", "x"), Colormap::kTurbo);
  EXPECT_EQ(ParseColormap(ColormapName(Colormap::kMagma), "x"), Colormap::kMagma);
  EXPECT_THROW(ParseColormap("jet", "--colormap"), UserError);
}

TEST(Heatmap, ColorizeMapsValuesNanAndInf) {
  const std::vector<float> values = {
      0.0f, 0.5f, 1.0f, std::nanf(""), std::numeric_limits<float>::infinity(), 2.0f};
  HeatmapOptions options;
  options.auto_range = false;
  options.min_value = 0.0;
  options.max_value = 1.0;
  const Rgb8Image img = ColorizeMap(values, 3, 2, options);
  EXPECT_EQ(img.at(0, 0), ColormapColor(Colormap::kViridis, 0.0));
  EXPECT_EQ(img.at(1, 0), ColormapColor(Colormap::kViridis, 0.5));
  EXPECT_EQ(img.at(2, 0), ColormapColor(Colormap::kViridis, 1.0));
  EXPECT_EQ(img.at(0, 1), options.nan_color);
  EXPECT_EQ(img.at(1, 1), options.inf_color);
  EXPECT_EQ(img.at(2, 1), ColormapColor(Colormap::kViridis, 1.0));  // clamped
  EXPECT_THROW(ColorizeMap(values, 4, 2, options), UserError);
  // Auto range ignores non-finite values.
  HeatmapOptions automatic;
  automatic.upper_percentile = 100.0;
  const HeatmapRange r = ResolveHeatmapRange(values, automatic);
  EXPECT_EQ(r.min_value, 0.0);
  EXPECT_EQ(r.max_value, 2.0);
  std::string error;
  EXPECT_TRUE(HeatmapOptions().IsValid(&error)) << error;
}

TEST(Heatmap, PngHasMapColourBarAndLabel) {
  testing::TempDir dir;
  const int w = 64, h = 48;
  std::vector<float> values(w * h);
  for (int y = 0; y < h; ++y)
    for (int x = 0; x < w; ++x) values[y * w + x] = 0.01f * x;  // horizontal ramp
  HeatmapOptions options;
  options.colormap = Colormap::kMagma;
  options.label = "U_ep";
  options.units = "variance";
  WriteHeatmapPng(dir / "u_ep.png", values, w, h, options);
  const cv::Mat bgr = cv::imread((dir / "u_ep.png").string(), cv::IMREAD_COLOR);
  ASSERT_FALSE(bgr.empty());
  EXPECT_GT(bgr.cols, w + 30);  // room for the bar and ticks
  EXPECT_GE(bgr.rows, h);
  // The map keeps its pixel positions.
  const Rgb8Image expected = ColorizeMap(values, w, h, options);
  for (int x : {0, 20, 63}) {
    const cv::Vec3b p = bgr.at<cv::Vec3b>(10, x);
    EXPECT_EQ((Rgb8{p[2], p[1], p[0]}), expected.at(x, 10)) << "x=" << x;
  }
  // The colour bar runs from the colormap's high end (top) to its low end (bottom): find a
  // column right of the map whose pixels change monotonically in luminance.
  int bar_columns = 0;
  for (int x = w; x < bgr.cols; ++x) {
    const cv::Vec3b top = bgr.at<cv::Vec3b>(30, x), bottom = bgr.at<cv::Vec3b>(bgr.rows - 12, x);
    const Rgb8 t{top[2], top[1], top[0]}, b{bottom[2], bottom[1], bottom[0]};
    if (Luminance(t) > 150 && Luminance(b) < 40 && t != Rgb8{255, 255, 255}) ++bar_columns;
  }
  EXPECT_GE(bar_columns, 10);
  // Text is drawn: dark pixels in the white panel above the bar (the label) and beside it (ticks).
  int dark_label = 0;
  for (int y = 0; y < 14; ++y)
    for (int x = w; x < bgr.cols; ++x) dark_label += bgr.at<cv::Vec3b>(y, x)[0] < 100;
  EXPECT_GT(dark_label, 10);
  // A different units label changes the picture.
  options.units = "rgb^2";
  const Rgb8Image a = RenderHeatmap(values, w, h, options);
  options.units = "variance";
  const Rgb8Image b = RenderHeatmap(values, w, h, options);
  EXPECT_NE(a.rgb, b.rgb);
  EXPECT_THROW(WriteHeatmapPng(dir / "no_such_dir_file" / "x.unknownext", values, w, h, options),
               UserError);
}

}  // namespace
}  // namespace plantnerf
