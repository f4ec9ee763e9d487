// The 3D view: the project's mesh, cameras and guidance are read (or reported missing), and drawn
// offscreen through OSMesa — the mesh covers pixels and its colours follow the chosen uncertainty
// channel, camera frusta and guidance arrows show up (and vanish when switched off), a full UI
// frame shows the scene picture, and a project with missing stages still renders.
#include <gtest/gtest.h>

#include <cstdlib>

#include "core/io/gltf_io.h"
#include "core/io/mesh_io.h"
#include "core/util/file.h"
#include "render/context.h"
#include "render/scene_renderer.h"
#include "tests/testing.h"
#include "tests/ui/fake_project.h"
#include "tests/ui/scene_project.h"
#include "ui/app_state.h"
#include "ui/exports.h"
#include "ui/scene_data.h"
#include "ui/ui_renderer.h"

namespace plantnerf::ui {
namespace {

namespace fs = std::filesystem;

fs::path TempProject(const std::string& name) {
  const fs::path p = fs::temp_directory_path() /
                     ("plantnerf_scene_test_" + name + "_" + std::to_string(::getpid()));
  fs::remove_all(p);
  return p;
}

TEST(SceneData, ReadsMeshCamerasAndGuidance) {
  const fs::path p = TempProject("full");
  testing::WriteSceneProject(p, true, true, true);
  const SceneData s = LoadSceneData(p);
  EXPECT_TRUE(s.has_mesh);
  EXPECT_EQ(s.mesh.NumFaces(), testing::BoxMesh().NumFaces());
  EXPECT_EQ(s.mesh.vertex_normals.size(), s.mesh.NumVertices());  // computed for the PLY
  ASSERT_EQ(s.cameras.size(), 4u);
  EXPECT_TRUE(s.cameras[0].heldout);  // frame 0 of every 8
  EXPECT_FALSE(s.cameras[1].heldout);
  ASSERT_EQ(s.guidance.size(), 4u);
  EXPECT_TRUE(s.guidance[3].film_more);
  EXPECT_NEAR(s.center_in_world.z(), 0.3, 1e-9);
  EXPECT_NEAR(s.scale, std::sqrt(4.0 + 0.25), 1e-6);  // camera distance to the centre
  EXPECT_TRUE(s.missing.empty());
  EXPECT_TRUE(s.errors.empty());
  fs::remove_all(p);
}

// Guidance arrows are coloured by the bins' ranking score (the coverage angle in current
// guidance.json files), not by U_ep: with the two ordered oppositely the colour range is the score's.
TEST(SceneData, GuidanceArrowsFollowTheRankingScore) {
  const fs::path p = TempProject("score");
  testing::WriteSceneProject(p, true, true, true);
  Json g = ReadJsonFile(p / "guidance.json");
  EXPECT_EQ(LoadSceneData(p).guidance_ranking_score, "u_ep");  // an older file: U_ep
  g["ranking_score"] = "coverage_deg";
  for (size_t i = 0; i < g["bins"].size(); ++i) g["bins"][i]["score"] = 40.0 - 10.0 * i;
  WriteJsonFile(p / "guidance.json", g);
  const SceneData s = LoadSceneData(p);
  ASSERT_EQ(s.guidance.size(), 4u);
  EXPECT_EQ(s.guidance_ranking_score, "coverage_deg");
  EXPECT_DOUBLE_EQ(s.guidance[0].score, 40.0);
  EXPECT_DOUBLE_EQ(s.guidance[0].u_ep, 0.001);
  SceneGeometryOptions o;
  o.show_mesh = o.show_cameras = false;
  o.show_guidance = true;
  const SceneGeometry geo = BuildSceneGeometry(s, o);
  EXPECT_DOUBLE_EQ(geo.guidance_min_score, 10.0);
  EXPECT_DOUBLE_EQ(geo.guidance_max_score, 40.0);
  EXPECT_NE(geo.guidance_label.find("coverage"), std::string::npos);
  fs::remove_all(p);
}

TEST(SceneData, MissingAndCorruptPartsAreReportedNotThrown) {
  const fs::path p = TempProject("missing");
  fs::create_directories(p);
  SceneData s = LoadSceneData(p);
  EXPECT_FALSE(s.has_mesh);
  EXPECT_TRUE(s.cameras.empty());
  EXPECT_EQ(s.missing.size(), 3u);
  WriteFileAtomic(p / "guidance.json", "{ not json");
  fs::create_directories(p / "mesh");
  WriteFileAtomic(p / "mesh" / "plant.ply", "ply\nformat nonsense\n");
  s = LoadSceneData(p);
  EXPECT_EQ(s.errors.size(), 2u);
  EXPECT_NE(s.errors[0].find("plant.ply"), std::string::npos) << s.errors[0];
  EXPECT_TRUE(s.guidance.empty());
  // The geometry of an empty scene is empty, not an error.
  const SceneGeometry g = BuildSceneGeometry(s, {});
  EXPECT_EQ(g.mesh.NumVertices() + g.lines.NumVertices() + g.markers.NumVertices(), 0u);
  fs::remove_all(p);
}

TEST(SceneData, ColouringFollowsTheChannel) {
  const TriangleMesh m = testing::BoxMesh();
  std::vector<Eigen::Vector3f> al, ep, col;
  double lo = 0, hi = 0;
  ASSERT_TRUE(MeshVertexColors(m, MeshColoring::kUAl, Colormap::kViridis, &al, &lo, &hi));
  EXPECT_NEAR(hi, 0.01, 1e-3);
  ASSERT_TRUE(MeshVertexColors(m, MeshColoring::kUEp, Colormap::kViridis, &ep, &lo, &hi));
  EXPECT_NEAR(hi, 0.02, 1e-3);
  ASSERT_TRUE(MeshVertexColors(m, MeshColoring::kColor, Colormap::kViridis, &col, &lo, &hi));
  int differ = 0;
  for (size_t i = 0; i < al.size(); ++i) differ += (al[i] - ep[i]).norm() > 0.05f;
  EXPECT_GT(differ, static_cast<int>(al.size()) / 2);
  EXPECT_NEAR(col[0].y(), 0.7f, 1e-3);
  TriangleMesh bare = m;
  bare.vertex_scalars.clear();
  EXPECT_FALSE(MeshVertexColors(bare, MeshColoring::kUEp, Colormap::kViridis, &ep, &lo, &hi));
}

TEST(OrbitCamera, SnapTakesTheCameraPoseAndOrbitKeepsTheTargetDistance) {
  const fs::path p = TempProject("snap");
  testing::WriteSceneProject(p, false, true, false);
  const SceneData s = LoadSceneData(p);
  OrbitCamera o;
  o.Frame(s);
  const double d0 = (o.Eye() - o.target).norm();
  o.Orbit(40, 25);
  EXPECT_NEAR((o.Eye() - o.target).norm(), d0, 1e-9);
  o.SnapTo(s.cameras[2].camera, s.cameras[2].cam_from_world, s.center_in_world);
  const Rigid3 got = o.CamFromWorld();
  EXPECT_LT(RotationAngleBetween(got, s.cameras[2].cam_from_world), 1e-9);
  EXPECT_LT((CameraCenterInWorld(got) - CameraCenterInWorld(s.cameras[2].cam_from_world)).norm(),
            1e-9);
  EXPECT_NEAR(o.Intrinsics(80, 60).fy, 60.0, 1e-9);  // the camera's own field of view
  fs::remove_all(p);
}

TEST(Exports, MeshGuidanceAndMapsAreWrittenOrRefusedWithAClearError) {
  const fs::path p = TempProject("export");
  testing::WriteSceneProject(p, true, true, true);
  const SceneData s = LoadSceneData(p);
  const fs::path out = p / "export";
  const fs::path glb = ExportMesh(s, out, true), ply = ExportMesh(s, out, false);
  const TriangleMesh from_glb = ReadGltf(glb), from_ply = ReadPly(ply);
  EXPECT_EQ(from_glb.NumFaces(), s.mesh.NumFaces());
  EXPECT_EQ(from_ply.NumVertices(), s.mesh.NumVertices());
  ASSERT_TRUE(from_glb.vertex_scalars.count("uncertainty_ep"));
  EXPECT_NEAR(from_ply.vertex_scalars.at("uncertainty_al").back(),
              s.mesh.vertex_scalars.at("uncertainty_al").back(), 1e-6);
  EXPECT_EQ(ReadFileToString(ExportGuidance(p, out)), ReadFileToString(p / "guidance.json"));
  // No mesh, no guidance, no view: refused, naming what is missing; nothing written.
  const fs::path empty = TempProject("export_empty");
  fs::create_directories(empty);
  try {
    ExportMesh(LoadSceneData(empty), empty / "x", true);
    ADD_FAILURE() << "exported a mesh that does not exist";
  } catch (const UserError& e) {
    EXPECT_NE(std::string(e.what()).find("no mesh"), std::string::npos) << e.what();
  }
  EXPECT_THROW(ExportGuidance(empty, empty / "x"), UserError);
  AppState state;
  EXPECT_THROW(ExportMaps(state, ViewImage(), empty / "x"), UserError);
  EXPECT_FALSE(fs::exists(empty / "x"));
  // Maps of the current view: its map files plus the picture as shown.
  testing::WriteFakeProject(p, 0);
  OpenProject(p, &state);
  ASSERT_GE(state.maps.current_view, 0);
  const int n = ExportMaps(state, ComposeViewImage(state), out / "maps");
  EXPECT_GE(n, 6);  // rgb, u_al, u_ep, u_total, depth (+ gt) and the coloured view
  EXPECT_TRUE(
      fs::exists(out / "maps" / (state.maps.views[state.maps.current_view].stem + "_u_total_view.png")));
  fs::remove_all(p);
  fs::remove_all(empty);
}

// Renders the scene's geometry from the framing orbit camera at 160 × 120 through OSMesa.
class ScenePixels : public ::testing::Test {
 protected:
  void SetUp() override {
    project_ = TempProject("pixels");
    testing::WriteSceneProject(project_, true, true, true);
    scene_ = LoadSceneData(project_);
    render::ContextOptions o;
    o.backend = render::Backend::kOsMesa;
    context_ = render::CreateContext(o);
    renderer_ = std::make_unique<render::SceneRenderer>(context_.get());
  }
  void TearDown() override { fs::remove_all(project_); }

  std::vector<uint8_t> Render(const SceneGeometryOptions& options) {
    const SceneGeometry g = BuildSceneGeometry(scene_, options);
    renderer_->Upload(render::SceneSlot::kLitTriangles,
                      {&g.mesh.positions, &g.mesh.normals, &g.mesh.colors, &g.mesh.indices});
    renderer_->Upload(render::SceneSlot::kUnlitTriangles,
                      {&g.markers.positions, nullptr, &g.markers.colors, &g.markers.indices});
    renderer_->Upload(render::SceneSlot::kLines,
                      {&g.lines.positions, nullptr, &g.lines.colors, &g.lines.indices});
    OrbitCamera orbit;
    orbit.Frame(scene_);
    renderer_->Render(orbit.Intrinsics(160, 120), orbit.CamFromWorld(), Eigen::Vector3f::Zero(),
                      scene_.center_in_world, 3.0 * scene_.scale);
    return renderer_->ReadBack();
  }
  static int NonBlack(const std::vector<uint8_t>& rgb) {
    int n = 0;
    for (size_t i = 0; i < rgb.size(); i += 3) n += rgb[i] + rgb[i + 1] + rgb[i + 2] > 30;
    return n;
  }
  static int Differ(const std::vector<uint8_t>& a, const std::vector<uint8_t>& b) {
    int n = 0;
    for (size_t i = 0; i < a.size(); i += 3) {
      n += std::abs(a[i] - b[i]) + std::abs(a[i + 1] - b[i + 1]) + std::abs(a[i + 2] - b[i + 2]) >
           30;
    }
    return n;
  }
  static SceneGeometryOptions Only(bool mesh, bool cameras, bool guidance) {
    SceneGeometryOptions o;
    o.show_mesh = mesh;
    o.show_cameras = cameras;
    o.show_guidance = guidance;
    return o;
  }

  fs::path project_;
  SceneData scene_;
  std::unique_ptr<render::Context> context_;
  std::unique_ptr<render::SceneRenderer> renderer_;
};

TEST_F(ScenePixels, MeshCoversPixelsAndItsColourFollowsTheChannel) {
  SceneGeometryOptions o = Only(true, false, false);
  EXPECT_EQ(NonBlack(Render(Only(false, false, false))), 0);
  o.coloring = MeshColoring::kUAl;
  const auto al = Render(o);
  o.coloring = MeshColoring::kUEp;
  const auto ep = Render(o);
  o.coloring = MeshColoring::kColor;
  const auto col = Render(o);
  EXPECT_GT(NonBlack(al), 300);  // the box covers ~650 of the 160 × 120 pixels
  EXPECT_GT(Differ(al, ep), 200);
  EXPECT_GT(Differ(ep, col), 200);
  // Colour mode: green box (0.2, 0.7, 0.3) shaded — green dominates where it is drawn.
  int green = 0;
  for (size_t i = 0; i < col.size(); i += 3)
    green += col[i + 1] > col[i] + 20 && col[i + 1] > col[i + 2] + 20;
  EXPECT_GT(green, 300);
}

TEST_F(ScenePixels, FrustaAndGuidanceArrowsAreDrawnAndCanBeSwitchedOff) {
  const auto cams = Render(Only(false, true, false));
  const auto arrows = Render(Only(false, false, true));
  const auto none = Render(Only(false, false, false));
  EXPECT_EQ(NonBlack(none), 0);
  EXPECT_GT(NonBlack(cams), 40);
  EXPECT_GT(NonBlack(arrows), 40);
  // Frusta are blue (training) or orange (held-out); arrows are magma (red / pink / yellow).
  int blue = 0, orange = 0;
  for (size_t i = 0; i < cams.size(); i += 3) {
    blue += cams[i + 2] > 150 && cams[i] < 140;
    orange += cams[i] > 150 && cams[i + 2] < 100;
  }
  EXPECT_GT(blue, 20);
  EXPECT_GT(orange, 5);
  int reddish = 0;
  for (size_t i = 0; i < arrows.size(); i += 3) reddish += arrows[i] > arrows[i + 1] + 30;
  EXPECT_GT(reddish, 20);
  // A highlighted camera turns white.
  SceneGeometryOptions o = Only(false, true, false);
  o.highlight_camera = 1;
  const auto hl = Render(o);
  int white = 0;
  for (size_t i = 0; i < hl.size(); i += 3)
    white += hl[i] > 200 && hl[i + 1] > 200 && hl[i + 2] > 200;
  EXPECT_GT(white, 10);
}

// Whole UI frames with the 3D view.
TEST(SceneFrame, FullFrameShowsTheSceneAndSurvivesMissingStages) {
  render::ContextOptions co;
  co.backend = render::Backend::kOsMesa;
  auto context = render::CreateContext(co);
  UiRenderer renderer(context.get());
  UiOptions options;
  const fs::path full = TempProject("frame_full");
  testing::WriteSceneProject(full, true, true, true);
  AppState state;
  OpenProject(full, &state);
  state.view_kind = ViewKind::kScene;
  Rgb8Image frame;
  for (int i = 0; i < 2; ++i) frame = renderer.RenderOffscreen(state, options, 800, 500);
  ASSERT_FALSE(state.scene.rect.empty());
  const ScreenRect& r = state.scene.rect;
  auto count_non_bg = [&](const Rgb8Image& f) {
    int n = 0;
    for (int y = static_cast<int>(r.min_y) + 40; y < static_cast<int>(r.max_y) - 4; y += 2) {
      for (int x = static_cast<int>(r.min_x) + 4; x < static_cast<int>(r.max_x) - 4; x += 2) {
        const Rgb8 c = f.at(x, y);
        // The scene background is (0.1, 0.1, 0.12) → (26, 26, 31).
        n += std::abs(c[0] - 26) + std::abs(c[1] - 26) + std::abs(c[2] - 31) > 40;
      }
    }
    return n;
  };
  EXPECT_GT(count_non_bg(frame), 500);
  EXPECT_TRUE(state.scene.has_colorbar);
  // Another channel changes the picture.
  state.scene.options.coloring = MeshColoring::kUAl;
  ++state.scene.revision;
  const Rgb8Image al = renderer.RenderOffscreen(state, options, 800, 500);
  int differ = 0;
  for (size_t i = 0; i < al.rgb.size(); i += 3) {
    differ += std::abs(al.rgb[i] - frame.rgb[i]) + std::abs(al.rgb[i + 1] - frame.rgb[i + 1]) > 40;
  }
  EXPECT_GT(differ, 200);
  // Missing stages: no mesh, no guidance, no poses, no model — 3D and preview still render.
  const fs::path empty = TempProject("frame_empty");
  fs::create_directories(empty);
  OpenProject(empty, &state);
  for (ViewKind k : {ViewKind::kScene, ViewKind::kPreview}) {
    state.view_kind = k;
    EXPECT_NO_THROW(frame = renderer.RenderOffscreen(state, options, 800, 500));
  }
  EXPECT_FALSE(state.scene.data.missing.empty());
  EXPECT_EQ(state.preview.level, -1);
  fs::remove_all(full);
  fs::remove_all(empty);
}

}  // namespace
}  // namespace plantnerf::ui
