#include "ui/scene_data.h"

#include <fmt/format.h>

#include <Eigen/Geometry>
#include <algorithm>
#include <cmath>
#include <exception>
#include <numbers>

#include "core/io/gltf_io.h"
#include "core/io/mesh_io.h"
#include "core/io/transforms_json.h"
#include "core/project/project_files.h"
#include "core/util/json.h"

namespace plantnerf::ui {
namespace {

namespace fs = std::filesystem;

constexpr double kDegToRad = std::numbers::pi / 180.0;

Eigen::Vector3d Vec3(const Json& j) {
  if (!j.is_array() || j.size() != 3) throw UserError("guidance.json", "not a 3-vector", j.dump());
  return {j[0].get<double>(), j[1].get<double>(), j[2].get<double>()};
}

void ComputeNormals(TriangleMesh* mesh) {
  mesh->vertex_normals.assign(mesh->NumVertices(), Eigen::Vector3f::Zero());
  for (const auto& f : mesh->faces) {
    const Eigen::Vector3f n = (mesh->vertices[f[1]] - mesh->vertices[f[0]])
                                  .cross(mesh->vertices[f[2]] - mesh->vertices[f[0]]);
    for (int k = 0; k < 3; ++k) mesh->vertex_normals[f[k]] += n;
  }
  for (auto& n : mesh->vertex_normals) {
    const float len = n.norm();
    n = len > 0 ? Eigen::Vector3f(n / len) : Eigen::Vector3f::UnitZ();
  }
}

Eigen::Vector3f ToColor(Rgb8 c) { return Eigen::Vector3f(c[0], c[1], c[2]) / 255.0f; }

// Frustum of `camera` at `cam_from_world`, `depth` deep, as 8 line segments.
void AddFrustum(const Camera& camera, const Rigid3& cam_from_world, float depth,
                const Eigen::Vector3f& color, GeometryBuffers* lines) {
  const Rigid3 world_from_cam = cam_from_world.Inverse();
  const Eigen::Vector3f eye = (world_from_cam * Eigen::Vector3d::Zero()).cast<float>();
  const double w = camera.width > 0 ? camera.width : 1.0,
               h = camera.height > 0 ? camera.height : 1.0;
  const double fx = camera.fx > 0 ? camera.fx : w, fy = camera.fy > 0 ? camera.fy : w;
  const double cx = camera.fx > 0 ? camera.cx : 0.5 * w, cy = camera.fy > 0 ? camera.cy : 0.5 * h;
  const double corners[4][2] = {{0, 0}, {w, 0}, {w, h}, {0, h}};
  uint32_t c[4];
  const uint32_t e = lines->Add(eye, color);
  for (int k = 0; k < 4; ++k) {
    const Eigen::Vector3d in_cam((corners[k][0] - cx) / fx * depth,
                                 (corners[k][1] - cy) / fy * depth, depth);
    c[k] = lines->Add((world_from_cam * in_cam).cast<float>(), color);
  }
  for (int k = 0; k < 4; ++k) {
    lines->indices.insert(lines->indices.end(), {e, c[k], c[k], c[(k + 1) % 4]});
  }
  // A tick on the top edge so up and down are told apart.
  const Eigen::Vector3d top_mid(((corners[0][0] + corners[1][0]) / 2 - cx) / fx * depth,
                                (0 - cy) / fy * depth - 0.25 * depth, depth);
  const uint32_t t = lines->Add((world_from_cam * top_mid).cast<float>(), color);
  lines->indices.insert(lines->indices.end(), {c[0], t, t, c[1]});
}

}  // namespace

std::string MeshColoringName(MeshColoring coloring) {
  switch (coloring) {
    case MeshColoring::kUAl:
      return "al";
    case MeshColoring::kUEp:
      return "ep";
    case MeshColoring::kUTotal:
      return "total";
    case MeshColoring::kColor:
      return "color";
  }
  return "?";
}

std::string MeshColoringLabel(MeshColoring coloring) {
  switch (coloring) {
    case MeshColoring::kUAl:
      return "U_al (aleatoric)";
    case MeshColoring::kUEp:
      return "U_ep (epistemic)";
    case MeshColoring::kUTotal:
      return "U_total";
    case MeshColoring::kColor:
      return "colour";
  }
  return "?";
}

bool MeshColoringFromName(const std::string& name, MeshColoring* coloring) {
  for (int i = 0; i < kNumMeshColorings; ++i) {
    if (MeshColoringName(static_cast<MeshColoring>(i)) == name) {
      *coloring = static_cast<MeshColoring>(i);
      return true;
    }
  }
  return false;
}

uint32_t GeometryBuffers::Add(const Eigen::Vector3f& p, const Eigen::Vector3f& color,
                              const Eigen::Vector3f* normal) {
  const uint32_t index = static_cast<uint32_t>(NumVertices());
  positions.insert(positions.end(), {p.x(), p.y(), p.z()});
  colors.insert(colors.end(), {color.x(), color.y(), color.z()});
  if (normal) normals.insert(normals.end(), {normal->x(), normal->y(), normal->z()});
  return index;
}

SceneData LoadSceneData(const fs::path& project, int holdout_every) {
  SceneData scene;
  std::error_code ec;
  // Held-out split of the trained model when it says so.
  {
    try {
      const auto j = project::TryReadModelConfig(project::ProjectLayout(project));
      if (j && j->contains("data") && (*j)["data"].contains("holdout_every")) {
        holdout_every = (*j)["data"]["holdout_every"].get<int>();
      }
    } catch (const std::exception&) {
      // The 2D view reports an unreadable config; the default split is fine for drawing.
    }
  }
  // Mesh: glb first (it carries the scalars exactly), else PLY.
  for (const char* name : {"plant.glb", "plant.ply"}) {
    const fs::path path = project / "mesh" / name;
    if (!fs::exists(path, ec)) continue;
    try {
      scene.mesh = path.extension() == ".glb" ? ReadGltf(path) : ReadPly(path);
      if (scene.mesh.vertex_normals.size() != scene.mesh.NumVertices()) ComputeNormals(&scene.mesh);
      scene.has_mesh = true;
      scene.mesh_path = path;
      break;
    } catch (const std::exception& e) {
      scene.errors.push_back(e.what());
    }
  }
  if (!scene.has_mesh) scene.missing.push_back("no mesh (run plantnerf mesh P)");
  // Cameras.
  const fs::path transforms = project / "poses" / "transforms.json";
  if (fs::exists(transforms, ec)) {
    try {
      const Dataset d = ReadTransformsJson(transforms);
      for (size_t i = 0; i < d.frames.size(); ++i) {
        SceneCamera c;
        c.name = d.frames[i].name;
        c.camera = d.camera(i);
        c.cam_from_world = d.frames[i].cam_from_world;
        c.heldout = holdout_every > 0 && d.frames.size() > 1 && i % holdout_every == 0;
        scene.cameras.push_back(std::move(c));
      }
    } catch (const std::exception& e) {
      scene.errors.push_back(e.what());
    }
  } else {
    scene.missing.push_back("no cameras (run plantnerf pose P)");
  }
  // Guidance.
  const fs::path guidance = project / "guidance.json";
  bool have_center = false, have_up = false;
  if (fs::exists(guidance, ec)) {
    try {
      const Json j = ReadJsonFile(guidance);
      scene.guidance_ranking_score = j.value("ranking_score", std::string("u_ep"));
      if (j.contains("plant_center_in_world")) {
        scene.center_in_world = Vec3(j["plant_center_in_world"]);
        have_center = true;
      }
      if (j.contains("up_in_world")) {
        scene.up_in_world = Vec3(j["up_in_world"]).normalized();
        have_up = scene.up_in_world.allFinite();
      }
      for (const Json& b : j.at("bins")) {
        GuidanceMarker m;
        m.camera_center_in_world = Vec3(b.at("camera_center_in_world"));
        const Json& pose = b.at("cam_from_world");
        const Json& q = pose.at("rotation_wxyz");
        m.cam_from_world = Rigid3(Eigen::Quaterniond(q[0].get<double>(), q[1].get<double>(),
                                                     q[2].get<double>(), q[3].get<double>()),
                                  Vec3(pose.at("translation")));
        m.u_ep = b.value("u_ep", 0.0);
        m.u_al = b.value("u_al", 0.0);
        m.score = b.value("score", m.u_ep);
        m.rank = b.value("rank", 0);
        m.film_more = b.value("film_more", false);
        m.advice = b.value("advice", std::string());
        scene.guidance.push_back(std::move(m));
      }
    } catch (const std::exception& e) {
      scene.guidance.clear();
      scene.errors.push_back(fmt::format("{}: {}", guidance.string(), e.what()));
    }
  } else {
    scene.missing.push_back("no guidance (run plantnerf guide P)");
  }
  // Centre: guidance's plant centre, else the mesh's bounding-box centre, else the point nearest
  // to every camera's optical axis (a plant video circles the plant), else the origin.
  if (!have_center && scene.has_mesh && scene.mesh.NumVertices() > 0) {
    Eigen::AlignedBox3f box;
    for (const auto& v : scene.mesh.vertices) box.extend(v);
    scene.center_in_world = box.center().cast<double>();
    have_center = true;
  }
  if (!have_center && scene.cameras.size() >= 2) {
    Eigen::Matrix3d a = Eigen::Matrix3d::Zero();
    Eigen::Vector3d b = Eigen::Vector3d::Zero();
    for (const auto& c : scene.cameras) {
      const Eigen::Vector3d o = CameraCenterInWorld(c.cam_from_world);
      const Eigen::Vector3d d = ViewingDirectionInWorld(c.cam_from_world);
      const Eigen::Matrix3d p = Eigen::Matrix3d::Identity() - d * d.transpose();
      a += p;
      b += p * o;
    }
    const Eigen::Vector3d x = a.ldlt().solve(b);
    if (x.allFinite()) scene.center_in_world = x;
  }
  // Up: guidance's, else the mean of the cameras' up directions (−y in OpenCV axes).
  if (!have_up && !scene.cameras.empty()) {
    Eigen::Vector3d up = Eigen::Vector3d::Zero();
    for (const auto& c : scene.cameras) {
      up += c.cam_from_world.rotation.conjugate() * Eigen::Vector3d(0, -1, 0);
    }
    if (up.norm() > 1e-9) scene.up_in_world = up.normalized();
  }
  // Scale: mean camera distance, else the mesh size.
  double sum = 0.0;
  for (const auto& c : scene.cameras) {
    sum += (CameraCenterInWorld(c.cam_from_world) - scene.center_in_world).norm();
  }
  if (!scene.cameras.empty() && sum > 0) {
    scene.scale = sum / scene.cameras.size();
  } else if (scene.has_mesh && scene.mesh.NumVertices() > 0) {
    Eigen::AlignedBox3f box;
    for (const auto& v : scene.mesh.vertices) box.extend(v);
    scene.scale = std::max(1e-6f, box.diagonal().norm());
  }
  return scene;
}

bool SceneGeometryOptions::IsValid(std::string* error) const {
  if (!(frustum_scale > 0.0f)) {
    if (error) *error = fmt::format("frustum_scale must be > 0, got {}", frustum_scale);
    return false;
  }
  return true;
}

bool MeshVertexColors(const TriangleMesh& mesh, MeshColoring coloring, Colormap colormap,
                      std::vector<Eigen::Vector3f>* colors, double* min_value, double* max_value) {
  const size_t n = mesh.NumVertices();
  colors->assign(n, Eigen::Vector3f::Constant(0.6f));
  *min_value = 0.0;
  *max_value = 1.0;
  if (coloring == MeshColoring::kColor) {
    if (mesh.vertex_colors.size() == n) *colors = mesh.vertex_colors;
    return mesh.vertex_colors.size() == n;
  }
  const auto al = mesh.vertex_scalars.find("uncertainty_al");
  const auto ep = mesh.vertex_scalars.find("uncertainty_ep");
  const bool has_al = al != mesh.vertex_scalars.end() && al->second.size() == n;
  const bool has_ep = ep != mesh.vertex_scalars.end() && ep->second.size() == n;
  std::vector<float> values(n);
  for (size_t i = 0; i < n; ++i) {
    switch (coloring) {
      case MeshColoring::kUAl:
        if (!has_al) return false;
        values[i] = al->second[i];
        break;
      case MeshColoring::kUEp:
        if (!has_ep) return false;
        values[i] = ep->second[i];
        break;
      default:
        if (!has_al || !has_ep) return false;
        values[i] = al->second[i] + ep->second[i];
        break;
    }
  }
  HeatmapOptions h;
  h.colormap = colormap;
  const HeatmapRange range = ResolveHeatmapRange(values, h);
  *min_value = range.min_value;
  *max_value = range.max_value;
  const double span = std::max(1e-30, range.max_value - range.min_value);
  for (size_t i = 0; i < n; ++i) {
    (*colors)[i] = ToColor(ColormapColor(colormap, (values[i] - range.min_value) / span));
  }
  return true;
}

SceneGeometry BuildSceneGeometry(const SceneData& scene, const SceneGeometryOptions& options) {
  std::string error;
  if (!options.IsValid(&error)) throw UserError("SceneGeometryOptions", error);
  SceneGeometry g;
  if (options.show_mesh && scene.has_mesh) {
    std::vector<Eigen::Vector3f> colors;
    g.has_colorbar = MeshVertexColors(scene.mesh, options.coloring, options.colormap, &colors,
                                      &g.min_value, &g.max_value) &&
                     options.coloring != MeshColoring::kColor;
    g.label = MeshColoringLabel(options.coloring);
    for (size_t v = 0; v < scene.mesh.NumVertices(); ++v) {
      g.mesh.Add(scene.mesh.vertices[v], colors[v], &scene.mesh.vertex_normals[v]);
    }
    for (const auto& f : scene.mesh.faces) {
      g.mesh.indices.insert(
          g.mesh.indices.end(),
          {static_cast<uint32_t>(f[0]), static_cast<uint32_t>(f[1]), static_cast<uint32_t>(f[2])});
    }
  }
  const float depth = options.frustum_scale * static_cast<float>(scene.scale);
  if (options.show_cameras) {
    for (size_t i = 0; i < scene.cameras.size(); ++i) {
      const SceneCamera& c = scene.cameras[i];
      const Eigen::Vector3f color = static_cast<int>(i) == options.highlight_camera
                                        ? Eigen::Vector3f(1.0f, 1.0f, 1.0f)
                                    : c.heldout ? Eigen::Vector3f(1.0f, 0.62f, 0.15f)
                                                : Eigen::Vector3f(0.3f, 0.65f, 1.0f);
      AddFrustum(c.camera, c.cam_from_world, depth, color, &g.lines);
    }
  }
  if (options.show_guidance && !scene.guidance.empty()) {
    double lo = scene.guidance[0].score, hi = lo;
    for (const auto& m : scene.guidance) {
      lo = std::min(lo, m.score);
      hi = std::max(hi, m.score);
    }
    g.guidance_min_score = lo;
    g.guidance_max_score = hi;
    g.guidance_label = scene.guidance_ranking_score == "coverage_deg" ? "guidance: coverage angle (deg)"
                                                                      : "guidance U_ep";
    const Eigen::Vector3d up = scene.up_in_world;
    for (const auto& m : scene.guidance) {
      const double t = hi > lo ? (m.score - lo) / (hi - lo) : 1.0;
      // magma's dark end vanishes on a dark background: use its upper 80 %.
      const Eigen::Vector3f color = ToColor(ColormapColor(Colormap::kMagma, 0.2 + 0.8 * t));
      const Eigen::Vector3d from = m.camera_center_in_world;
      Eigen::Vector3d dir = scene.center_in_world - from;
      const double len = dir.norm();
      if (!(len > 0)) continue;
      dir /= len;
      const double shaft = 0.2 * len * (0.5 + 0.5 * t);  // higher score: longer arrow
      const Eigen::Vector3d tip = from + shaft * dir;
      const uint32_t a = g.lines.Add(from.cast<float>(), color);
      const uint32_t b = g.lines.Add(tip.cast<float>(), color);
      g.lines.indices.insert(g.lines.indices.end(), {a, b});
      // Arrow head: a four-sided cone at the tip.
      Eigen::Vector3d side = dir.cross(up);
      if (side.norm() < 1e-6) side = dir.unitOrthogonal();
      side.normalize();
      const Eigen::Vector3d side2 = dir.cross(side).normalized();
      const double head = 0.05 * len, radius = 0.02 * len;
      const Eigen::Vector3d apex = tip + head * dir;
      const uint32_t ia = g.markers.Add(apex.cast<float>(), color);
      uint32_t ring[4];
      for (int k = 0; k < 4; ++k) {
        const double ang = k * std::numbers::pi / 2;
        ring[k] = g.markers.Add(
            (tip + radius * (std::cos(ang) * side + std::sin(ang) * side2)).cast<float>(), color);
      }
      for (int k = 0; k < 4; ++k) {
        g.markers.indices.insert(g.markers.indices.end(), {ia, ring[k], ring[(k + 1) % 4]});
      }
      g.markers.indices.insert(g.markers.indices.end(),
                               {ring[0], ring[1], ring[2], ring[0], ring[2], ring[3]});
      if (m.film_more) {
        Camera c = Camera::Pinhole(32, 32, 34.0, 34.0, 16.0, 16.0);
        AddFrustum(c, m.cam_from_world, depth, color, &g.lines);
      }
    }
  }
  return g;
}

void OrbitCamera::Frame(const SceneData& scene) {
  target = scene.center_in_world;
  up_in_world = scene.up_in_world.normalized();
  distance = 2.0 * scene.scale;
  fov_y_deg = 45.0;
  snapped_camera = -1;
  // Start looking horizontally along an axis perpendicular to up, then tilt down by 30°.
  Eigen::Vector3d forward = up_in_world.unitOrthogonal();
  Eigen::Vector3d right = forward.cross(up_in_world).normalized();  // OpenCV x
  Eigen::Vector3d down = forward.cross(right);                      // OpenCV y = z × x
  world_from_cam_rotation.col(0) = right;
  world_from_cam_rotation.col(1) = down;
  world_from_cam_rotation.col(2) = forward;
  Orbit(0.0f, -30.0f / 0.3f);
}

void OrbitCamera::Orbit(float dx, float dy) {
  const double yaw = -dx * 0.3 * kDegToRad, pitch = dy * 0.3 * kDegToRad;
  const Eigen::Matrix3d r_yaw = Eigen::AngleAxisd(yaw, up_in_world).toRotationMatrix();
  const Eigen::Matrix3d r_pitch =
      Eigen::AngleAxisd(pitch, Eigen::Vector3d::UnitX()).toRotationMatrix();
  const Eigen::Matrix3d next = r_yaw * world_from_cam_rotation * r_pitch;
  // Keep the view off the poles so the turntable does not flip.
  const double along_up = next.col(2).dot(up_in_world);
  if (std::abs(along_up) < 0.995)
    world_from_cam_rotation = next;
  else
    world_from_cam_rotation = r_yaw * world_from_cam_rotation;
  snapped_camera = -1;
}

void OrbitCamera::Pan(float dx, float dy, int height) {
  const double per_pixel =
      2.0 * distance * std::tan(0.5 * fov_y_deg * kDegToRad) / std::max(1, height);
  target -= per_pixel * (dx * world_from_cam_rotation.col(0) + dy * world_from_cam_rotation.col(1));
  snapped_camera = -1;
}

void OrbitCamera::Zoom(float wheel) {
  distance = std::clamp(distance * std::pow(0.9, wheel), 1e-6, 1e6);
}

void OrbitCamera::SnapTo(const Camera& camera, const Rigid3& cam_from_world,
                         const Eigen::Vector3d& center) {
  world_from_cam_rotation = cam_from_world.rotation.conjugate().toRotationMatrix();
  const Eigen::Vector3d eye = CameraCenterInWorld(cam_from_world);
  const double depth = (center - eye).dot(world_from_cam_rotation.col(2));
  distance = depth > 1e-9 ? depth : std::max(1e-6, (center - eye).norm());
  target = eye + distance * world_from_cam_rotation.col(2);
  if (camera.fy > 0 && camera.height > 0) {
    fov_y_deg = 2.0 * std::atan(0.5 * camera.height / camera.fy) / kDegToRad;
  }
}

Eigen::Vector3d OrbitCamera::Eye() const {
  return target - distance * world_from_cam_rotation.col(2);
}

Rigid3 OrbitCamera::CamFromWorld() const {
  const Eigen::Matrix3d r = world_from_cam_rotation.transpose();
  return Rigid3(Eigen::Quaterniond(r), -r * Eye());
}

Camera OrbitCamera::Intrinsics(int width, int height) const {
  const double f = 0.5 * height / std::tan(0.5 * fov_y_deg * kDegToRad);
  return Camera::Pinhole(width, height, f, f, 0.5 * width, 0.5 * height);
}

}  // namespace plantnerf::ui
