// The viewer's export buttons: the mesh as glb or PLY (with its U_al / U_ep vertex scalars), the
// guidance file, and the current view's maps (every <stem>_*.tiff/png of maps/ plus the picture
// as shown, coloured). Every file is written atomically; errors are UserErrors naming the file.
#pragma once

#include <filesystem>
#include <string>

#include "ui/app_state.h"
#include "ui/scene_data.h"
#include "ui/view_image.h"

namespace plantnerf::ui {

// Writes scene.mesh to <dir>/plant.glb (glb = true) or <dir>/plant.ply, creating `dir`. Returns
// the path. Throws UserError when there is no mesh or the file cannot be written.
std::filesystem::path ExportMesh(const SceneData& scene, const std::filesystem::path& dir,
                                 bool glb);
// Copies <project>/guidance.json to <dir>/guidance.json (and guidance.png when present).
// Returns the path of the json. Throws UserError when the project has no guidance.
std::filesystem::path ExportGuidance(const std::filesystem::path& project,
                                     const std::filesystem::path& dir);
// Copies the current view's map files to `dir` and writes the picture as shown to
// <dir>/<stem>_<mode>_view.png. Returns the number of files written. Throws UserError when no
// view is loaded.
int ExportMaps(const AppState& state, const ViewImage& view, const std::filesystem::path& dir);

}  // namespace plantnerf::ui
