// What the viewer's 3D view shows, without GL: the project's mesh (mesh/plant.glb or .ply with the
// per-vertex U_al / U_ep scalars of core/mesh/mesh_export), the training and held-out cameras
// (poses/transforms.json), the re-capture guidance bins (guidance.json), and the orbit camera the
// view is seen from (turntable orbit about the plant's up axis, pan, zoom, snap to a camera).
// Geometry for the GPU is built here as flat arrays (render/scene_renderer.h draws them), so the
// colouring, frusta and arrows are tested without a context.
#pragma once

#include <Eigen/Core>
#include <filesystem>
#include <string>
#include <vector>

#include "core/geometry/camera.h"
#include "core/geometry/rigid3.h"
#include "core/geometry/triangle_mesh.h"
#include "core/io/heatmap.h"

namespace plantnerf::ui {

// What colours the mesh in the 3D view.
enum class MeshColoring {
  kUAl = 0,  // per-vertex aleatoric U_al (vertex scalar "uncertainty_al")
  kUEp,      // per-vertex epistemic U_ep ("uncertainty_ep")
  kUTotal,   // U_al + U_ep
  kColor,    // the mesh's vertex colours
};
// Number of mesh colourings.
inline constexpr int kNumMeshColorings = 4;
// "al", "ep", "total", "color".
std::string MeshColoringName(MeshColoring coloring);
// "U_al (aleatoric)", …
std::string MeshColoringLabel(MeshColoring coloring);
// Inverse of MeshColoringName; false for anything else.
bool MeshColoringFromName(const std::string& name, MeshColoring* coloring);

// One posed camera of the project.
struct SceneCamera {
  std::string name;       // frame name
  Camera camera;          // intrinsics
  Rigid3 cam_from_world;  // pose
  bool heldout = false;   // held out of training (frame i with i % holdout_every == 0)
};

// One guidance bin (guidance.json "bins").
struct GuidanceMarker {
  Eigen::Vector3d camera_center_in_world = Eigen::Vector3d::Zero();  // where to film from
  Rigid3 cam_from_world;                                             // the bin's virtual camera
  double u_ep = 0.0;       // mean epistemic variance of its view
  double u_al = 0.0;       // mean aleatoric variance
  double score = 0.0;      // its ranking score (guidance.json "score": coverage angle in degrees,
                           // or U_ep for `--rank-by mc` and older files)
  int rank = 0;            // 1 = the first place to film
  bool film_more = false;  // flagged "film more views from here"
  std::string advice;      // the bin's advice
};

// Everything the 3D view draws. Missing parts are empty and named in `missing`.
struct SceneData {
  bool has_mesh = false;
  TriangleMesh mesh;                     // the plant mesh (with normals; computed when absent)
  std::filesystem::path mesh_path;       // where it was read from
  std::vector<SceneCamera> cameras;      // training and held-out cameras
  std::vector<GuidanceMarker> guidance;  // guidance bins
  std::string guidance_ranking_score = "u_ep";  // guidance.json "ranking_score" ("coverage_deg" or "u_ep")
  Eigen::Vector3d center_in_world = Eigen::Vector3d::Zero();  // what the orbit looks at
  Eigen::Vector3d up_in_world = Eigen::Vector3d::UnitZ();     // unit up axis of the orbit
  double scale = 1.0;                // a typical camera-to-plant distance (frustum size)
  std::vector<std::string> missing;  // "no mesh (run plantnerf mesh P)", …
  std::vector<std::string> errors;   // files that exist but could not be read
};

// Reads what exists of <project>/mesh/plant.glb (else .ply), <project>/poses/transforms.json and
// <project>/guidance.json. Never throws: a missing file goes to `missing`, an unreadable one to
// `errors` (with the reader's message naming the file). `holdout_every` marks the held-out
// cameras (the training default, 8; 0: none).
SceneData LoadSceneData(const std::filesystem::path& project, int holdout_every = 8);

// Options of the geometry built for the GPU.
struct SceneGeometryOptions {
  MeshColoring coloring = MeshColoring::kUEp;  // what colours the mesh
  Colormap colormap = Colormap::kViridis;      // for the uncertainty colourings
  bool show_mesh = true;                       // emit the mesh
  bool show_cameras = true;                    // emit camera frusta
  bool show_guidance = true;                   // emit guidance arrows
  int highlight_camera = -1;                   // this camera's frustum drawn white (-1: none)
  float frustum_scale = 0.08f;  // frustum depth as a fraction of SceneData::scale (> 0)

  // True when frustum_scale > 0; otherwise writes why to `error`.
  bool IsValid(std::string* error) const;
};

// Flat geometry for one draw call: positions (n×3), colours (n×3 in [0, 1]), normals (n×3, lit
// triangles only) and indices (triangles: 3 per face; lines: 2 per segment).
struct GeometryBuffers {
  std::vector<float> positions;
  std::vector<float> normals;
  std::vector<float> colors;
  std::vector<uint32_t> indices;
  // Number of vertices.
  size_t NumVertices() const { return positions.size() / 3; }
  // Appends a vertex (normal only when `normal` is not null) and returns its index.
  uint32_t Add(const Eigen::Vector3f& p, const Eigen::Vector3f& color,
               const Eigen::Vector3f* normal = nullptr);
};

// The 3D view's geometry: lit mesh triangles, unlit marker triangles (arrow heads) and lines
// (frusta, arrow shafts), plus what the mesh colour bar says.
struct SceneGeometry {
  GeometryBuffers mesh;            // lit triangles
  GeometryBuffers markers;         // unlit triangles
  GeometryBuffers lines;           // line segments
  bool has_colorbar = false;       // the mesh is coloured by an uncertainty channel
  double min_value = 0.0;          // colour bar low end
  double max_value = 1.0;          // colour bar high end
  std::string label;               // "U_ep (epistemic)"
  double guidance_min_score = 0.0;  // guidance arrow colours: ranking-score range
  double guidance_max_score = 1.0;
  std::string guidance_label = "guidance U_ep";  // the arrows' colour bar title
};

// Per-vertex colours of `mesh` for `coloring` (uncertainty: low end = min, high end = the 99th
// percentile; colour: the vertex colours, grey when absent). Writes the range to *min/*max and
// returns false (grey, colour bar off) when the channel is missing from the mesh.
bool MeshVertexColors(const TriangleMesh& mesh, MeshColoring coloring, Colormap colormap,
                      std::vector<Eigen::Vector3f>* colors, double* min_value, double* max_value);

// Builds the geometry of `scene` under `options`. Guidance arrows point from each bin's camera
// centre toward the plant centre, coloured by U_ep (magma, range over the bins); bins flagged
// film_more also get a frustum.
SceneGeometry BuildSceneGeometry(const SceneData& scene, const SceneGeometryOptions& options);

// The orbit camera of the 3D view (polyscope / MeshLab style turntable): it looks at `target`
// from `distance` along −z of its rotation; orbiting turns about the world up axis (horizontal
// drag) and the camera's x axis (vertical drag), so the horizon stays level.
struct OrbitCamera {
  Eigen::Vector3d target = Eigen::Vector3d::Zero();                       // look-at point, world
  Eigen::Vector3d up_in_world = Eigen::Vector3d::UnitZ();                 // turntable axis
  Eigen::Matrix3d world_from_cam_rotation = Eigen::Matrix3d::Identity();  // OpenCV axes
  double distance = 1.0;                                                  // eye to target
  double fov_y_deg = 45.0;                                                // vertical field of view
  int snapped_camera = -1;  // the scene camera it was snapped to (-1: free)

  // Frames `scene`: looks at its centre from a 30° elevation at 2 × its scale.
  void Frame(const SceneData& scene);
  // Turns by dx, dy screen pixels (0.3° per pixel).
  void Orbit(float dx, float dy);
  // Moves the target by dx, dy screen pixels of a view `height` pixels tall.
  void Pan(float dx, float dy, int height);
  // Mouse wheel: distance × 0.9^wheel.
  void Zoom(float wheel);
  // Takes the pose and field of view of `camera`; the target is put at the depth of `center`.
  void SnapTo(const Camera& camera, const Rigid3& cam_from_world, const Eigen::Vector3d& center);
  // The eye position, world.
  Eigen::Vector3d Eye() const;
  // The camera pose (OpenCV axes).
  Rigid3 CamFromWorld() const;
  // Pinhole intrinsics for a width × height view.
  Camera Intrinsics(int width, int height) const;
};

}  // namespace plantnerf::ui
