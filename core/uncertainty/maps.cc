#include "core/uncertainty/maps.h"

#include <algorithm>
#include <chrono>
#include <cmath>

#include <fmt/format.h>

#include "core/conformal/residual_file.h"
#include "core/io/image.h"
#include "core/project/project_files.h"
#include "core/util/check.h"
#include "core/util/logging.h"
#include "core/util/file.h"
#include "core/util/output_paths.h"

namespace plantnerf::uncertainty {

bool MapsOptions::IsValid(std::string* error) const { return mc.IsValid(error); }

Json MapsOptions::ToJson() const {
  return Json{{"mc_dropout", mc.ToJson()},
              {"write_images", write_images},
              {"write_heatmaps", write_heatmaps},
              {"write_residuals", write_residuals},
              {"colormap", std::string(ColormapName(colormap))}};
}

Json ViewMapsSummary::ToJson() const {
  return Json{{"view", view},           {"name", name},
              {"heldout", heldout},     {"width", width},
              {"height", height},       {"psnr", psnr},
              {"mean_u_al", mean_u_al}, {"mean_u_ep", mean_u_ep},
              {"mean_u_total", mean_u_total}, {"seconds", seconds},
              {"stem", stem}};
}

Json MapsSummary::ToJson() const {
  Json v = Json::array();
  for (const auto& s : views) v.push_back(s.ToJson());
  return Json{{"views", v},
              {"passes", passes},
              {"dropout_p", dropout_p},
              {"shared_encoding", shared_encoding},
              {"residual_rays", residual_rays},
              {"residual_file", residual_file.string()},
              {"residual_region_counts", residual_region_counts},
              {"residual_plant_rays", residual_plant_rays},
              {"seconds", seconds},
              {"message", message}};
}

std::string ViewStem(int view_index, const std::string& frame_name) {
  std::string name = frame_name;
  const auto dot = name.find_last_of('.');
  if (dot != std::string::npos && name.find('/', dot) == std::string::npos) name.resize(dot);
  for (char& c : name) {
    if (!(std::isalnum(static_cast<unsigned char>(c)) || c == '-' || c == '_')) c = '_';
  }
  return fmt::format("{:03d}_{}", view_index, name);
}

namespace {

// One float map as a 1-channel image.
Image FloatImage(const std::vector<float>& values, int w, int h) {
  Image img(w, h, 1);
  std::copy(values.begin(), values.end(), img.pixels.begin());
  return img;
}

double Mean(const std::vector<float>& v) {
  double s = 0;
  for (float x : v) s += x;
  return v.empty() ? 0.0 : s / v.size();
}

void WriteHeatmap(const std::filesystem::path& path, const std::vector<float>& values, int w, int h,
                  const std::string& label, const std::string& units, Colormap colormap) {
  HeatmapOptions o;
  o.colormap = colormap;
  o.label = label;
  o.units = units;
  WriteHeatmapPng(path, values, w, h, o);
}

}  // namespace

MapsSummary WriteUncertaintyMaps(const model::LoadedModel& model, const model::TrainingData& data,
                                 const std::vector<int>& views,
                                 const std::filesystem::path& maps_dir, const MapsOptions& options,
                                 ThreadPool* pool, const RayRegionFn& regions) {
  namespace fs = std::filesystem;
  std::string error;
  if (!options.IsValid(&error)) {
    throw UserError("uncertainty options", error, std::to_string(options.mc.passes), "K ≥ 2");
  }
  if (views.empty()) throw UserError("uncertainty", "no views to render", "", "at least one view");
  for (int v : views) {
    if (v < 0 || v >= static_cast<int>(data.views().size())) {
      throw UserError("uncertainty", "no such view", std::to_string(v),
                      fmt::format("0 … {}", static_cast<int>(data.views().size()) - 1));
    }
  }
  const auto t0 = std::chrono::steady_clock::now();
  CreateDirectories(maps_dir, "maps folder");
  const model::ModelView view_model = model.View();
  MapsSummary summary;
  summary.passes = options.mc.passes;
  summary.dropout_p = model.field->DropoutProbability();
  std::vector<float> res_pred, res_true, res_al, res_ep;
  std::vector<uint8_t> res_region;
  std::vector<uint8_t> res_plant;  // plant flags from the held-out views' masks
  bool all_labelled = static_cast<bool>(regions);
  bool all_masked = true;
  for (int v : views) {
    const model::TrainingView& view = data.views()[v];
    model::RayBatch rays;
    data.ViewRays(v, &rays);
    UncertaintyRays u;
    model::ModelView ray_model = view_model;
    ray_model.background_per_ray = rays.background.empty() ? nullptr : rays.background.data();
    const McDropoutSummary mc = RenderUncertainty(ray_model, rays.origins.data(),
                                                  rays.directions.data(), rays.size(), options.mc,
                                                  &u, pool);
    summary.shared_encoding = mc.shared_encoding;
    const int w = view.camera.width, h = view.camera.height;
    ViewMapsSummary s;
    s.view = v;
    s.name = view.name;
    s.heldout = view.heldout;
    s.width = w;
    s.height = h;
    s.seconds = mc.seconds;
    s.stem = ViewStem(v, view.name);
    double sq = 0;
    for (int64_t i = 0; i < 3 * rays.size(); ++i) {
      const double d = double(u.rgb[i]) - rays.rgb[i];
      sq += d * d;
    }
    s.psnr = model::PsnrFromMse(sq / std::max<double>(1.0, 3.0 * rays.size()));
    s.mean_u_al = Mean(u.u_al);
    s.mean_u_ep = Mean(u.u_ep);
    s.mean_u_total = Mean(u.u_total);
    if (options.write_images) {
      Image rgb(w, h, 3);
      std::copy(u.rgb.begin(), u.rgb.end(), rgb.pixels.begin());
      SaveImage(maps_dir / (s.stem + "_rgb.tiff"), rgb);
      SaveImage(maps_dir / (s.stem + "_rgb.png"), rgb);
      SaveImage(maps_dir / (s.stem + "_u_al.tiff"), FloatImage(u.u_al, w, h));
      SaveImage(maps_dir / (s.stem + "_u_ep.tiff"), FloatImage(u.u_ep, w, h));
      SaveImage(maps_dir / (s.stem + "_u_total.tiff"), FloatImage(u.u_total, w, h));
      SaveImage(maps_dir / (s.stem + "_depth.tiff"), FloatImage(u.depth, w, h));
      SaveImage(maps_dir / (s.stem + "_opacity.tiff"), FloatImage(u.opacity, w, h));
      if (options.write_heatmaps) {
        const std::string units = "colour variance per channel";
        WriteHeatmap(maps_dir / (s.stem + "_u_al.png"), u.u_al, w, h, "U_al", units, options.colormap);
        WriteHeatmap(maps_dir / (s.stem + "_u_ep.png"), u.u_ep, w, h,
                     fmt::format("U_ep (K={})", options.mc.passes), units, options.colormap);
        WriteHeatmap(maps_dir / (s.stem + "_u_total.png"), u.u_total, w, h, "U_total", units,
                     options.colormap);
        WriteHeatmap(maps_dir / (s.stem + "_depth.png"), u.depth, w, h, "depth", "world units",
                     Colormap::kMagma);
      }
    }
    if (options.write_residuals && view.heldout) {
      res_pred.insert(res_pred.end(), u.rgb.begin(), u.rgb.end());
      res_true.insert(res_true.end(), rays.rgb.begin(), rays.rgb.end());
      res_al.insert(res_al.end(), u.u_al.begin(), u.u_al.end());
      res_ep.insert(res_ep.end(), u.u_ep.begin(), u.u_ep.end());
      if (all_masked && static_cast<int64_t>(view.mask.size()) == rays.size()) {
        for (uint8_t m : view.mask) res_plant.push_back(m != 0 ? 1 : 0);
      } else {
        all_masked = false;
      }
      if (all_labelled) {
        const std::vector<uint8_t> labels = regions(v, rays);
        all_labelled = static_cast<int64_t>(labels.size()) == rays.size();
        res_region.insert(res_region.end(), labels.begin(), labels.end());
      }
    }
    summary.message += fmt::format(
        "view {:3d} {:<24} {} PSNR {:5.2f} dB  mean U_al {:.2e}  U_ep {:.2e}  U_total {:.2e}  {:.2f} s\n",
        v, view.name, view.heldout ? "held-out" : "train   ", s.psnr, s.mean_u_al, s.mean_u_ep,
        s.mean_u_total, s.seconds);
    summary.views.push_back(std::move(s));
  }
  if (options.write_residuals) {
    if (res_al.empty()) {
      LogWarning("uncertainty: no held-out view among the rendered views: no residual file written");
    } else {
      summary.residual_file = maps_dir / "residuals.bin";
      if (!all_labelled) res_region.clear();
      if (!all_masked) res_plant.clear();
      conformal::WriteResidualFile(summary.residual_file, res_pred, res_true, res_al, res_ep,
                                   res_region, res_plant);
      if (!res_plant.empty()) {
        summary.residual_plant_rays = std::count(res_plant.begin(), res_plant.end(), uint8_t{1});
      }
      summary.residual_rays = static_cast<int64_t>(res_al.size());
      for (uint8_t r : res_region) {
        if (r >= summary.residual_region_counts.size()) summary.residual_region_counts.resize(r + 1);
        ++summary.residual_region_counts[r];
      }
    }
  }
  summary.seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  summary.message += fmt::format("{} views, K = {}, p = {:.3g} ({} path), {:.1f} s", views.size(),
                                 summary.passes, summary.dropout_p,
                                 summary.shared_encoding ? "shared-encoding" : "generic",
                                 summary.seconds);
  if (summary.residual_rays > 0) {
    summary.message += fmt::format("; {} held-out rays → {}{}", summary.residual_rays,
                                   summary.residual_file.string(),
                                   summary.residual_region_counts.empty() ? "" : " (with region labels)");
    summary.message += summary.residual_plant_rays >= 0
                           ? fmt::format("; {} plant rays (masks)", summary.residual_plant_rays)
                           : "; no plant masks on every held-out view: no plant flags";
  }
  Json report = summary.ToJson();
  report["options"] = options.ToJson();
  report["step"] = model.step;
  project::WriteMapsIndex(maps_dir, report);
  return summary;
}

}  // namespace plantnerf::uncertainty
