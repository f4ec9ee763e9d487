// A tiny project for the 3D-view tests: a box mesh with per-vertex U_al (rising with x) and U_ep
// (rising with z) scalars, four posed cameras on a ring (transforms.json, no images needed) and
// a guidance.json with four bins. Each part can be left out (a project with missing stages).
#pragma once

#include <Eigen/Core>
#include <cmath>
#include <filesystem>
#include <numbers>

#include "core/geometry/triangle_mesh.h"
#include "core/io/mesh_io.h"
#include "core/util/json.h"

namespace plantnerf::ui::testing {

// A closed box [-0.3, 0.3]^2 × [0, 0.6] subdivided into n×n quads per side.
inline TriangleMesh BoxMesh(int n = 6) {
  TriangleMesh m;
  auto add_face = [&](const Eigen::Vector3f& o, const Eigen::Vector3f& u,
                      const Eigen::Vector3f& v) {
    const int base = static_cast<int>(m.vertices.size());
    for (int j = 0; j <= n; ++j) {
      for (int i = 0; i <= n; ++i)
        m.vertices.push_back(o + u * (float(i) / n) + v * (float(j) / n));
    }
    for (int j = 0; j < n; ++j) {
      for (int i = 0; i < n; ++i) {
        const int a = base + j * (n + 1) + i;
        m.faces.emplace_back(a, a + 1, a + n + 2);
        m.faces.emplace_back(a, a + n + 2, a + n + 1);
      }
    }
  };
  const float s = 0.6f;
  const Eigen::Vector3f c(-0.3f, -0.3f, 0.0f);
  const Eigen::Vector3f x(s, 0, 0), y(0, s, 0), z(0, 0, s);
  add_face(c, x, y);
  add_face(c + z, x, y);
  add_face(c, x, z);
  add_face(c + y, x, z);
  add_face(c, y, z);
  add_face(c + x, y, z);
  std::vector<float> al, ep;
  for (const auto& p : m.vertices) {
    al.push_back(0.01f * (p.x() + 0.3f) / s);
    ep.push_back(0.02f * p.z() / s);
    m.vertex_colors.push_back(Eigen::Vector3f(0.2f, 0.7f, 0.3f));
  }
  m.vertex_scalars["uncertainty_al"] = al;
  m.vertex_scalars["uncertainty_ep"] = ep;
  return m;
}

// Camera i of 4 on a ring of radius 2 at height 0.8 around (0, 0, 0.3), looking at it:
// transform_matrix = world_from_cam in OpenGL axes.
inline Json RingFrame(int i) {
  const double a = 2.0 * std::numbers::pi * i / 4.0;
  const Eigen::Vector3d eye(2.0 * std::cos(a), 2.0 * std::sin(a), 0.8), target(0, 0, 0.3);
  const Eigen::Vector3d back = (eye - target).normalized();  // OpenGL +z
  const Eigen::Vector3d right = Eigen::Vector3d::UnitZ().cross(back).normalized();
  const Eigen::Vector3d up = back.cross(right);
  Json m = Json::array();
  for (int r = 0; r < 3; ++r) m.push_back(Json::array({right[r], up[r], back[r], eye[r]}));
  m.push_back(Json::array({0.0, 0.0, 0.0, 1.0}));
  return Json{{"file_path", "images/" + std::to_string(i) + ".png"}, {"transform_matrix", m}};
}

// Writes the parts asked for under `project`.
inline void WriteSceneProject(const std::filesystem::path& project, bool mesh, bool cameras,
                              bool guidance) {
  namespace fs = std::filesystem;
  fs::create_directories(project);
  if (mesh) {
    fs::create_directories(project / "mesh");
    WritePly(project / "mesh" / "plant.ply", BoxMesh());
  }
  if (cameras) {
    fs::create_directories(project / "poses");
    Json frames = Json::array();
    for (int i = 0; i < 4; ++i) frames.push_back(RingFrame(i));
    WriteJsonFile(project / "poses" / "transforms.json", Json{{"fl_x", 60.0},
                                                              {"fl_y", 60.0},
                                                              {"cx", 40.0},
                                                              {"cy", 30.0},
                                                              {"w", 80},
                                                              {"h", 60},
                                                              {"frames", frames}});
  }
  if (guidance) {
    Json bins = Json::array();
    for (int i = 0; i < 4; ++i) {
      const double a = 2.0 * std::numbers::pi * (i + 0.5) / 4.0;
      const Eigen::Vector3d c(1.8 * std::cos(a), 1.8 * std::sin(a), 0.3);
      bins.push_back(
          Json{{"camera_center_in_world", {c.x(), c.y(), c.z()}},
               {"cam_from_world",
                {{"rotation_wxyz", {1.0, 0.0, 0.0, 0.0}}, {"translation", {0.0, 0.0, 0.0}}}},
               {"u_ep", 0.001 * (i + 1)},
               {"u_al", 0.002},
               {"rank", 4 - i},
               {"film_more", i == 3},
               {"advice", i == 3 ? "film more views from here" : "ok"}});
    }
    WriteJsonFile(project / "guidance.json", Json{{"plant_center_in_world", {0.0, 0.0, 0.3}},
                                                  {"up_in_world", {0.0, 0.0, 1.0}},
                                                  {"bins", bins}});
  }
}

}  // namespace plantnerf::ui::testing
