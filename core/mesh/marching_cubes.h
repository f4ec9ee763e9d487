// Marching cubes over a scalar grid, written here rather than taken from OpenVDB
// so the output is deterministic, welded and provably closed:
//  - inside ⇔ value > iso (a density field); faces are wound counter-clockwise seen from outside,
//    so normals point from inside to outside and a closed surface has positive signed volume;
//  - one vertex per crossed grid edge, shared by every cube around the edge (the mesh is welded:
//    every edge of a closed surface is used by exactly two faces, once in each direction);
//  - the triangulation is built per cube from oriented segments on the cube's six faces; an
//    ambiguous face (two diagonal inside corners) is resolved with the asymptotic decider, which
//    looks only at that face's four values (computed so that both cubes sharing the face get the
//    bit-identical answer), so no cracks can open. The segments are chained into loops on the
//    cube's surface and each loop is fanned into triangles (from a loop vertex whose diagonals
//    stay off the cube's faces, else from a private centre vertex); there is no hand-typed case table;
//  - vertex positions and optional per-point attribute channels are linearly interpolated along
//    the crossed edge with the same weight.
// The surface is closed when every value on the grid's outer boundary is ≤ iso (pad the grid, see
// ScalarGrid::PadWith). A block mask restricts the work to occupied blocks (sparse variant).
#pragma once

#include <Eigen/Core>

#include <cstdint>
#include <string>
#include <vector>

#include "core/geometry/triangle_mesh.h"

namespace plantnerf::mesh {

// A dense grid of nx × ny × nz sample points (x fastest) with optional attribute channels.
// Point (i, j, k) lies at origin + spacing · (i, j, k).
struct ScalarGrid {
  int nx = 0, ny = 0, nz = 0;                         // sample points per axis (≥ 2 to march)
  Eigen::Vector3f origin = Eigen::Vector3f::Zero();   // position of point (0, 0, 0)
  Eigen::Vector3f spacing = Eigen::Vector3f::Ones();  // distance between neighbouring points
  std::vector<float> values;                          // nx·ny·nz scalars
  std::vector<std::string> attribute_names;           // names of the attribute channels
  std::vector<std::vector<float>> attributes;         // per channel: nx·ny·nz values

  // Allocates the grid with every value set to `fill` (attributes cleared).
  void Resize(int nx_, int ny_, int nz_, float fill = 0.0f);
  // Linear index of point (i, j, k).
  int64_t Index(int i, int j, int k) const {
    return static_cast<int64_t>(i) + static_cast<int64_t>(nx) * (j + static_cast<int64_t>(ny) * k);
  }
  // Value at point (i, j, k).
  float At(int i, int j, int k) const { return values[Index(i, j, k)]; }
  // Position of point (i, j, k).
  Eigen::Vector3f Position(int i, int j, int k) const {
    return origin + spacing.cwiseProduct(Eigen::Vector3f(i, j, k));
  }
  // Adds a channel filled with `fill` and returns its index.
  int AddAttribute(const std::string& name, float fill = 0.0f);
  // Sets every value on the outer boundary layer to `value` (use a value ≤ iso to close the
  // surface where the content touches the grid's border).
  void PadWith(float value);
  // True when the sizes agree (values and every channel hold nx·ny·nz entries).
  bool IsConsistent(std::string* error = nullptr) const;
};

// Options of MarchingCubes.
struct MarchingCubesOptions {
  float iso = 0.0f;          // iso-level; inside ⇔ value > iso
  int block_size = 8;        // cubes per block edge for `block_mask` (≥ 1)
  // Optional block mask (sparse variant): one byte per block of block_size³ cubes, blocks in
  // x-fastest order, ceil((n-1)/block_size) blocks per axis. Only cubes of marked blocks, and
  // the cubes around them that share a grid point with them, are visited; values outside marked
  // blocks are expected to be ≤ iso (unsampled). Empty: every cube is visited.
  std::vector<uint8_t> block_mask;
  bool compute_normals = true;  // fill vertex_normals (area-weighted, outward)
  // Validates the options; writes what is wrong to `error`.
  bool IsValid(std::string* error) const;
};

// What MarchingCubes measured.
struct MarchingCubesSummary {
  int64_t cubes_visited = 0;    // cubes whose 8 corners were classified
  int64_t cubes_crossed = 0;    // cubes that produced triangles
  int64_t num_vertices = 0;     // welded vertices
  int64_t num_faces = 0;        // triangles
  int64_t centroid_vertices = 0;  // loops fanned from a private centre vertex (see the .cc)
};

// Extracts the iso-surface of `grid`. Attribute channel c becomes mesh.vertex_scalars[name_c].
// Throws InvariantError for an inconsistent grid or invalid options.
TriangleMesh MarchingCubes(const ScalarGrid& grid, const MarchingCubesOptions& options,
                           MarchingCubesSummary* summary = nullptr);

// Number of blocks per axis for a grid of n points and a block size (ceil((n-1)/block_size)).
int NumBlocks(int n, int block_size);

}  // namespace plantnerf::mesh
