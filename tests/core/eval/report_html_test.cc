// The self-contained report writer: base64, ticks, SVG plots, the HTML document, and the plant
// report on an empty and on a filled fake project. Acceptance point 4 of issue 9: no "http"
// anywhere and every <img> is a data: URI.
#include <gtest/gtest.h>

#include <regex>
#include <string>

#include "core/conformal/calibration_store.h"
#include "core/eval/html_writer.h"
#include "core/eval/plant_report.h"
#include "core/eval/protocol_report.h"
#include "core/eval/svg_plot.h"
#include "core/io/image.h"
#include "core/util/file.h"
#include "core/util/json.h"
#include "tests/core/eval/fake_benchmark.h"
#include "tests/testing.h"

namespace plantnerf::eval {
namespace {

int Count(const std::string& s, const std::string& what) {
  int n = 0;
  for (size_t p = s.find(what); p != std::string::npos; p = s.find(what, p + 1)) ++n;
  return n;
}

// Structure checks shared by every document: doctype, balanced elements, no outside resource,
// every image inline.
void ExpectSelfContained(const std::string& html) {
  EXPECT_EQ(html.rfind("<!DOCTYPE html>", 0), 0u);
  EXPECT_NE(html.find("</html>"), std::string::npos);
  EXPECT_EQ(html.find("http"), std::string::npos) << "external reference in the report";
  EXPECT_EQ(html.find("<link"), std::string::npos);
  EXPECT_EQ(html.find("<script"), std::string::npos);
  for (const char* tag : {"svg", "table", "div", "body", "head", "tr", "h2", "h3"}) {
    EXPECT_EQ(Count(html, std::string("<") + tag + ">") + Count(html, std::string("<") + tag + " "),
              Count(html, std::string("</") + tag + ">"))
        << tag;
  }
  const std::regex img("<img ([^>]*)>");
  for (auto it = std::sregex_iterator(html.begin(), html.end(), img); it != std::sregex_iterator(); ++it) {
    EXPECT_EQ((*it)[1].str().rfind("src=\"data:image/png;base64,", 0), 0u) << (*it)[1].str().substr(0, 80);
  }
}

TEST(Base64, Rfc4648Vectors) {
  EXPECT_EQ(Base64Encode(""), "");
  EXPECT_EQ(Base64Encode("f"), "Zg==");
  EXPECT_EQ(Base64Encode("fo"), "Zm8=");
  EXPECT_EQ(Base64Encode("foo"), "Zm9v");
  EXPECT_EQ(Base64Encode("foob"), "Zm9vYg==");
  EXPECT_EQ(Base64Encode("fooba"), "Zm9vYmE=");
  EXPECT_EQ(Base64Encode("foobar"), "Zm9vYmFy");
  EXPECT_EQ(Base64Encode(std::string("\xff\x00\x10", 3)), "/wAQ");
}

TEST(NiceTicks, CoverTheRangeInRoundSteps) {
  EXPECT_EQ(NiceTicks(0.0, 1.0), (std::vector<double>{0.0, 0.2, 0.4, 0.6, 0.8, 1.0}));
  const auto t = NiceTicks(23.7, 31.2);
  ASSERT_GE(t.size(), 3u);
  EXPECT_GE(t.front(), 23.7);
  EXPECT_LE(t.back(), 31.2);
  const double step = t[1] - t[0];
  EXPECT_TRUE(std::abs(step - 1.0) < 1e-12 || std::abs(step - 2.0) < 1e-12) << step;
  EXPECT_TRUE(NiceTicks(1.0, 1.0).empty());
}

TEST(SvgPlot, LinePlotHasAxesLegendAndEscapes) {
  PlotSeries s;
  s.label = "a<b & c";
  s.x = {0, 1, 2, 3};
  s.y = {1, 2, std::nan(""), 4};
  s.lower = {0.5, 1.5, 0, 3.5};
  s.upper = {1.5, 2.5, 0, 4.5};
  PlotOptions o;
  o.title = "t";
  o.x_label = "x";
  const std::string svg = LinePlotSvg({s}, o);
  EXPECT_EQ(svg.rfind("<svg", 0), 0u);
  EXPECT_EQ(svg.substr(svg.size() - 6), "</svg>");
  EXPECT_NE(svg.find("a&lt;b &amp; c"), std::string::npos);
  EXPECT_EQ(svg.find("a<b"), std::string::npos);
  EXPECT_NE(svg.find("<polygon"), std::string::npos);  // the band
  // The NaN point breaks the line: two "M" moves.
  const size_t path = svg.find("<path d=\"");
  ASSERT_NE(path, std::string::npos);
  const std::string d = svg.substr(path, svg.find('"', path + 9) - path);
  EXPECT_EQ(Count(d, "M"), 2) << d;
  EXPECT_EQ(svg.find("http"), std::string::npos);
  EXPECT_NE(LinePlotSvg({}, o).find("no data"), std::string::npos);
  PlotOptions bad;
  bad.width = 10;
  EXPECT_FALSE(bad.IsValid(nullptr));
  EXPECT_THROW(LinePlotSvg({s}, bad), InvariantError);
  PlotSeries mismatched;
  mismatched.x = {1, 2};
  mismatched.y = {1};
  EXPECT_THROW(LinePlotSvg({mismatched}, o), InvariantError);
  const std::string rel = ReliabilityDiagramSvg({s}, "r");
  EXPECT_NE(rel.find("stroke-dasharray=\"4 3\""), std::string::npos);  // the diagonal
  Bar b1;
  b1.label = "one";
  b1.value = 3;
  b1.has_interval = true;
  b1.lower = 2;
  b1.upper = 4;
  Bar b2;
  b2.label = "two";
  b2.value = std::nan("");
  const std::string bars = BarChartSvg({b1, b2}, o);
  EXPECT_EQ(Count(bars, "<rect"), 3);  // background, frame, one bar (the NaN one is "n/a")
  EXPECT_NE(bars.find("n/a"), std::string::npos);
}

TEST(HtmlDocument, SelfContainedWithInlineImages) {
  testing::TempDir dir;
  Image image(8, 6, 3);
  for (float& v : image.pixels) v = 0.25f;
  SaveImage(dir / "a.png", image);
  std::string error;
  const auto png = LoadImageAsPng(dir / "a.png", 4, &error);
  ASSERT_TRUE(png) << error;
  EXPECT_EQ(png->substr(1, 3), "PNG");
  EXPECT_FALSE(LoadImageAsPng(dir / "missing.png", 4, &error));
  EXPECT_NE(error.find("missing.png"), std::string::npos);

  HtmlDocument doc("Title <x>");
  doc.Heading(2, "Section one");
  doc.Paragraph("text & more");
  doc.Note("not run: nothing");
  doc.Table({"a", "b"}, {{"1", "2"}, {"3"}});
  PlotSeries s;
  s.x = {0, 1};
  s.y = {0, 1};
  doc.Svg(LinePlotSvg({s}, PlotOptions{}));
  doc.Figures({{*png, "image"}, {"", "absent"}});
  const std::string html = doc.Finish();
  ExpectSelfContained(html);
  EXPECT_EQ(doc.images(), 1);
  EXPECT_EQ(doc.plots(), 1);
  EXPECT_NE(html.find("<title>Title &lt;x&gt;</title>"), std::string::npos);
  EXPECT_NE(html.find("text &amp; more"), std::string::npos);
  EXPECT_EQ(Count(html, "<img "), 1);
}

TEST(PlantReport, EmptyProjectSaysNotRun) {
  testing::TempDir dir;
  PlantReportInputs in;
  in.project = dir.path();
  const PlantReport r = BuildPlantReport(in);
  ExpectSelfContained(r.html);
  // Only the stage table has content; every other section says why it is not there.
  EXPECT_EQ(r.sections_run, std::vector<std::string>{"Stages"});
  EXPECT_EQ(r.sections_missing.size(), 6u);
  EXPECT_GE(Count(r.html, "not run"), 6);
  EXPECT_EQ(r.images, 0);
}

TEST(PlantReport, FilledProjectHasEverySection) {
  testing::TempDir dir;
  const auto project = dir / "plant";
  testing::FakePlantSpec spec;
  spec.name = "plant";
  spec.rays = 500;
  testing::WriteFakePlant(dir.path(), spec);
  WriteFileAtomic(project / "model" / "train_log.csv",
                  "step,elapsed_s,loss,train_psnr,heldout_psnr\n50,1,0.03,15,nan\n100,2,0.01,22,"
                  "20.5\n150,3,0.008,24,nan\n");
  Image image(32, 24, 3);
  for (size_t i = 0; i < image.pixels.size(); ++i) image.pixels[i] = float(i % 7) / 7.0f;
  for (const char* suffix : {"_rgb.png", "_u_al.png", "_u_ep.png", "_u_total.png"}) {
    SaveImage(project / "maps" / (std::string("000_a") + suffix), image);
  }
  WriteJsonFile(project / "maps" / "uncertainty.json",
                {{"views", Json::array({{{"name", "a.png"}, {"stem", "000_a"}, {"heldout", true},
                                         {"psnr", 27.0}, {"mean_u_al", 0.001},
                                         {"mean_u_ep", 0.0002}, {"mean_u_total", 0.0012}}})}});
  WriteJsonFile(project / "mesh" / "traits.json",
                {{"units", "m"}, {"filtered", {{"height", 0.08}}}, {"unfiltered", {{"height", 0.09}}},
                 {"summary", {{"message", "mesh: grid 98"}}}});
  SaveImage(project / "mesh" / "thumbnail.png", image);
  SaveImage(project / "guidance.png", image);
  WriteJsonFile(project / "guidance.json",
                {{"message", "guidance: 36 bins"},
                 {"recommendations", Json::array({{{"rank", 1}, {"azimuth_deg", 285.0},
                                                   {"elevation_deg", 3.3}, {"advice", "film more"}}})}});
  // A calibration store from another fake plant with the same score distribution.
  testing::FakePlantSpec cal = spec;
  cal.name = "cal";
  cal.seed = 99;
  testing::WriteFakePlant(dir.path(), cal);
  const auto cal_res = conformal::ReadPlantResiduals(dir / "cal");
  conformal::CalibrationOptions copt;
  SaveCalibrationStore(
      conformal::BuildCalibrationStore(
          {cal_res.Scores(conformal::UncertaintySource::kTotal, copt.epsilon, "cal")}, copt),
      dir / "store");
  WriteJsonFile(project / "project.json",
                {{"stages", {{"train", {{"status", "done"}, {"wall_s", 12.5},
                                        {"summary", {{"message", "trained"}}}}}}}});

  PlantReportInputs in;
  in.project = project;
  in.calibration = dir / "store";
  in.title = "Plant report: plant";
  const PlantReport r = BuildPlantReport(in);
  ExpectSelfContained(r.html);
  EXPECT_TRUE(r.sections_missing.empty()) << r.sections_missing.front();
  EXPECT_EQ(r.sections_run.size(), 7u);
  EXPECT_EQ(r.images, 4 + 1 + 1);  // one heatmap row, the thumbnail, the guidance map
  // loss + PSNR + reliability + 3 sparsification curves.
  EXPECT_EQ(r.plots, 6);
  EXPECT_NE(r.html.find("trained"), std::string::npos);     // project.json summary
  EXPECT_NE(r.html.find("film more"), std::string::npos);   // guidance recommendation
  EXPECT_NE(r.html.find("conformal"), std::string::npos);   // coverage table
  EXPECT_NE(r.html.find("0.08"), std::string::npos);        // trait
}

TEST(BenchmarkReport, FullAndTooSmallBenchmarks) {
  for (int plants : {1, 4}) {
    testing::TempDir dir;
    testing::WriteFakeBenchmark(dir.path(), plants, 300);
    ProtocolOptions options;
    options.folds = 2;
    options.bootstrap.resamples = 200;
    const ProtocolResult r = RunProtocol(LoadBenchmark(dir.path()), options);
    const std::string html = BenchmarkReportHtml(r, ProtocolTables(r), "plantnerf eval b -o r");
    ExpectSelfContained(html);
    EXPECT_NE(html.find("Table 11"), std::string::npos);
    if (plants == 1) {
      EXPECT_NE(html.find("not run: fewer than 2 plants"), std::string::npos);
    } else {
      EXPECT_NE(html.find("reliability diagram"), std::string::npos);
      EXPECT_NE(html.find("by U_total (AUSE"), std::string::npos);
      EXPECT_NE(html.find("PSNR vs n_frames"), std::string::npos);
    }
  }
}

TEST(ReadCsvColumns, NanAndPartialRows) {
  testing::TempDir dir;
  WriteFileAtomic(dir / "log.csv", "step,loss\n1,0.5\n2,nan\n3");
  CsvColumns c;
  std::string error;
  ASSERT_TRUE(ReadCsvColumns(dir / "log.csv", &c, &error)) << error;
  EXPECT_EQ(c.Index("loss"), 1);
  EXPECT_EQ(c.Index("nope"), -1);
  ASSERT_EQ(c.values[0].size(), 2u);  // the cut-off last row is dropped
  EXPECT_TRUE(std::isnan(c.values[1][1]));
  EXPECT_FALSE(ReadCsvColumns(dir / "none.csv", &c, &error));
  EXPECT_NE(error.find("none.csv"), std::string::npos);
}

}  // namespace
}  // namespace plantnerf::eval
