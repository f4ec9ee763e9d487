#include "core/synth/plant_parts.h"

#include <algorithm>
#include <cmath>

#include "core/synth/texture.h"
#include "core/util/check.h"

namespace plantnerf::synth {
namespace {

constexpr double kPi = 3.14159265358979323846;
constexpr float kFarFromEdge = 1.0f;

// Unit vector perpendicular to `v`.
Eigen::Vector3d AnyPerpendicular(const Eigen::Vector3d& v) {
  const Eigen::Vector3d a = std::abs(v.z()) < 0.9 ? Eigen::Vector3d::UnitZ() : Eigen::Vector3d::UnitX();
  return v.cross(a).normalized();
}

void PushVertex(TriangleMesh* mesh, std::vector<float>* edge, const Eigen::Vector3d& p,
                const Eigen::Vector3d& n, const Eigen::Vector3f& color, const Eigen::Vector2f& uv,
                float edge_distance) {
  mesh->vertices.push_back(p.cast<float>());
  mesh->vertex_normals.push_back(n.normalized().cast<float>());
  mesh->vertex_colors.push_back(color);
  mesh->vertex_uvs.push_back(uv);
  edge->push_back(edge_distance);
}

void PushFace(TriangleMesh* mesh, int a, int b, int c, int label) {
  mesh->faces.emplace_back(a, b, c);
  mesh->face_labels.push_back(label);
}

}  // namespace

Eigen::Vector3d Bezier(const Eigen::Vector3d& p0, const Eigen::Vector3d& p1,
                       const Eigen::Vector3d& p2, double t) {
  return (1 - t) * (1 - t) * p0 + 2 * (1 - t) * t * p1 + t * t * p2;
}

double AppendLeaf(const LeafShape& shape, const Eigen::Vector3d& base, const Eigen::Vector3f& color,
                  int length_segments, int width_segments, TriangleMesh* mesh,
                  std::vector<float>* edge_distance) {
  THROW_CHECK_GE(length_segments, 2);
  THROW_CHECK_GE(width_segments, 2);
  const int ns = length_segments, nw = width_segments;
  const double exponent = std::log(0.5) / std::log(std::clamp(shape.peak_at, 0.05, 0.95));
  const Eigen::Vector3d lateral(-std::sin(shape.azimuth), std::cos(shape.azimuth), 0.0);
  // Midrib centreline by integrating the direction, which pitches down as it goes.
  std::vector<Eigen::Vector3d> center(ns + 1), dir(ns + 1);
  std::vector<double> half_width(ns + 1);
  Eigen::Vector3d p = base;
  for (int i = 0; i <= ns; ++i) {
    const double s = static_cast<double>(i) / ns;
    const double pitch = shape.elevation - shape.droop * std::pow(s, 1.3);
    dir[i] = Eigen::Vector3d(std::cos(pitch) * std::cos(shape.azimuth),
                             std::cos(pitch) * std::sin(shape.azimuth), std::sin(pitch));
    if (i > 0) p += dir[i] * (shape.length / ns);
    center[i] = p;
    const double profile = std::pow(std::max(0.0, std::sin(kPi * std::pow(s, exponent))), shape.fullness);
    // Serration: a sawtooth that cuts into the margin; no teeth near base and tip.
    const double phase = s * shape.teeth;
    const double saw = phase - std::floor(phase);
    const double fade = std::clamp(std::min(s, 1.0 - s) * 8.0, 0.0, 1.0);
    half_width[i] = 0.5 * shape.max_width * profile * (1.0 - shape.tooth_depth * fade * saw);
  }
  const int first = static_cast<int>(mesh->vertices.size());
  for (int i = 0; i <= ns; ++i) {
    const double s = static_cast<double>(i) / ns;
    const Eigen::Vector3d up = dir[i].cross(lateral).normalized().cross(dir[i]).normalized();
    const Eigen::Vector3d normal = lateral.cross(dir[i]).normalized();
    (void)up;
    const double along_to_end = std::min(s, 1.0 - s) * shape.length;
    // Slightly lighter and yellower toward the tip.
    const Eigen::Vector3f c = color.cwiseProduct(
        Eigen::Vector3f(0.92f + 0.16f * s, 0.95f + 0.1f * s, 1.0f - 0.1f * s));
    for (int j = 0; j <= nw; ++j) {
      const double a = -1.0 + 2.0 * j / nw;
      const double w = half_width[i];
      const double lift = shape.cup * w * a * a +
                          shape.wave * w * std::abs(a) * std::sin(2 * kPi * 3.0 * s + 1.7 * a);
      const Eigen::Vector3d x = center[i] + lateral * (w * a) + normal * lift;
      const double to_margin = (1.0 - std::abs(a)) * w;
      PushVertex(mesh, edge_distance, x, normal, c, LeafUv(a, s),
                 static_cast<float>(std::min(to_margin, along_to_end)));
    }
  }
  double area = 0.0;
  const int label = static_cast<int>(OrganLabel::kLeaf);
  for (int i = 0; i < ns; ++i) {
    for (int j = 0; j < nw; ++j) {
      const int v00 = first + i * (nw + 1) + j, v01 = v00 + 1;
      const int v10 = v00 + (nw + 1), v11 = v10 + 1;
      PushFace(mesh, v00, v01, v11, label);
      PushFace(mesh, v00, v11, v10, label);
      area += mesh->FaceArea(mesh->faces.size() - 2) + mesh->FaceArea(mesh->faces.size() - 1);
    }
  }
  return area;
}

double AppendTube(const std::vector<Eigen::Vector3d>& points, const std::vector<double>& radii,
                  const Eigen::Vector3f& color, int label, int sides, TriangleMesh* mesh,
                  std::vector<float>* edge_distance) {
  THROW_CHECK_GE(points.size(), 2u);
  THROW_CHECK_EQ(points.size(), radii.size());
  THROW_CHECK_GE(sides, 3);
  const int n = static_cast<int>(points.size());
  double length = 0.0;
  std::vector<double> along(n, 0.0);
  for (int i = 1; i < n; ++i) {
    length += (points[i] - points[i - 1]).norm();
    along[i] = length;
  }
  auto tangent = [&](int i) {
    const Eigen::Vector3d t = points[std::min(i + 1, n - 1)] - points[std::max(i - 1, 0)];
    return t.normalized();
  };
  Eigen::Vector3d normal = AnyPerpendicular(tangent(0));
  const int first = static_cast<int>(mesh->vertices.size());
  for (int i = 0; i < n; ++i) {
    const Eigen::Vector3d t = tangent(i);
    normal = (normal - normal.dot(t) * t).normalized();  // parallel transport
    const Eigen::Vector3d binormal = t.cross(normal);
    for (int k = 0; k <= sides; ++k) {
      const double phi = 2 * kPi * k / sides;
      const Eigen::Vector3d radial = std::cos(phi) * normal + std::sin(phi) * binormal;
      PushVertex(mesh, edge_distance, points[i] + radii[i] * radial, radial, color,
                 BarkUv(static_cast<double>(k) / sides, std::fmod(along[i] * 20.0, 1.0)),
                 kFarFromEdge);
    }
  }
  for (int i = 0; i + 1 < n; ++i) {
    for (int k = 0; k < sides; ++k) {
      const int a = first + i * (sides + 1) + k, b = a + 1;
      const int c = a + (sides + 1), d = c + 1;
      PushFace(mesh, a, d, c, label);
      PushFace(mesh, a, b, d, label);
    }
  }
  // End caps (fans around a centre vertex).
  for (int end = 0; end < 2; ++end) {
    const int i = end == 0 ? 0 : n - 1;
    const Eigen::Vector3d t = tangent(i) * (end == 0 ? -1.0 : 1.0);
    const int centre = static_cast<int>(mesh->vertices.size());
    PushVertex(mesh, edge_distance, points[i], t, color, BarkUv(0.5, 0.5), kFarFromEdge);
    for (int k = 0; k < sides; ++k) {
      const int a = first + i * (sides + 1) + k, b = a + 1;
      if (end == 0) PushFace(mesh, centre, b, a, label);
      else PushFace(mesh, centre, a, b, label);
    }
  }
  return length;
}

void AppendSphere(const Eigen::Vector3d& center, double radius, const Eigen::Vector3f& color,
                  int label, int rings, int segments, TriangleMesh* mesh,
                  std::vector<float>* edge_distance) {
  THROW_CHECK_GE(rings, 2);
  THROW_CHECK_GE(segments, 3);
  // One vertex per pole, rings 1 … rings−1 of segments + 1 vertices (the seam is duplicated for uvs).
  const int north = static_cast<int>(mesh->vertices.size());
  PushVertex(mesh, edge_distance, center + radius * Eigen::Vector3d::UnitZ(), Eigen::Vector3d::UnitZ(),
             color, BarkUv(0.5, 0.0), kFarFromEdge);
  const int first = north + 1;
  for (int i = 1; i < rings; ++i) {
    const double theta = kPi * i / rings;
    for (int k = 0; k <= segments; ++k) {
      const double phi = 2 * kPi * k / segments;
      const Eigen::Vector3d n(std::sin(theta) * std::cos(phi), std::sin(theta) * std::sin(phi),
                              std::cos(theta));
      PushVertex(mesh, edge_distance, center + radius * n, n, color,
                 BarkUv(static_cast<double>(k) / segments, static_cast<double>(i) / rings),
                 kFarFromEdge);
    }
  }
  const int south = static_cast<int>(mesh->vertices.size());
  PushVertex(mesh, edge_distance, center - radius * Eigen::Vector3d::UnitZ(), -Eigen::Vector3d::UnitZ(),
             color, BarkUv(0.5, 1.0), kFarFromEdge);
  auto ring = [&](int i, int k) { return first + (i - 1) * (segments + 1) + k; };
  for (int k = 0; k < segments; ++k) {
    PushFace(mesh, north, ring(1, k), ring(1, k + 1), label);
    PushFace(mesh, ring(rings - 1, k), south, ring(rings - 1, k + 1), label);
  }
  for (int i = 1; i + 1 < rings; ++i) {
    for (int k = 0; k < segments; ++k) {
      const int a = ring(i, k), b = ring(i, k + 1), c = ring(i + 1, k), d = ring(i + 1, k + 1);
      PushFace(mesh, a, c, b, label);
      PushFace(mesh, b, c, d, label);
    }
  }
}

void AppendFlower(const Eigen::Vector3d& center, const Eigen::Vector3d& axis, double petal_length,
                  int petals, const Eigen::Vector3f& petal_color, TriangleMesh* mesh,
                  std::vector<float>* edge_distance) {
  const Eigen::Vector3d z = axis.normalized();
  const Eigen::Vector3d x = AnyPerpendicular(z);
  const Eigen::Vector3d y = z.cross(x);
  const int label = static_cast<int>(OrganLabel::kFruit);
  for (int p = 0; p < petals; ++p) {
    const double phi = 2 * kPi * p / petals;
    const Eigen::Vector3d out = std::cos(phi) * x + std::sin(phi) * y;
    const Eigen::Vector3d side = z.cross(out);
    // A petal: a small fan of triangles, slightly cupped upward.
    const int first = static_cast<int>(mesh->vertices.size());
    PushVertex(mesh, edge_distance, center, z, petal_color, BarkUv(0.5, 0.5), kFarFromEdge);
    const int k_steps = 5;
    for (int k = 0; k <= k_steps; ++k) {
      const double a = -0.9 + 1.8 * k / k_steps;  // angle across the petal
      const double r = petal_length * std::cos(a * 0.9);
      const Eigen::Vector3d q = center + r * (std::cos(a * 0.5) * out + std::sin(a * 0.5) * side) +
                                z * (0.35 * r);
      PushVertex(mesh, edge_distance, q, z, petal_color, BarkUv(0.5, 0.5), kFarFromEdge);
    }
    for (int k = 0; k < k_steps; ++k) PushFace(mesh, first, first + 1 + k, first + 2 + k, label);
  }
  AppendSphere(center + z * (0.1 * petal_length), 0.25 * petal_length,
               Eigen::Vector3f(0.9f, 0.8f, 0.2f), label, 3, 6, mesh, edge_distance);
}

}  // namespace plantnerf::synth
