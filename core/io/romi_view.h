// One per-image metadata file of a ROMI plant-imager scan (metadata/images/<id>.json), in either
// of the two layouts the scanner has written, told apart by the file's content:
//
//  * plantdb (2021 on): metadata/images/<id>_<channel>.json with a "channel" key (rgb, or a mask
//    of a virtual scan); the scanner's pose is "approximate_pose" (or "pose") = [x, y, z, pan,
//    tilt], x y z in millimetres, angles in **degrees**; the camera is a "camera" block (virtual
//    scans: exact) or a "colmap_camera" block (real scans: COLMAP's result).
//  * plant-imager 2019–2020: metadata/images/<id>.json, no channel (every image is an rgb
//    view), "pose" = [x, y, z, pan, tilt] with the angles in **radians**, next to a
//    "colmap_camera" block.
//
// A camera block is {camera_model: {model, width, height, params}, rotmat (3×3), tvec}, with
// rotmat / tvec COLMAP-style cam_from_world (x_cam = R x_world + t).
#pragma once

#include <Eigen/Core>

#include <filesystem>
#include <optional>
#include <string>

#include "core/geometry/camera.h"
#include "core/geometry/rigid3.h"
#include "core/util/json.h"

namespace plantnerf {

// The layout of a per-image metadata file.
enum class RomiLayout {
  kPlantDb,     // 2021 on: a "channel" key, scanner angles in degrees
  kImager2019,  // 2019–2020: no channel, "pose" with angles in radians, a "colmap_camera" block
};

// "plantdb" or "plant-imager-2019" (the value `plantnerf info --json` prints as "layout").
std::string RomiLayoutName(RomiLayout layout);

// One line for people: the layout, its file names and its angle unit.
std::string RomiLayoutDescription(RomiLayout layout);

// What a metadata file says before its camera is read: enough to pick the frames of a channel.
struct RomiViewHeader {
  std::string id;                  // the file's stem, e.g. "00012_rgb" or "00012"
  RomiLayout layout = RomiLayout::kPlantDb;
  std::string channel;             // "rgb", "leaf", …; "rgb" for the 2019–2020 layout
  // The scanner's requested pose [x, y, z] in millimetres (CNC frame), when the file has one.
  std::optional<Eigen::Vector3d> scanner_position_mm;
  // The scanner's pan and tilt in radians (converted from degrees for plantdb), when present.
  std::optional<double> scanner_pan_rad, scanner_tilt_rad;
};

// Reads the layout, channel and scanner pose of the metadata `j` read from `path`:
//  * a "channel" string → plantdb;
//  * else a "pose" and no "approximate_pose" → plant-imager 2019–2020;
//  * else plantdb, the channel being the id's suffix after its last '_' ("00012_rgb" → "rgb").
// Throws UserError naming the file, the key and the value: a pose that is not 5 finite numbers;
// in the 2019–2020 layout, a pan beyond ±2π or a tilt beyond ±π/2 (an angle in degrees where
// radians are expected); a file that says neither its channel nor its pose and whose name has
// no channel suffix.
RomiViewHeader ReadRomiViewHeader(const Json& j, const std::filesystem::path& path);

// The camera of one view.
struct RomiViewCamera {
  std::string block;      // "colmap_camera" or "camera"
  Camera camera;          // intrinsics (COLMAP model mapped as in docs/formats.md §1)
  Rigid3 cam_from_world;  // from rotmat / tvec
};

// Reads the camera block of `j` (read from `path`, whose header is `header`): "colmap_camera"
// when present, else "camera" (plantdb only: the 2019–2020 layout has COLMAP's camera only).
// Throws UserError naming the file and the key for a missing block or key, a wrong parameter
// count, a non-orthonormal rotmat or a non-finite value.
RomiViewCamera ReadRomiViewCamera(const Json& j, const std::filesystem::path& path,
                                  const RomiViewHeader& header);

}  // namespace plantnerf
