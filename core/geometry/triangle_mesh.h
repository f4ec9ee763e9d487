// A general indexed triangle mesh with optional per-vertex attributes and per-face labels. Used
// for synth ground-truth plants, marching-cubes output (with `_UNCERTAINTY_AL/_EP` scalars), and
// everything that reads or writes PLY / OBJ / glTF. Header-only.
#pragma once

#include <Eigen/Core>
#include <Eigen/Geometry>

#include <cmath>
#include <cstddef>
#include <map>
#include <string>
#include <vector>

namespace plantnerf {

// Organ label stored per face of plant meshes (synth GT, ROMI virtual GT, segmented meshes).
enum class OrganLabel : int {
  kBackground = 0,  // no organ (used in masks only)
  kLeaf = 1,        // leaf blade
  kStem = 2,        // stem, petiole, branch
  kFruit = 3,       // fruit or flower
};

// Indexed triangle mesh. Optional attribute arrays are either empty or have one entry per
// vertex (or per face for face_labels); IsConsistent() checks this.
struct TriangleMesh {
  std::vector<Eigen::Vector3f> vertices;          // positions, in the mesh's world frame
  std::vector<Eigen::Vector3i> faces;             // counter-clockwise vertex indices
  std::vector<Eigen::Vector3f> vertex_colors;     // linear RGB in [0, 1]; optional
  std::vector<Eigen::Vector3f> vertex_normals;    // unit normals; optional
  std::vector<Eigen::Vector2f> vertex_uvs;        // texture coordinates in [0, 1]; optional
  std::vector<int> face_labels;                   // per-face label (e.g. OrganLabel); optional
  std::map<std::string, std::vector<float>> vertex_scalars;  // named per-vertex floats; optional

  // Number of vertices.
  size_t NumVertices() const { return vertices.size(); }
  // Number of faces.
  size_t NumFaces() const { return faces.size(); }

  // True when every optional array is empty or sized to match, and face indices are in range.
  // On failure, writes the reason to `error` (if not null).
  bool IsConsistent(std::string* error = nullptr) const {
    auto fail = [&](const std::string& why) {
      if (error) *error = why;
      return false;
    };
    const size_t nv = vertices.size();
    if (!vertex_colors.empty() && vertex_colors.size() != nv) return fail("vertex_colors size");
    if (!vertex_normals.empty() && vertex_normals.size() != nv) return fail("vertex_normals size");
    if (!vertex_uvs.empty() && vertex_uvs.size() != nv) return fail("vertex_uvs size");
    if (!face_labels.empty() && face_labels.size() != faces.size()) return fail("face_labels size");
    for (const auto& [name, values] : vertex_scalars) {
      if (values.size() != nv) return fail("vertex scalar '" + name + "' size");
    }
    for (const auto& f : faces) {
      for (int k = 0; k < 3; ++k) {
        if (f[k] < 0 || static_cast<size_t>(f[k]) >= nv) return fail("face index out of range");
      }
    }
    return true;
  }

  // Area of face `f`.
  double FaceArea(size_t f) const {
    const Eigen::Vector3d a = vertices[faces[f][0]].cast<double>();
    const Eigen::Vector3d b = vertices[faces[f][1]].cast<double>();
    const Eigen::Vector3d c = vertices[faces[f][2]].cast<double>();
    return 0.5 * (b - a).cross(c - a).norm();
  }

  // Total surface area (sum of face areas).
  double Area() const {
    double area = 0.0;
    for (size_t f = 0; f < faces.size(); ++f) area += FaceArea(f);
    return area;
  }

  // Surface area of faces whose label equals `label` (0 when there are no labels).
  double AreaWithLabel(int label) const {
    double area = 0.0;
    for (size_t f = 0; f < face_labels.size() && f < faces.size(); ++f) {
      if (face_labels[f] == label) area += FaceArea(f);
    }
    return area;
  }

  // Signed enclosed volume (divergence theorem); meaningful for closed, consistently wound
  // meshes (positive for outward-facing counter-clockwise faces).
  double Volume() const {
    double volume = 0.0;
    for (const auto& f : faces) {
      const Eigen::Vector3d a = vertices[f[0]].cast<double>();
      const Eigen::Vector3d b = vertices[f[1]].cast<double>();
      const Eigen::Vector3d c = vertices[f[2]].cast<double>();
      volume += a.dot(b.cross(c)) / 6.0;
    }
    return volume;
  }

  // Axis-aligned bounding box of the vertices (empty box when there are none).
  Eigen::AlignedBox3f BoundingBox() const {
    Eigen::AlignedBox3f box;
    for (const auto& v : vertices) box.extend(v);
    return box;
  }

  // Fills vertex_normals with area-weighted face normals (unit length; zero-area vertices get +z).
  void ComputeVertexNormals() {
    vertex_normals.assign(vertices.size(), Eigen::Vector3f::Zero());
    for (const auto& f : faces) {
      const Eigen::Vector3f n =
          (vertices[f[1]] - vertices[f[0]]).cross(vertices[f[2]] - vertices[f[0]]);
      for (int k = 0; k < 3; ++k) vertex_normals[f[k]] += n;
    }
    for (auto& n : vertex_normals) {
      const float len = n.norm();
      n = len > 0.0f ? Eigen::Vector3f(n / len) : Eigen::Vector3f::UnitZ();
    }
  }

  // Appends `other` (indices shifted). Optional arrays present in only one of the two meshes are
  // filled with defaults (colour 1, normal +z, uv 0, label 0, scalar 0) so the result stays consistent.
  void Append(const TriangleMesh& other) {
    const size_t nv0 = vertices.size();
    const size_t nf0 = faces.size();
    auto merge = [&](auto& mine, const auto& theirs, const auto& fill, size_t n0, size_t n1) {
      if (mine.empty() && theirs.empty()) return;
      mine.resize(n0, fill);
      if (theirs.empty()) {
        mine.resize(n0 + n1, fill);
      } else {
        mine.insert(mine.end(), theirs.begin(), theirs.end());
      }
    };
    merge(vertex_colors, other.vertex_colors, Eigen::Vector3f(1, 1, 1), nv0, other.NumVertices());
    merge(vertex_normals, other.vertex_normals, Eigen::Vector3f(0, 0, 1), nv0, other.NumVertices());
    merge(vertex_uvs, other.vertex_uvs, Eigen::Vector2f(0, 0), nv0, other.NumVertices());
    merge(face_labels, other.face_labels, 0, nf0, other.NumFaces());
    for (auto& [name, values] : vertex_scalars) {
      auto it = other.vertex_scalars.find(name);
      if (it == other.vertex_scalars.end()) {
        values.resize(nv0 + other.NumVertices(), 0.0f);
      } else {
        values.insert(values.end(), it->second.begin(), it->second.end());
      }
    }
    for (const auto& [name, values] : other.vertex_scalars) {
      if (vertex_scalars.count(name)) continue;
      std::vector<float> merged(nv0, 0.0f);
      merged.insert(merged.end(), values.begin(), values.end());
      vertex_scalars[name] = std::move(merged);
    }
    vertices.insert(vertices.end(), other.vertices.begin(), other.vertices.end());
    for (const auto& f : other.faces) {
      faces.push_back(f + Eigen::Vector3i::Constant(static_cast<int>(nv0)));
    }
  }
};

}  // namespace plantnerf
