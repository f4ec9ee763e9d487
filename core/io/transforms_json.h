// instant-ngp / nerfstudio transforms.json: shared intrinsics (fl_x fl_y cx cy w h k1 k2 p1 p2,
// camera_angle_x/y as a focal fallback), optional per-frame intrinsics, per-frame
// `transform_matrix` = world_from_cam in OpenGL camera axes (x right, y up, looking along −z).
// We convert to cam_from_world in OpenCV axes (x right, y down, z forward): flip the camera's y
// and z axes. See docs/formats.md for every rule.
#pragma once

#include <filesystem>

#include "core/io/dataset.h"
#include "core/util/json.h"

namespace plantnerf {

// Reads a transforms.json file. Image paths are resolved relative to the file's folder; a
// file_path without an extension gets the first of .png .jpg .jpeg that exists. When w/h are
// absent the first image's size is read. Throws UserError naming the file and the key.
// Does not check image files or compute bounds (LoadDataset does).
Dataset ReadTransformsJson(const std::filesystem::path& file);

// The JSON LoadDataset would write for `dataset` (see WriteTransformsJson).
Json TransformsJsonFromDataset(const Dataset& dataset, const std::filesystem::path& json_dir);

// Writes `dataset` as transforms.json, atomically. With one camera the intrinsics are top-level,
// else each frame carries its own. file_path = image path relative to the file's folder.
// Non-empty bounds are written as "scene_bounds": {"min": [...], "max": [...]} (a plantnerf
// extension that ReadTransformsJson reads back, so SfM-derived bounds survive the conversion).
// Numbers are written in shortest round-trip form; reading back gives the same dataset.
void WriteTransformsJson(const Dataset& dataset, const std::filesystem::path& file);

// OpenGL camera axes ↔ OpenCV camera axes: diag(1, −1, −1) (its own inverse).
// world_from_cam_opencv = world_from_cam_opengl * OpenGlFromOpenCv().
Eigen::Matrix4d OpenGlFromOpenCv();

}  // namespace plantnerf
