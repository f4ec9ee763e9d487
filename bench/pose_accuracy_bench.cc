// bench_pose_accuracy <project> <truth dataset>: how well the pose stage of a project recovered
// the cameras of a dataset with known poses (e.g. a ROMI scan whose video was the input).
// Frame k of the video is frame k of the truth dataset (in its order); the project's frames are
// mapped to video frames through <project>/frames/selection.json (without one, by image stem).
// Prints: frames registered of frames selected, COLMAP's times (poses/pose_summary.json), and the
// camera-centre error after a Sim3 (Umeyama) alignment: rms and max, in the truth's units and
// in % of the truth's orbit radius. `--json` prints the same as one JSON object.
#include <fmt/format.h>

#include <cmath>
#include <cstdio>
#include <map>
#include <string>

#include "core/geometry/circle_fit.h"
#include "core/geometry/rigid3.h"
#include "core/io/dataset.h"
#include "core/util/check.h"
#include "core/util/json.h"

namespace fs = std::filesystem;
using namespace plantnerf;

int main(int argc, char** argv) {
  if (argc < 3) {
    std::fprintf(stderr, "usage: bench_pose_accuracy <project> <truth dataset> [--json]\n");
    return 2;
  }
  const fs::path project = argv[1];
  const bool json_out = argc > 3 && std::string(argv[3]) == "--json";
  try {
    LoadDatasetOptions quick;
    quick.check_images_exist = false;
    quick.check_image_size = false;
    const Dataset truth = LoadDataset(argv[2], quick);
    const Dataset posed = LoadDataset(project / "poses" / "transforms.json", quick);
    // Written frame file → index of the source (video) frame.
    std::map<std::string, int> source_index;
    int num_selected = 0;
    const fs::path selection_path = project / "frames" / "selection.json";
    if (fs::exists(selection_path)) {
      const Json selection = ReadJsonFile(selection_path);
      num_selected = static_cast<int>(selection.at("selected").size());
      for (const Json& f : selection.at("frames")) {
        if (f.value("kept", false)) {
          source_index[fs::path(f.at("file").get<std::string>()).stem().string()] =
              f.at("index").get<int>();
        }
      }
    } else {
      for (size_t i = 0; i < truth.frames.size(); ++i) {
        source_index[truth.frames[i].image_path.stem().string()] = static_cast<int>(i);
      }
    }
    std::vector<Eigen::Vector3d> src, dst;
    for (const auto& frame : posed.frames) {
      const auto it = source_index.find(frame.image_path.stem().string());
      if (it == source_index.end() || it->second >= static_cast<int>(truth.frames.size())) {
        throw UserError(frame.image_path.string(), "frame not found in the selection / truth");
      }
      src.push_back(CameraCenterInWorld(frame.cam_from_world));
      dst.push_back(CameraCenterInWorld(truth.frames[it->second].cam_from_world));
    }
    const auto circle = FitCircle3d(truth.CameraCentersInWorld());
    const double radius = circle ? circle->radius : 0.0;
    const auto sim = EstimateSim3Umeyama(src, dst);
    double sum_sq = 0, max_error = 0;
    if (sim) {
      for (size_t i = 0; i < src.size(); ++i) {
        const double e = ((*sim) * src[i] - dst[i]).norm();
        sum_sq += e * e;
        max_error = std::max(max_error, e);
      }
    }
    const double rms = src.empty() ? 0.0 : std::sqrt(sum_sq / src.size());
    Json colmap;
    if (fs::exists(project / "poses" / "pose_summary.json")) {
      colmap = ReadJsonFile(project / "poses" / "pose_summary.json").value("colmap", Json());
    }
    Json out{{"registered", posed.frames.size()},
             {"selected", num_selected},
             {"orbit_radius", radius},
             {"rms_centre_error", rms},
             {"max_centre_error", max_error},
             {"rms_percent_of_radius", radius > 0 ? 100.0 * rms / radius : 0.0},
             {"units", truth.units},
             {"colmap", colmap}};
    if (json_out) {
      std::printf("%s\n", out.dump(2).c_str());
      return 0;
    }
    std::printf("registered %zu of %d selected frames\n", posed.frames.size(), num_selected);
    if (colmap.is_object()) {
      std::printf("COLMAP: matcher %s, extract %.1f s, match %.1f s, map %.1f s, total %.1f s\n",
                  colmap.value("matcher", "").c_str(), colmap.value("extract_seconds", 0.0),
                  colmap.value("match_seconds", 0.0), colmap.value("map_seconds", 0.0),
                  colmap.value("total_seconds", 0.0));
    }
    std::printf("camera centres after Sim3: rms %.3g %s, max %.3g %s (orbit radius %.4g: rms %.2f %%)\n",
                rms, truth.units.c_str(), max_error, truth.units.c_str(), radius,
                radius > 0 ? 100.0 * rms / radius : 0.0);
  } catch (const std::exception& e) {
    std::fprintf(stderr, "error: %s\n", e.what());
    return 1;
  }
  return 0;
}
