// The automatic masks of a project against its mesh and its field: for each chosen view, a picture
// of the frame with the mask's outline and the mesh's vertices projected (inside the masks or
// not), and, with --opacity, the field's opacity rendered at the view, thresholded, and its IoU
// with the mask.
//
//   bench_mask_check PROJECT --views 1,21,41 [--downscale 2] [--mesh PROJECT/mesh/plant.ply]
//                    [--opacity] [--threshold 0.5] [--out DIR]
//
// The opacity mask is the pixels whose ray reaches `threshold` opacity with its expected depth
// point (depth / opacity) inside the plant box of mesh/traits.json (the visual hull's box, so
// floaters elsewhere in the scene box do not count). Both masks are compared at the rendered
// resolution, the automatic mask read at each pixel's centre. Writes, per view, DIR/view_K_overlay.png
// (brightened frame, mask outline red, vertices green inside / magenta outside the masks, cropped
// around the mask) and, with --opacity, DIR/view_K_masks.png (frame | automatic mask | opacity
// mask, same crop), and prints one line per view and the mean IoU.
#include <fmt/format.h>

#include <algorithm>
#include <cmath>
#include <cstdlib>
#include <iostream>
#include <sstream>
#include <string>

#include "core/io/image.h"
#include "core/io/mesh_io.h"
#include "core/mesh/visual_hull.h"
#include "core/model/ray_renderer.h"
#include "core/pipeline/mesh_stage.h"
#include "core/project/layout.h"
#include "core/project/project_model.h"
#include "core/util/check.h"
#include "core/util/json.h"
#include "core/util/threads.h"

namespace fs = std::filesystem;
using namespace plantnerf;

namespace {

struct Args {
  fs::path project;
  std::vector<int> views;
  int downscale = 2;
  fs::path mesh;
  bool opacity = false;
  double threshold = 0.5;
  fs::path out = ".";
};

// The crop: the mask's plant pixels' box (at the output scale) grown by a margin.
struct Crop {
  int x0 = 0, y0 = 0, x1 = 0, y1 = 0;
  int w() const { return x1 - x0; }
  int h() const { return y1 - y0; }
};

Crop CropAround(const Mask& mask, int d, int out_w, int out_h) {
  int x0 = mask.width, y0 = mask.height, x1 = -1, y1 = -1;
  for (int y = 0; y < mask.height; ++y)
    for (int x = 0; x < mask.width; ++x)
      if (mask.at(x, y)) {
        x0 = std::min(x0, x);
        x1 = std::max(x1, x);
        y0 = std::min(y0, y);
        y1 = std::max(y1, y);
      }
  if (x1 < 0) return {0, 0, out_w, out_h};
  Crop c{x0 / d, y0 / d, x1 / d + 1, y1 / d + 1};
  const int mx = std::max(10, c.w() / 5), my = std::max(10, c.h() / 10);
  return {std::max(0, c.x0 - mx), std::max(0, c.y0 - my), std::min(out_w, c.x1 + mx), std::min(out_h, c.y1 + my)};
}

Image Cropped(const Image& img, const Crop& c) {
  Image out(c.w(), c.h(), 3);
  for (int y = 0; y < c.h(); ++y)
    for (int x = 0; x < c.w(); ++x)
      for (int ch = 0; ch < 3; ++ch) out.at(x, y, ch) = img.at(c.x0 + x, c.y0 + y, std::min(ch, img.channels - 1));
  return out;
}

void Put(Image* img, int x, int y, float r, float g, float b) {
  if (x < 0 || y < 0 || x >= img->width || y >= img->height) return;
  img->at(x, y, 0) = r;
  img->at(x, y, 1) = g;
  img->at(x, y, 2) = b;
}

Args Parse(int argc, char** argv) {
  Args a;
  if (argc < 2) throw UserError("bench_mask_check", "no project", "", "bench_mask_check PROJECT --views 1,21");
  a.project = argv[1];
  for (int i = 2; i < argc; ++i) {
    const std::string k = argv[i];
    auto next = [&]() -> std::string {
      if (i + 1 >= argc) throw UserError(k, "needs a value");
      return argv[++i];
    };
    if (k == "--views") {
      std::stringstream ss(next());
      std::string part;
      while (std::getline(ss, part, ',')) a.views.push_back(std::stoi(part));
    } else if (k == "--downscale") {
      a.downscale = std::stoi(next());
    } else if (k == "--mesh") {
      a.mesh = next();
    } else if (k == "--opacity") {
      a.opacity = true;
    } else if (k == "--threshold") {
      a.threshold = std::stod(next());
    } else if (k == "--out") {
      a.out = next();
    } else {
      throw UserError("bench_mask_check", "unknown option", k);
    }
  }
  if (a.mesh.empty()) a.mesh = a.project / "mesh" / "plant.ply";
  if (a.downscale < 1) throw UserError("--downscale", "must be ≥ 1", std::to_string(a.downscale));
  return a;
}

}  // namespace

int main(int argc, char** argv) {
  try {
    const Args args = Parse(argc, argv);
    fs::create_directories(args.out);
    ThreadPool pool(0);
    const project::ProjectLayout layout(args.project);
    project::ProjectModelOptions load;
    load.pool = &pool;
    project::ProjectModel loaded = project::LoadProjectModel(layout, load);
    THROW_CHECK(loaded.dataset.has_value());
    const Dataset& dataset = *loaded.dataset;
    const std::vector<mesh::MaskedView> views = pipeline::LoadMaskedViews(args.project, dataset);
    const std::vector<mesh::PreparedMaskView> prepared = mesh::PrepareMaskViews(views, &pool);
    const TriangleMesh mesh = ReadPly(args.mesh);
    const Json traits = ReadJsonFile(layout.TraitsFile());
    const Eigen::Vector3d box_min(traits["plant_box"]["min"][0].get<double>(), traits["plant_box"]["min"][1].get<double>(),
                                  traits["plant_box"]["min"][2].get<double>());
    const Eigen::Vector3d box_max(traits["plant_box"]["max"][0].get<double>(), traits["plant_box"]["max"][1].get<double>(),
                                  traits["plant_box"]["max"][2].get<double>());
    // Which vertices the masks disown (the traits' rule: > 2 px from plant in most views seeing them).
    std::vector<uint8_t> outside(mesh.vertices.size(), 0);
    for (size_t v = 0; v < mesh.vertices.size(); ++v) {
      outside[v] = mesh::VerticesOutsideMasks({mesh.vertices[v]}, prepared, 2.0, nullptr).outside > 0;
    }
    const int d = args.downscale;
    double iou_sum = 0;
    int iou_n = 0;
    for (int k : args.views) {
      THROW_CHECK(k >= 0 && k < static_cast<int>(dataset.frames.size()));
      const mesh::MaskedView& view = views[static_cast<size_t>(k)];
      if (view.mask.empty()) {
        fmt::print("view {}: no mask\n", k);
        continue;
      }
      const Image image = LoadImage(dataset.frames[static_cast<size_t>(k)].image_path, d);
      const Camera cam = dataset.camera(static_cast<size_t>(k)).Scaled(1.0 / d);
      const Mask& mask = view.mask;
      const double mx = static_cast<double>(mask.width) / image.width, my = static_cast<double>(mask.height) / image.height;
      auto mask_at = [&](int x, int y) {
        const int u = std::min(mask.width - 1, static_cast<int>((x + 0.5) * mx));
        const int v = std::min(mask.height - 1, static_cast<int>((y + 0.5) * my));
        return mask.at(u, v);
      };
      const Crop crop = CropAround(mask, static_cast<int>(std::round(mx)), image.width, image.height);
      // Overlay: frame ×4 (a black backdrop), the mask's outline, the projected vertices.
      Image over = Cropped(image, crop);
      for (float& p : over.pixels) p = std::min(1.0f, 4.0f * p);
      for (int y = 0; y < crop.h(); ++y)
        for (int x = 0; x < crop.w(); ++x) {
          const int gx = crop.x0 + x, gy = crop.y0 + y;
          if (!mask_at(gx, gy)) continue;
          const bool edge = gx == 0 || gy == 0 || gx + 1 >= image.width || gy + 1 >= image.height || !mask_at(gx - 1, gy) ||
                            !mask_at(gx + 1, gy) || !mask_at(gx, gy - 1) || !mask_at(gx, gy + 1);
          if (edge) Put(&over, x, y, 1, 0, 0);
        }
      int64_t seen = 0, out_here = 0;
      for (size_t v = 0; v < mesh.vertices.size(); ++v) {
        const Eigen::Vector3d xc = view.cam_from_world * mesh.vertices[v].cast<double>();
        if (xc.z() <= 0) continue;
        const Eigen::Vector2d px = cam.Project(xc);
        const int x = static_cast<int>(px.x()) - crop.x0, y = static_cast<int>(px.y()) - crop.y0;
        if (x < 0 || y < 0 || x >= crop.w() || y >= crop.h()) continue;
        ++seen;
        out_here += outside[v];
        if (outside[v]) {
          Put(&over, x, y, 1, 0, 1);
        } else {
          Put(&over, x, y, 0, 1, 0);
        }
      }
      SaveImage(args.out / fmt::format("view_{}_overlay.png", k), over);
      std::string line = fmt::format("view {} ({}): image {}x{}, crop {}x{} at ({}, {}); {} vertices in the crop, {} disowned by the masks",
                                     k, dataset.frames[static_cast<size_t>(k)].name, image.width, image.height, crop.w(),
                                     crop.h(), crop.x0, crop.y0, seen, out_here);
      if (args.opacity) {
        // One ray per pixel centre of the downscaled image.
        const Rigid3 world_from_cam = view.cam_from_world.Inverse();
        const Eigen::Vector3d origin = world_from_cam * Eigen::Vector3d::Zero();
        const int64_t n = static_cast<int64_t>(image.width) * image.height;
        std::vector<float> o(3 * n), dir(3 * n);
        for (int y = 0; y < image.height; ++y)
          for (int x = 0; x < image.width; ++x) {
            const Eigen::Vector3d r = (world_from_cam * cam.Unproject(Eigen::Vector2d(x + 0.5, y + 0.5)) - origin).normalized();
            const int64_t i = static_cast<int64_t>(y) * image.width + x;
            for (int c = 0; c < 3; ++c) {
              o[3 * i + c] = static_cast<float>(origin[c]);
              dir[3 * i + c] = static_cast<float>(r[c]);
            }
          }
        model::RenderResult rr;
        model::RenderRays(loaded.trained.model.View(), o.data(), dir.data(), n, DropoutMode::Off(), &rr, &pool);
        int64_t both = 0, only_auto = 0, only_field = 0;
        Image panel(3 * crop.w(), crop.h(), 3);
        for (int y = 0; y < image.height; ++y)
          for (int x = 0; x < image.width; ++x) {
            const int64_t i = static_cast<int64_t>(y) * image.width + x;
            bool field = rr.opacity[i] >= args.threshold;
            if (field) {
              const Eigen::Vector3d p = origin + (rr.depth[i] / rr.opacity[i]) * Eigen::Vector3d(dir[3 * i], dir[3 * i + 1], dir[3 * i + 2]).cast<double>();
              field = (p.array() >= box_min.array()).all() && (p.array() <= box_max.array()).all();
            }
            const bool automatic = mask_at(x, y);
            both += field && automatic;
            only_auto += automatic && !field;
            only_field += field && !automatic;
            const int cx = x - crop.x0, cy = y - crop.y0;
            if (cx < 0 || cy < 0 || cx >= crop.w() || cy >= crop.h()) continue;
            for (int c = 0; c < 3; ++c) panel.at(cx, cy, c) = std::min(1.0f, 4.0f * image.at(x, y, std::min(c, image.channels - 1)));
            const float a = automatic ? 1.0f : 0.0f, f = field ? 1.0f : 0.0f;
            for (int c = 0; c < 3; ++c) panel.at(crop.w() + cx, cy, c) = a;
            for (int c = 0; c < 3; ++c) panel.at(2 * crop.w() + cx, cy, c) = f;
          }
        const double iou = both + only_auto + only_field > 0 ? static_cast<double>(both) / (both + only_auto + only_field) : 1.0;
        iou_sum += iou;
        ++iou_n;
        SaveImage(args.out / fmt::format("view_{}_masks.png", k), panel);
        line += fmt::format("; IoU(auto, opacity ≥ {}) = {:.3f} (both {}, auto only {}, opacity only {} px)", args.threshold, iou,
                            both, only_auto, only_field);
      }
      fmt::print("{}\n", line);
      std::fflush(stdout);
    }
    if (iou_n > 0) fmt::print("mean IoU over {} views: {:.3f}\n", iou_n, iou_sum / iou_n);
    return 0;
  } catch (const std::exception& e) {
    std::cerr << "bench_mask_check: " << e.what() << "\n";
    return 1;
  }
}
