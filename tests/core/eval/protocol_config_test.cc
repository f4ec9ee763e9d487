// The protocol across configurations (core/eval/protocol.h): calibration stays within a
// configuration, folds follow the base plant, training variants get paired rows in Table 7, region
// labels give Table 11, and real projects get a within-scene split and a synth → real calibration.
#include <gtest/gtest.h>

#include <cmath>
#include <string>

#include "core/eval/protocol.h"
#include "core/eval/protocol_tables.h"
#include "core/io/image.h"
#include "core/util/check.h"
#include "core/util/json.h"
#include "tests/core/eval/fake_benchmark.h"
#include "tests/testing.h"

namespace plantnerf::eval {
namespace {

ProtocolOptions FastOptions() {
  ProtocolOptions o;
  o.bootstrap.resamples = 300;
  o.compute_ssim = false;
  return o;
}

// 6 base plants × variants "full" (error scale 2, 28 dB) and "mse" (error scale 4, 27 dB).
void WriteVariantBenchmark(const std::filesystem::path& bench) {
  Json plants = Json::array();
  for (int b = 0; b < 6; ++b) {
    for (const std::string variant : {"full", "mse"}) {
      testing::FakePlantSpec spec;
      spec.name = fmt::format("p{}_{}", b, variant);
      spec.rays = 1500;
      spec.seed = 77 + 10 * b + (variant == "mse");
      spec.error_scale = variant == "full" ? 2.0 : 4.0;
      spec.psnr = (variant == "full" ? 28.0 : 27.0) + 0.1 * b;
      spec.regions = {0, 1, 2, 3};
      testing::WriteFakePlant(bench, spec);
      plants.push_back({{"name", spec.name}, {"role", "test"}, {"base_plant", fmt::format("b{}", b)},
                        {"variant", variant}});
    }
  }
  WriteJsonFile(bench / "manifest.json",
                {{"name", "variants"},
                 {"defaults", {{"n_frames", 30}, {"selection", "visar"}, {"preset", "fast"}}},
                 {"plants", plants}});
}

TEST(ProtocolConfigs, CalibratesWithinAConfigurationAndPairsVariants) {
  testing::TempDir dir;
  WriteVariantBenchmark(dir.path());
  const ProtocolResult r = RunProtocol(LoadBenchmark(dir.path()), FastOptions());
  ASSERT_EQ(r.configs.size(), 2u);
  EXPECT_EQ(r.reference_config, "n_frames=30 selection=visar preset=fast variant=full");
  EXPECT_EQ(r.folds_used, 5);
  const int conf = r.MethodIndex("conformal");
  const int a10 = r.AlphaIndex(0.10);
  ASSERT_GE(conf, 0);
  // Each variant calibrated on its own plants is near nominal; calibrated on the other variant's
  // plants (scores half or twice as large) it would be far off (≈ 35 % or ≈ 100 %).
  for (const PlantResult& p : r.plants) {
    ASSERT_FALSE(p.methods.empty()) << p.name;
    EXPECT_NEAR(p.methods[conf].coverage[a10], 0.9, 0.05) << p.name;
    for (const PlantResult& q : r.plants) {
      if (p.base == q.base) {
        EXPECT_EQ(p.fold, q.fold);
      }
    }
  }
  // Method summaries: the 6 reference plants only.
  EXPECT_EQ(r.methods[conf].at_alpha[a10].coverage.n, 6);
  EXPECT_EQ(r.psnr.n, 6);
  // The variant grouping: mse vs full, 6 pairs, PSNR −1 dB each → all negative, p = 2/64.
  const Grouping* g = nullptr;
  for (const Grouping& x : r.groupings) {
    if (x.field == "variant") g = &x;
  }
  ASSERT_NE(g, nullptr);
  EXPECT_EQ(g->reference_value, "full");
  ASSERT_EQ(g->rows.size(), 2u);
  const GroupRow& mse = g->rows[0].value == "mse" ? g->rows[0] : g->rows[1];
  EXPECT_FALSE(mse.reference);
  EXPECT_EQ(mse.psnr_vs_reference.pairs, 6);
  EXPECT_NEAR(mse.psnr_vs_reference.difference.mean.estimate, -1.0, 1e-9);
  EXPECT_NEAR(mse.psnr_vs_reference.wilcoxon.p_value, 2.0 / 64.0, 1e-12);
  EXPECT_EQ(mse.coverage_vs_reference.pairs, 6);
  // The mse intervals are twice as wide (errors twice as large, same U).
  EXPECT_NEAR(mse.conformal_width.mean.estimate / g->rows[g->rows[0].value == "full" ? 0 : 1].conformal_width.mean.estimate,
              2.0, 0.15);
  // Table 7 has the interval rows and the two training rows, the mse one with its paired tests.
  bool found = false;
  for (const TextTable& t : ProtocolTables(r)) {
    if (t.id != "table7") continue;
    for (const auto& row : t.rows) {
      if (row[0] == "training: mse") {
        found = true;
        EXPECT_NE(row.back().find("PSNR: -1.00"), std::string::npos) << row.back();
        EXPECT_NE(row.back().find("p = 0.031"), std::string::npos) << row.back();
        // Holm over the variant grouping's two tests (ΔPSNR, Δcoverage): ≥ the raw p, ≤ 2× it.
        const size_t holm = row.back().find("Holm p = ");
        ASSERT_NE(holm, std::string::npos) << row.back();
        const double adjusted = std::stod(row.back().substr(holm + 9));
        EXPECT_GE(adjusted, 0.031) << row.back();
        EXPECT_LE(adjusted, 0.0626) << row.back();
      }
      if (row[0] == "training: full") {
        EXPECT_EQ(row.back(), "ref");
      }
    }
  }
  EXPECT_TRUE(found);
}

TEST(ProtocolRegions, StatsPerLabelAndTable11) {
  // Hand-made rays: U_total = 0.01 (half-width sqrt(0.01 + ε) ≈ 0.1 at q = 1), errors 0.05 or 0.2.
  conformal::PlantResiduals r;
  r.plant = "x";
  const std::vector<uint8_t> labels = {1, 1, 1, 1, 2, 2, 0, 0};
  r.error = {0.05f, 0.05f, 0.05f, 0.2f, 0.2f, 0.2f, 0.05f, 0.2f};
  r.u_al = std::vector<float>(8, 0.008f);
  r.u_ep = {0.002f, 0.002f, 0.002f, 0.002f, 0.004f, 0.004f, 0.0f, 0.0f};
  PlantMethodMetrics conformal;
  conformal.method = "conformal";
  conformal.scale = {1.0, 3.0};  // q at two α
  const auto stats = ComputeRegionStats(r, labels, conformal, 1e-6);
  ASSERT_EQ(stats.size(), 3u);
  EXPECT_EQ(stats[1].label, 1);
  EXPECT_EQ(stats[1].rays, 4);
  EXPECT_NEAR(stats[1].mean_u_ep, 0.002, 1e-9);
  EXPECT_NEAR(stats[1].coverage[0], 0.75, 1e-12);  // 3 of 4 within 0.1
  EXPECT_NEAR(stats[1].coverage[1], 1.0, 1e-12);   // all within 0.3
  EXPECT_NEAR(stats[2].coverage[0], 0.0, 1e-12);
  EXPECT_NEAR(stats[0].coverage[0], 0.5, 1e-12);
  EXPECT_TRUE(ComputeRegionStats(r, {}, conformal, 1e-6).empty());
  EXPECT_THROW(ComputeRegionStats(r, {1, 2}, conformal, 1e-6), InvariantError);

  // Through the protocol: labelled fake plants give Table 11 rows, background last.
  testing::TempDir dir;
  WriteVariantBenchmark(dir.path());
  const ProtocolResult p = RunProtocol(LoadBenchmark(dir.path()), FastOptions());
  ASSERT_EQ(p.regions.size(), 4u);
  EXPECT_EQ(p.regions[0].name, "leaf_surface");
  EXPECT_EQ(p.regions[3].name, "background (no plant)");
  EXPECT_EQ(p.regions[0].u_al.n, 6);  // reference plants only
  EXPECT_EQ(p.regions[0].rays, 6 * 1500 / 4);
  EXPECT_NEAR(p.regions[0].coverage.mean.estimate, 0.9, 0.05);  // exchangeable rays
  for (const TextTable& t : ProtocolTables(p)) {
    if (t.id == "table11") {
      EXPECT_EQ(t.rows.size(), 4u);
    }
    if (t.id == "strata") EXPECT_EQ(t.rows.size(), 4 * p.options.alphas.size());
    if (t.id == "plant_strata") EXPECT_EQ(t.rows.size(), 12u);  // every tested plant
  }

  // Strata from the region labels (label > 0 = plant): 3 of 4 rays are plant rays.
  ASSERT_EQ(p.strata.size(), 4u);
  EXPECT_EQ(p.strata[0].stratum, "plant");
  EXPECT_EQ(p.strata[1].stratum, "background");
  EXPECT_EQ(p.strata[2].stratum, "plant_pooled_q");
  EXPECT_EQ(p.strata[0].plants, 6);  // reference plants only
  EXPECT_EQ(p.strata[0].rays, 6 * 1500 * 3 / 4);
  EXPECT_EQ(p.strata[1].rays, 6 * 1500 / 4);
  const int a10 = p.AlphaIndex(0.10);
  EXPECT_NEAR(p.strata[0].pooled_coverage[a10], 0.9, 0.03);
  EXPECT_NEAR(p.strata[1].pooled_coverage[a10], 0.9, 0.05);
  for (const PlantResult& pr : p.plants) {
    EXPECT_EQ(pr.plant_rays, 1500 * 3 / 4);
    ASSERT_EQ(pr.strata.size(), 4u);
    EXPECT_EQ(pr.strata[0].calibration_rays + pr.strata[1].calibration_rays,
              pr.strata[2].calibration_rays);
  }
  EXPECT_EQ(p.ToJson()["strata"].size(), 4u);
}

TEST(ProtocolReal, WithinSceneSplitAndSynthToReal) {
  testing::TempDir dir;
  testing::WriteFakeBenchmark(dir / "bench", 10, 1500);  // error scale 2
  testing::WriteFakeRealProject(dir / "real" / "fox", 4.0);            // twice the synth errors
  Benchmark bench = LoadBenchmark(dir / "bench");
  AddRealProject(&bench, dir / "real" / "fox");
  EXPECT_THROW(AddRealProject(&bench, dir / "real" / "fox"), UserError);  // same name twice
  EXPECT_THROW(AddRealProject(&bench, dir / "real" / "none"), UserError);
  const ProtocolResult r = RunProtocol(bench, FastOptions());
  ASSERT_EQ(r.real.size(), 1u);
  const RealPlantResult& fox = r.real[0];
  EXPECT_EQ(fox.heldout_views, 4);
  EXPECT_EQ(fox.rays, 1600);
  EXPECT_NEAR(fox.quality.psnr, 28.0, 1e-9);
  ASSERT_EQ(fox.within.methods.size(), 2u);
  EXPECT_EQ(fox.within.methods[0].method, "conformal");
  EXPECT_EQ(fox.within.calibration_rays, 800);
  EXPECT_EQ(fox.within.test_rays, 800);
  const int a10 = r.AlphaIndex(0.10);
  // Within the scene the calibration fits: near 90 %. The synth calibration (scores half as
  // large) under-covers the real scene by far.
  EXPECT_NEAR(fox.within.methods[0].coverage[a10], 0.9, 0.05);
  ASSERT_EQ(fox.cross.methods.size(), 2u);
  EXPECT_LT(fox.cross.methods[0].coverage[a10], 0.6);
  EXPECT_EQ(fox.cross.test_rays, 1600);
  bool table = false;
  for (const TextTable& t : ProtocolTables(r)) {
    if (t.id == "real") table = t.rows.size() == 4u;  // 2 calibrations × 2 methods
  }
  EXPECT_TRUE(table);
  // A residual file that does not match its uncertainty.json: no split, a note, still a row.
  testing::WriteFakeRealProject(dir / "real2" / "romi", 2.0, 4);
  WriteJsonFile(dir / "real2" / "romi" / "maps" / "uncertainty.json", {{"views", Json::array()}});
  Benchmark b2 = LoadBenchmark(dir / "bench");
  AddRealProject(&b2, dir / "real2" / "romi");
  const ProtocolResult r2 = RunProtocol(b2, FastOptions());
  EXPECT_TRUE(r2.real[0].within.methods.empty());
  EXPECT_FALSE(r2.real[0].within.note.empty());
  EXPECT_FALSE(r2.real[0].cross.methods.empty());
}

TEST(HeldoutImages, FindsTheTrainedDatasetsImage) {
  // A project trained on a dataset elsewhere (plantnerf train DATASET -o P): the held-out image
  // is found through model/config.json data.dataset.
  testing::TempDir dir;
  Image truth(16, 16, 3), rendered(16, 16, 3);
  for (int y = 0; y < 16; ++y) {
    for (int x = 0; x < 16; ++x) {
      for (int c = 0; c < 3; ++c) {
        truth.at(x, y, c) = static_cast<float>((x + y + c) % 7) / 7.0f;
        rendered.at(x, y, c) = 0.9f * truth.at(x, y, c) + 0.05f;
      }
    }
  }
  SaveImage(dir / "data" / "images" / "a.png", truth);
  WriteJsonFile(dir / "data" / "transforms.json",
                {{"fl_x", 20.0}, {"fl_y", 20.0}, {"cx", 8.0}, {"cy", 8.0}, {"w", 16}, {"h", 16},
                 {"frames", Json::array({{{"file_path", "images/a.png"},
                                          {"transform_matrix", {{1, 0, 0, 0}, {0, 1, 0, 0},
                                                                {0, 0, 1, 4}, {0, 0, 0, 1}}}}})}});
  const auto p = dir / "project";
  SaveImage(p / "maps" / "000_a_rgb.tiff", rendered);
  WriteJsonFile(p / "maps" / "uncertainty.json",
                {{"views", Json::array({{{"heldout", true}, {"stem", "000_a"}, {"name", "images/a.png"},
                                         {"width", 16}, {"height", 16}}})}});
  HeldoutImageMetrics m = ComputeHeldoutImageMetrics(p);
  EXPECT_EQ(m.views, 0);  // no config: the image is nowhere in the project
  EXPECT_FALSE(m.note.empty());
  WriteJsonFile(p / "model" / "config.json", {{"data", {{"dataset", (dir / "data" / "transforms.json").string()}}}});
  m = ComputeHeldoutImageMetrics(p);
  EXPECT_EQ(m.views, 1) << m.note;
  EXPECT_GT(m.ssim, 0.5);
  EXPECT_LT(m.ssim, 1.0);
  EXPECT_GT(m.psnr, 15.0);
}

}  // namespace
}  // namespace plantnerf::eval
