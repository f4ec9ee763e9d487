// The one internal dataset type every reader produces and every stage consumes: cameras
// (intrinsics), frames (an image and its cam_from_world pose in OpenCV camera axes), optional
// SfM points and the scene bounds. See docs/formats.md for the conventions and each reader's rules.
#pragma once

#include <Eigen/Core>

#include <filesystem>
#include <string>
#include <vector>

#include "core/geometry/aabb.h"
#include "core/geometry/camera.h"
#include "core/geometry/rigid3.h"

namespace plantnerf {

// One posed image.
struct DatasetFrame {
  std::string name;                   // identifier: transforms.json file_path, COLMAP image name,
                                      // ROMI file id ("00012_rgb")
  std::filesystem::path image_path;   // absolute or relative to the working directory
  int camera_index = 0;               // index into Dataset::cameras
  Rigid3 cam_from_world;              // x_in_cam = cam_from_world * x_in_world (OpenCV axes)
  // The frame's plant mask as the source gave it (a `masks/` file, nerfstudio `mask_path`, a ROMI
  // mask fileset); empty: none given. Read with core/io/mask_io.h (non-zero = plant).
  std::filesystem::path mask_path;
  // True when mask_path marks the background instead (non-zero = not plant), as ROMI's virtual
  // scanner's `background` channel does (false).
  bool mask_marks_background = false;
};

struct Dataset {
  std::vector<Camera> cameras;
  std::vector<DatasetFrame> frames;
  std::vector<Eigen::Vector3d> points_in_world;  // SfM points (COLMAP points3D), may be empty
  AlignedBox bounds;            // scene bounds in world units (ComputeSceneBounds)
  std::string source_format;    // "transforms.json" | "colmap" | "romi" | "" (built in memory)
  std::string convention;       // how the source stored poses, e.g. "world_from_cam, OpenGL axes"
  std::string units;            // "mm", "m" or "unknown"
  // What the reader learnt about where the data came from, for people (`plantnerf info`); each
  // is "" when the format does not say.
  std::string layout;           // the format's variant: ROMI "plantdb" or "plant-imager-2019"
  std::string layout_note;      // that variant in words (file names, angle units)
  std::string pose_source;      // how the poses were obtained, e.g. "COLMAP (colmap_camera) …"
  std::string units_source;     // why `units` is what it is, e.g. "scan.toml declares a CNC"
  std::string bounds_source;    // where `bounds` came from (LoadDataset sets it when it computes them)
  std::filesystem::path root;   // the folder the dataset was read from
  double aabb_scale = 0;        // transforms.json "aabb_scale" (0 = absent); kept for round trips

  // The camera of frame i.
  const Camera& camera(size_t frame_index) const { return cameras.at(frames.at(frame_index).camera_index); }
  // Camera centres in world coordinates, one per frame.
  std::vector<Eigen::Vector3d> CameraCentersInWorld() const;
};

// Options of LoadDataset / CheckDataset. Every field has its default in the comment.
struct LoadDatasetOptions {
  bool check_images_exist = true;   // every frame's image file must exist (true)
  bool check_image_size = true;     // the first frame's image size must match its camera (true)
  bool check_all_image_sizes = false;  // check every frame's image size, not only the first (false)
  // COLMAP only: the folder image names are relative to. Empty (default): look for `images/`
  // next to the model (<root>/images for <root>/sparse/0 or <root>/sparse), else the model folder.
  std::filesystem::path image_dir;
  std::string romi_channel = "rgb";  // ROMI only: which channel's images are the frames ("rgb")
  // Scene bounds from SfM points: drop this fraction of points at each end of each axis (0.01),
  // then grow the box by bounds_margin × its size on each side (0.05).
  double bounds_trim_fraction = 0.01;
  double bounds_margin = 0.05;

  bool IsValid(std::string* error = nullptr) const;
};

// Reads a dataset and detects its layout from `path_or_file`:
//  * a transforms.json file, or a folder containing transforms.json;
//  * a COLMAP sparse model folder (cameras, images, points3D as .bin or .txt), or a folder with
//    sparse/0/ or sparse/ below it (text or binary; binary is preferred when both exist);
//  * a ROMI scan folder (metadata/images/*.json with a `camera` or `colmap_camera` block).
// Validates it with CheckDataset and computes `bounds`. Throws UserError naming the file and the
// problem for anything malformed (nothing is written).
Dataset LoadDataset(const std::filesystem::path& path_or_file, const LoadDatasetOptions& options = {});

// Which reader LoadDataset would use: "transforms.json", "colmap", "romi", or "" when the layout
// is not recognised. `resolved` (if not null) receives the file or folder the reader would open.
std::string DetectDatasetFormat(const std::filesystem::path& path_or_file,
                                std::filesystem::path* resolved = nullptr);

// Validates a dataset: ≥ 1 frame; every camera IsValid; camera indices in range; unit, finite
// rotations and finite translations; unique frame names; image files exist and sizes match the
// camera (per options). Throws UserError naming `where` (the dataset file) and the frame.
void CheckDataset(const Dataset& dataset, const LoadDatasetOptions& options = {},
                  const std::string& where = "");

// Scene bounds: from points_in_world when there are ≥ 8 (trimmed percentiles + margin, see
// options), else from the cameras: the look-at point c (ClosestPointToLines of the optical axes)
// and the mean camera distance d to it, a cube centred at c with half-size
// d · max(tan(fov_x/2), tan(fov_y/2)) (what a camera sees at the look-at distance), capped at d.
// When the optical axes are near parallel (forward-facing captures) the box spans the camera
// centres pushed forward along the mean viewing direction (documented in docs/formats.md).
AlignedBox ComputeSceneBounds(const Dataset& dataset, const LoadDatasetOptions& options = {});

// Where the cameras look: the point nearest to all optical axes, and how far the cameras are.
struct LookAtSummary {
  bool ok = false;                       // false when the axes are near parallel or < 2 frames
  Eigen::Vector3d point = Eigen::Vector3d::Zero();  // look-at point in world units
  double mean_distance = 0;              // mean camera-centre distance to `point`
  double rms_axis_distance = 0;          // rms distance of the optical axes to `point`
  double max_axis_distance = 0;          // max distance of an optical axis to `point`
};
LookAtSummary ComputeLookAt(const Dataset& dataset);

}  // namespace plantnerf
