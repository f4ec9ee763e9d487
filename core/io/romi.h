// ROMI plant-imager scans: images/<id>.<ext> and one metadata/images/<id>.json per image, in
// either of the scanner's two layouts (core/io/romi_view.h): plantdb (2021 on, one json per view
// and channel, `camera` or `colmap_camera` block) or plant-imager 2019-2020 (no channel, `pose`
// in radians beside a `colmap_camera` block). The layout is told from the files' content. The
// frames are the views of one channel (default "rgb").
#pragma once

#include <filesystem>
#include <string>

#include "core/io/dataset.h"

namespace plantnerf {

// True when `dir` looks like a ROMI scan (a metadata/images folder with .json files).
bool IsRomiScanDir(const std::filesystem::path& dir);

// Reads a ROMI scan. Frames are sorted by id; identical cameras are shared. Sets layout,
// layout_note, pose_source (camera blocks used; how far the camera centres are from the
// scanner's requested positions), units and units_source: "mm" when scan.toml declares a CNC or
// a 2019-2020 scan's cameras sit at its CNC positions, "unknown" for virtual scans or when the
// cameras are not in the scanner's frame; bounds (and bounds_source) from metadata/images.json.
// Each frame's mask_path: the file of a files.json fileset whose id names masks ("Masks…",
// "*_mask*", stored in <scan>/<fileset id>/), else the virtual scanner's `background` channel of
// the same shot (mask_marks_background set), else none.
// Throws UserError naming the json file, the key and the value: a scan that mixes the layouts,
// an angle in degrees where the layout expects radians, a missing camera block or key.
// Does not check image files (LoadDataset does).
Dataset ReadRomiScan(const std::filesystem::path& dir, const std::string& channel = "rgb");

}  // namespace plantnerf
