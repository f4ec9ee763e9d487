// Topology of triangle meshes: connected components (faces sharing a vertex), removal of tiny
// components (floaters), and the edge statistics behind "watertight" and "consistently wound".
#pragma once

#include <cstdint>
#include <string>
#include <vector>

#include "core/geometry/triangle_mesh.h"

namespace plantnerf::mesh {

// Component id of every face (faces sharing a vertex are connected), ids 0… ordered by the
// component's first face. Returns the number of components in `num_components` (if not null).
std::vector<int> FaceComponents(const TriangleMesh& mesh, int* num_components = nullptr);

// Options of RemoveSmallComponents.
struct ComponentFilterOptions {
  int64_t min_faces = 64;           // drop components with fewer faces than this (≥ 0)
  double min_area_fraction = 0.01;  // drop components whose area < this · the largest one's, [0, 1]
  // Validates the options; writes what is wrong to `error`.
  bool IsValid(std::string* error) const;
};

// What RemoveSmallComponents did.
struct ComponentFilterSummary {
  int components_before = 0;   // components in the input
  int components_kept = 0;     // components in the output
  int64_t faces_removed = 0;   // faces of the dropped components
};

// Removes small components and the vertices only they used (every per-vertex and per-face
// attribute is compacted with them). The largest component is always kept.
TriangleMesh RemoveSmallComponents(const TriangleMesh& mesh, const ComponentFilterOptions& options,
                                   ComponentFilterSummary* summary = nullptr);

// Keeps only the faces with keep[f] true and compacts the vertices (attributes follow).
TriangleMesh SubsetFaces(const TriangleMesh& mesh, const std::vector<bool>& keep);

// Edge statistics of a mesh.
struct EdgeReport {
  int64_t num_edges = 0;             // undirected edges
  int64_t boundary_edges = 0;        // edges used by one face
  int64_t non_manifold_edges = 0;    // edges used by more than two faces
  int64_t inconsistent_edges = 0;    // two-face edges traversed twice in the same direction
  int64_t degenerate_faces = 0;      // faces that repeat a vertex index
  // Every edge used by exactly two faces and no degenerate faces.
  bool Watertight() const { return boundary_edges == 0 && non_manifold_edges == 0 && degenerate_faces == 0; }
  // Every two-face edge appears once in each direction.
  bool ConsistentlyWound() const { return inconsistent_edges == 0; }
};

// Counts boundary, non-manifold and inconsistently wound edges.
EdgeReport AnalyzeEdges(const TriangleMesh& mesh);

}  // namespace plantnerf::mesh
