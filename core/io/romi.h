// ROMI plant-imager scans (plantdb layout): images/<id>.<ext> and metadata/images/<id>.json with a
// `camera` block (virtual scans) or a `colmap_camera` block (real scans) holding
// {camera_model: {model, width, height, params}, rotmat (3x3), tvec}, rotmat/tvec = COLMAP-style
// cam_from_world. Each view has one json per channel (rgb, masks); the frames are the views of
// one channel (default "rgb").
#pragma once

#include <filesystem>
#include <string>

#include "core/io/dataset.h"

namespace plantnerf {

// True when `dir` looks like a ROMI scan (a metadata/images folder with .json files).
bool IsRomiScanDir(const std::filesystem::path& dir);

// Reads a ROMI scan. Frames are sorted by id; identical cameras are shared. Units are "mm" for
// scans from the physical scanner (scan.toml declares a CNC, or the metadata is a COLMAP result
// of such a scan), else "unknown". Throws UserError naming the json file and the key.
// Does not check image files or compute bounds (LoadDataset does).
Dataset ReadRomiScan(const std::filesystem::path& dir, const std::string& channel = "rgb");

}  // namespace plantnerf
