// `plantnerf train` and `plantnerf render` end to end on a tiny project (transforms.json + PNGs
// of the analytic sphere scene), and their clear failures on bad input.
#include <gtest/gtest.h>

#include <filesystem>

#include "core/io/dataset.h"
#include "core/io/image.h"
#include "core/io/transforms_json.h"
#include "core/model/checkpoint.h"
#include "core/util/file.h"
#include "core/util/json.h"
#include "tests/core/train/synthetic_scene.h"
#include "tests/testing.h"

namespace plantnerf::train {
namespace {
namespace fs = std::filesystem;

// Writes <dir>/poses/transforms.json + images of 8 sphere views at 24×24, and a cheap preset.
void MakeProject(const fs::path& dir) {
  Dataset dataset;
  int v = 0;
  for (model::ViewInput& view : scene::MakeSphereViews(8, 24)) {
    const fs::path image = dir / "poses" / "images" / (view.name + ".png");
    SaveImage(image, view.image);
    if (v == 0) dataset.cameras.push_back(view.camera);
    dataset.frames.push_back({view.name, image, 0, view.cam_from_world});
    ++v;
  }
  dataset.bounds = scene::SphereBounds();
  WriteTransformsJson(dataset, dir / "poses" / "transforms.json");
  WriteFileAtomic(dir / "tiny.json", R"({
    "parent": "fast",
    "occupancy": {"warmup_updates": 2},
    "sampling": {"step_size": 0.015},
    "training": {"batch_rays": 256, "occupancy_update_interval": 8, "eval_interval": 10,
                 "checkpoint_interval": 10, "log_interval": 5, "mse_warmup_steps": 10}
  })");
}

TEST(TrainCli, TrainResumeAndRenderAProject) {
  testing::TempDir dir;
  MakeProject(dir.path());
  const std::string preset = (dir / "tiny.json").string();
  auto r = testing::RunPlantnerf("train " + dir.path().string() + " --preset " + preset +
                                 " --iters 20 --threads 2");
  ASSERT_EQ(r.exit_code, 0) << r.output;
  EXPECT_NE(r.output.find("Training ended (iterations) after 20 iterations"), std::string::npos) << r.output;
  EXPECT_NE(r.output.find("it/s"), std::string::npos) << r.output;
  EXPECT_NE(r.output.find("held-out"), std::string::npos) << r.output;
  for (const char* f : {"model/checkpoint.bin", "model/config.json", "model/train_log.csv",
                        "model/train_summary.json"}) {
    EXPECT_TRUE(fs::exists(dir / f)) << f;
  }
  const Json config = ReadJsonFile(dir / "model/config.json");
  EXPECT_EQ(config["field"]["otype"], "HashGridField");
  EXPECT_EQ(config["preset_chain"], Json({"tiny", "fast"}));
  // Resume to 30: the summary says it started at 20.
  r = testing::RunPlantnerf("--json train " + dir.path().string() + " --preset " + preset +
                            " --iters 30 --resume --threads 2");
  ASSERT_EQ(r.exit_code, 0) << r.output;
  EXPECT_EQ(model::ReadCheckpoint(dir / "model/checkpoint.bin").step, 30);
  const Json summary = ReadJsonFile(dir / "model/train_summary.json");
  EXPECT_EQ(summary["start_iteration"], 20);
  EXPECT_EQ(summary["iterations"], 30);
  // Resuming to fewer steps than the checkpoint has is refused and leaves the model alone.
  auto fewer = testing::RunPlantnerf("train " + dir.path().string() + " --preset " + preset +
                                     " --iters 10 --resume --threads 2");
  EXPECT_EQ(fewer.exit_code, 1) << fewer.output;
  EXPECT_NE(fewer.output.find("checkpoint.bin"), std::string::npos) << fewer.output;
  EXPECT_NE(fewer.output.find("iterations ≥ 30"), std::string::npos) << fewer.output;
  EXPECT_EQ(model::ReadCheckpoint(dir / "model/checkpoint.bin").step, 30);
  EXPECT_EQ(ReadJsonFile(dir / "model/config.json")["training"]["iterations"], 30);
  // Held-out SSIM of the full views (core/eval) in the training summary.
  ASSERT_TRUE(summary["heldout_ssim"].is_number()) << summary.dump();
  EXPECT_GE(summary["heldout_ssim"].get<double>(), 0.0);
  EXPECT_LE(summary["heldout_ssim"].get<double>(), 1.0);
  // Render the held-out view (view 0).
  r = testing::RunPlantnerf("render " + dir.path().string() + " --all-test --threads 2");
  ASSERT_EQ(r.exit_code, 0) << r.output;
  EXPECT_NE(r.output.find("PSNR"), std::string::npos) << r.output;
  EXPECT_NE(r.output.find("SSIM"), std::string::npos) << r.output;
  // render.json: PSNR and SSIM per view and their held-out means.
  const Json render = ReadJsonFile(dir / "maps/render.json");
  ASSERT_EQ(render["views"].size(), 1u);
  const double ssim = render["views"][0]["ssim"].get<double>();
  EXPECT_GE(ssim, 0.0);
  EXPECT_LE(ssim, 1.0);
  EXPECT_DOUBLE_EQ(render["heldout_mean"]["ssim"].get<double>(), ssim);
  EXPECT_NEAR(ssim, summary["heldout_ssim"].get<double>(), 1e-6);  // same model, same view
  EXPECT_DOUBLE_EQ(render["heldout_mean"]["psnr"].get<double>(),
                   render["views"][0]["psnr"].get<double>());
  const auto files = testing::ListFiles(dir / "maps");
  EXPECT_EQ(files, (std::vector<std::string>{"000_images_view0_beta.tiff", "000_images_view0_depth.tiff",
                                             "000_images_view0_rgb.png", "render.json"}));
  const Image beta = LoadImage(dir / "maps/000_images_view0_beta.tiff");
  EXPECT_EQ(beta.width, 24);
  EXPECT_GT(beta.pixels[0], 0.0f);  // U_al ≥ β_min everywhere
}

TEST(TrainCli, PrintConfigWithoutAProject) {
  const auto r = testing::RunPlantnerf("train --preset paper --print-config --iters 7");
  ASSERT_EQ(r.exit_code, 0) << r.output;
  const Json j = Json::parse(r.output.substr(r.output.find('{')));
  EXPECT_EQ(j["field"]["otype"], "NerfMlpField");
  EXPECT_EQ(j["training"]["iterations"], 7);
  EXPECT_EQ(j["training"]["learning_rate"], 0.0005);
}

TEST(TrainCli, BadInputGivesClearErrors) {
  testing::TempDir dir;
  auto r = testing::RunPlantnerf("train " + (dir / "nope").string());
  EXPECT_EQ(r.exit_code, 1);
  EXPECT_NE(r.output.find("no such project or dataset"), std::string::npos) << r.output;
  r = testing::RunPlantnerf("train --preset nosuch --print-config");
  EXPECT_EQ(r.exit_code, 1);
  EXPECT_NE(r.output.find("fast"), std::string::npos) << r.output;  // lists the presets
  MakeProject(dir.path());
  r = testing::RunPlantnerf("train " + dir.path().string() + " --time-budget 5 minutes");
  EXPECT_NE(r.exit_code, 0);
  r = testing::RunPlantnerf("train " + dir.path().string() + " --time-budget soon");
  EXPECT_EQ(r.exit_code, 1);
  EXPECT_NE(r.output.find("--time-budget"), std::string::npos) << r.output;
  r = testing::RunPlantnerf("train " + dir.path().string() + " --resume");
  EXPECT_EQ(r.exit_code, 1);
  EXPECT_NE(r.output.find("no checkpoint"), std::string::npos) << r.output;
  r = testing::RunPlantnerf("render " + dir.path().string() + " --view 0");
  EXPECT_EQ(r.exit_code, 1);
  EXPECT_NE(r.output.find("checkpoint"), std::string::npos) << r.output;
  EXPECT_FALSE(fs::exists(dir / "maps"));
  EXPECT_FALSE(fs::exists(dir / "model"));
}

}  // namespace
}  // namespace plantnerf::train
