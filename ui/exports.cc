#include "ui/exports.h"

#include <system_error>

#include "core/io/gltf_io.h"
#include "core/io/mesh_io.h"
#include "core/util/check.h"
#include "core/util/file.h"
#include "ui/ui_renderer.h"

namespace plantnerf::ui {
namespace {

namespace fs = std::filesystem;

void MakeDir(const fs::path& dir) {
  std::error_code ec;
  fs::create_directories(dir, ec);
  if (ec || !fs::is_directory(dir)) {
    throw UserError(dir.string(), "cannot create the export folder", ec.message(),
                    "a writable folder");
  }
}

void CopyAtomic(const fs::path& from, const fs::path& to) {
  WriteFileAtomic(to, ReadFileToString(from));
}

}  // namespace

fs::path ExportMesh(const SceneData& scene, const fs::path& dir, bool glb) {
  if (!scene.has_mesh) {
    throw UserError("export mesh", "the project has no mesh", "", "run plantnerf mesh P first");
  }
  MakeDir(dir);
  const fs::path out = dir / (glb ? "plant.glb" : "plant.ply");
  if (glb) {
    GltfWriteOptions o;
    o.generator = "UA-PlantNeRF viewer";
    WriteGlb(out, scene.mesh, o);
  } else {
    PlyWriteOptions o;
    o.comments.push_back("exported by the UA-PlantNeRF viewer from " + scene.mesh_path.string());
    WritePly(out, scene.mesh, o);
  }
  return out;
}

fs::path ExportGuidance(const fs::path& project, const fs::path& dir) {
  const fs::path src = project / "guidance.json";
  std::error_code ec;
  if (!fs::exists(src, ec)) {
    throw UserError(src.string(), "the project has no guidance", "", "run plantnerf guide P first");
  }
  MakeDir(dir);
  CopyAtomic(src, dir / "guidance.json");
  if (fs::exists(project / "guidance.png", ec))
    CopyAtomic(project / "guidance.png", dir / "guidance.png");
  return dir / "guidance.json";
}

int ExportMaps(const AppState& state, const ViewImage& view, const fs::path& dir) {
  if (state.maps.current_view < 0 || state.maps.current_view >= static_cast<int>(state.maps.views.size())) {
    throw UserError("export maps", "no view is loaded", "", "a project with maps/");
  }
  MakeDir(dir);
  const std::string stem = state.maps.views[state.maps.current_view].stem;
  int written = 0;
  std::error_code ec;
  for (const auto& entry : fs::directory_iterator(state.project.root / "maps", ec)) {
    const std::string name = entry.path().filename().string();
    if (name.rfind(stem + "_", 0) != 0) continue;
    CopyAtomic(entry.path(), dir / name);
    ++written;
  }
  if (!view.image.rgb.empty()) {
    SaveRgb8Png(dir / (stem + "_" + DisplayModeName(state.mode) + "_view.png"), view.image);
    ++written;
  }
  return written;
}

}  // namespace plantnerf::ui
