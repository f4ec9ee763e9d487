#include "core/mesh/marching_cubes.h"

#include <algorithm>
#include <array>
#include <cmath>
#include <unordered_map>

#include <fmt/format.h>

#include "core/util/check.h"

namespace plantnerf::mesh {
namespace {

// Corner c of a cube sits at offset (c & 1, (c >> 1) & 1, (c >> 2) & 1).
int CornerBit(int corner, int axis) { return (corner >> axis) & 1; }

// Edge id = axis · 4 + (offset along the next axis) + 2 · (offset along the one after).
int EdgeId(int corner_a, int corner_b) {
  const int diff = corner_a ^ corner_b;
  const int axis = diff == 1 ? 0 : (diff == 2 ? 1 : 2);
  const int lo = corner_a & corner_b;  // the corner with bit `axis` = 0
  const int u = (axis + 1) % 3, v = (axis + 2) % 3;
  return axis * 4 + CornerBit(lo, u) + 2 * CornerBit(lo, v);
}

// The lower corner and axis of edge `edge`.
void EdgeEnds(int edge, int* lo_corner, int* axis) {
  *axis = edge / 4;
  const int u = (*axis + 1) % 3, v = (*axis + 2) % 3;
  *lo_corner = ((edge & 1) << u) | (((edge >> 1) & 1) << v);
}

// The four corners of each face, counter-clockwise seen from outside the cube, and the faces
// (bit mask) each edge lies on.
struct FaceTable {
  std::array<std::array<int, 4>, 6> corners;
  std::array<int, 12> edge_faces{};
  FaceTable() {
    for (int axis = 0; axis < 3; ++axis) {
      const int u = (axis + 1) % 3, v = (axis + 2) % 3;
      for (int side = 0; side < 2; ++side) {
        // (u, v) coordinates in CCW order around +axis; reversed for the −axis face.
        std::array<std::array<int, 2>, 4> uv = {{{0, 0}, {1, 0}, {1, 1}, {0, 1}}};
        if (side == 0) uv = {{{0, 0}, {0, 1}, {1, 1}, {1, 0}}};
        for (int i = 0; i < 4; ++i) {
          corners[axis * 2 + side][i] = (side << axis) | (uv[i][0] << u) | (uv[i][1] << v);
        }
      }
    }
    for (int face = 0; face < 6; ++face) {
      for (int i = 0; i < 4; ++i) {
        edge_faces[EdgeId(corners[face][i], corners[face][(i + 1) % 4])] |= 1 << face;
      }
    }
  }
};
const FaceTable& Faces() {
  static const FaceTable table;
  return table;
}

}  // namespace

void ScalarGrid::Resize(int nx_, int ny_, int nz_, float fill) {
  THROW_CHECK(nx_ >= 0 && ny_ >= 0 && nz_ >= 0);
  nx = nx_;
  ny = ny_;
  nz = nz_;
  values.assign(static_cast<size_t>(nx) * ny * nz, fill);
  attribute_names.clear();
  attributes.clear();
}

int ScalarGrid::AddAttribute(const std::string& name, float fill) {
  attribute_names.push_back(name);
  attributes.emplace_back(values.size(), fill);
  return static_cast<int>(attributes.size()) - 1;
}

void ScalarGrid::PadWith(float value) {
  for (int k = 0; k < nz; ++k) {
    for (int j = 0; j < ny; ++j) {
      for (int i = 0; i < nx; ++i) {
        if (i == 0 || j == 0 || k == 0 || i == nx - 1 || j == ny - 1 || k == nz - 1) {
          values[Index(i, j, k)] = value;
        }
      }
    }
  }
}

bool ScalarGrid::IsConsistent(std::string* error) const {
  const size_t n = static_cast<size_t>(nx) * ny * nz;
  auto fail = [&](const std::string& why) {
    if (error) *error = why;
    return false;
  };
  if (nx < 0 || ny < 0 || nz < 0) return fail("negative grid size");
  if (values.size() != n) return fail(fmt::format("values has {} entries, expected {}", values.size(), n));
  if (attributes.size() != attribute_names.size()) return fail("attribute names and channels differ");
  for (size_t c = 0; c < attributes.size(); ++c) {
    if (attributes[c].size() != n) return fail("attribute '" + attribute_names[c] + "' size");
  }
  if (!(spacing.array() > 0.0f).all()) return fail("spacing must be positive");
  return true;
}

bool MarchingCubesOptions::IsValid(std::string* error) const {
  if (!std::isfinite(iso)) {
    if (error) *error = fmt::format("iso must be finite (got {})", iso);
    return false;
  }
  if (block_size < 1) {
    if (error) *error = fmt::format("block_size must be >= 1 (got {})", block_size);
    return false;
  }
  return true;
}

int NumBlocks(int n, int block_size) {
  return n < 2 ? 0 : (n - 2) / block_size + 1;
}

TriangleMesh MarchingCubes(const ScalarGrid& grid, const MarchingCubesOptions& options,
                           MarchingCubesSummary* summary) {
  std::string error;
  THROW_CHECK_MSG(grid.IsConsistent(&error), "{}", error);
  THROW_CHECK_MSG(options.IsValid(&error), "{}", error);
  TriangleMesh mesh;
  MarchingCubesSummary local;
  const int nx = grid.nx, ny = grid.ny, nz = grid.nz;
  const int num_channels = static_cast<int>(grid.attributes.size());
  std::vector<std::vector<float>> channels(num_channels);
  if (nx < 2 || ny < 2 || nz < 2) {
    if (summary) *summary = local;
    return mesh;
  }
  const float iso = options.iso;
  const int bs = options.block_size;
  const int bx = NumBlocks(nx, bs), by = NumBlocks(ny, bs), bz = NumBlocks(nz, bs);
  if (!options.block_mask.empty()) {
    THROW_CHECK_EQ(static_cast<int64_t>(options.block_mask.size()),
                   static_cast<int64_t>(bx) * by * bz);
  }

  // Grid edge (lower point index, axis) → vertex index.
  std::unordered_map<int64_t, int> edge_vertex;
  edge_vertex.reserve(1 << 16);
  auto vertex_on_edge = [&](int i, int j, int k, int axis) -> int {
    const int64_t p0 = grid.Index(i, j, k);
    const int64_t key = p0 * 3 + axis;
    auto [it, inserted] = edge_vertex.emplace(key, static_cast<int>(mesh.vertices.size()));
    if (!inserted) return it->second;
    const int i1 = i + (axis == 0), j1 = j + (axis == 1), k1 = k + (axis == 2);
    const int64_t p1 = grid.Index(i1, j1, k1);
    const float v0 = grid.values[p0], v1 = grid.values[p1];
    // Exactly one end is inside (value > iso), so v0 ≠ v1.
    float t = (iso - v0) / (v1 - v0);
    t = std::min(std::max(t, 1e-4f), 1.0f - 1e-4f);  // keep welded vertices distinct
    const Eigen::Vector3f a = grid.Position(i, j, k), b = grid.Position(i1, j1, k1);
    mesh.vertices.push_back(a + t * (b - a));
    for (int c = 0; c < num_channels; ++c) {
      const float x0 = grid.attributes[c][p0], x1 = grid.attributes[c][p1];
      channels[c].push_back(x0 + t * (x1 - x0));
    }
    return it->second;
  };

  const FaceTable& faces = Faces();
  auto march_cube = [&](int i, int j, int k) {
    ++local.cubes_visited;
    std::array<float, 8> f;
    int mask = 0;
    for (int c = 0; c < 8; ++c) {
      f[c] = grid.At(i + CornerBit(c, 0), j + CornerBit(c, 1), k + CornerBit(c, 2)) - iso;
      if (f[c] > 0.0f) mask |= 1 << c;
    }
    if (mask == 0 || mask == 255) return;
    ++local.cubes_crossed;
    // next_edge[e] = the edge that follows e on its loop (−1: e not crossed).
    std::array<int, 12> next_edge;
    next_edge.fill(-1);
    for (int face = 0; face < 6; ++face) {
      const auto& fc = faces.corners[face];
      std::array<int, 4> crossing_edge;
      std::array<bool, 4> is_entry;
      int n = 0;
      for (int q = 0; q < 4; ++q) {
        const int a = fc[q], b = fc[(q + 1) % 4];
        const bool in_a = (mask >> a) & 1, in_b = (mask >> b) & 1;
        if (in_a == in_b) continue;
        crossing_edge[n] = EdgeId(a, b);
        is_entry[n] = !in_a;
        ++n;
      }
      if (n == 2) {
        const int entry = is_entry[0] ? 0 : 1;
        next_edge[crossing_edge[entry]] = crossing_edge[1 - entry];
      } else if (n == 4) {
        // Asymptotic decider: the bilinear saddle is inside ⇔ f_in·f_in' > f_out·f_out'. Both
        // products and their difference are formed the same way in either cube of the face.
        double in_product = 1.0, out_product = 1.0;
        for (int q = 0; q < 4; ++q) {
          const double v = f[fc[q]];
          ((mask >> fc[q]) & 1 ? in_product : out_product) *= v;
        }
        const bool joined = in_product - out_product > 0.0;
        for (int q = 0; q < 4; ++q) {
          if (!is_entry[q]) continue;
          const int partner = joined ? (q + 3) % 4 : (q + 1) % 4;
          next_edge[crossing_edge[q]] = crossing_edge[partner];
        }
      }
    }
    // Walk the loops; fan each one from its first edge.
    std::array<bool, 12> used{};
    for (int start = 0; start < 12; ++start) {
      if (next_edge[start] < 0 || used[start]) continue;
      std::array<int, 12> loop, loop_edge;
      int len = 0;
      int e = start;
      while (!used[e]) {
        THROW_CHECK_GE(e, 0);
        used[e] = true;
        int lo, axis;
        EdgeEnds(e, &lo, &axis);
        loop_edge[len] = e;
        loop[len++] = vertex_on_edge(i + CornerBit(lo, 0), j + CornerBit(lo, 1),
                                     k + CornerBit(lo, 2), axis);
        e = next_edge[e];
      }
      THROW_CHECK_EQ(e, start);
      // Fan from an apex whose diagonals never join two vertices of one cube face (the cube on
      // the other side of that face could draw the same diagonal: a non-manifold edge).
      int apex = -1;
      for (int a = 0; a < len && apex < 0; ++a) {
        bool ok = true;
        for (int t = 2; t + 1 < len && ok; ++t) {
          ok = !(faces.edge_faces[loop_edge[a]] & faces.edge_faces[loop_edge[(a + t) % len]]);
        }
        if (ok) apex = a;
      }
      if (apex >= 0) {
        for (int t = 1; t + 1 < len; ++t) {
          mesh.faces.emplace_back(loop[apex], loop[(apex + t) % len], loop[(apex + t + 1) % len]);
        }
      } else {
        // No safe apex: a private vertex at the loop's centroid.
        const int centre = static_cast<int>(mesh.vertices.size());
        Eigen::Vector3f sum = Eigen::Vector3f::Zero();
        for (int t = 0; t < len; ++t) sum += mesh.vertices[loop[t]];
        mesh.vertices.push_back(sum / static_cast<float>(len));
        for (int c = 0; c < num_channels; ++c) {
          float acc = 0.0f;
          for (int t = 0; t < len; ++t) acc += channels[c][loop[t]];
          channels[c].push_back(acc / static_cast<float>(len));
        }
        ++local.centroid_vertices;
        for (int t = 0; t < len; ++t) mesh.faces.emplace_back(centre, loop[t], loop[(t + 1) % len]);
      }
    }
  };

  if (options.block_mask.empty()) {
    for (int k = 0; k + 1 < nz; ++k) {
      for (int j = 0; j + 1 < ny; ++j) {
        for (int i = 0; i + 1 < nx; ++i) march_cube(i, j, k);
      }
    }
  } else {
    // Cubes of marked blocks plus the one-cube ring around them (they share grid points).
    const int64_t cx = nx - 1, cy = ny - 1, cz = nz - 1;
    std::vector<uint64_t> visited((cx * cy * cz + 63) / 64, 0);
    for (int kb = 0; kb < bz; ++kb) {
      for (int jb = 0; jb < by; ++jb) {
        for (int ib = 0; ib < bx; ++ib) {
          if (!options.block_mask[ib + static_cast<int64_t>(bx) * (jb + static_cast<int64_t>(by) * kb)]) continue;
          for (int k = std::max(kb * bs - 1, 0); k < std::min<int64_t>((kb + 1) * bs + 1, cz); ++k) {
            for (int j = std::max(jb * bs - 1, 0); j < std::min<int64_t>((jb + 1) * bs + 1, cy); ++j) {
              for (int i = std::max(ib * bs - 1, 0); i < std::min<int64_t>((ib + 1) * bs + 1, cx); ++i) {
                const int64_t c = i + cx * (j + cy * k);
                if ((visited[c >> 6] >> (c & 63)) & 1) continue;
                visited[c >> 6] |= 1ull << (c & 63);
                march_cube(i, j, k);
              }
            }
          }
        }
      }
    }
  }
  for (int c = 0; c < num_channels; ++c) {
    mesh.vertex_scalars[grid.attribute_names[c]] = std::move(channels[c]);
  }
  if (options.compute_normals) mesh.ComputeVertexNormals();
  local.num_vertices = static_cast<int64_t>(mesh.vertices.size());
  local.num_faces = static_cast<int64_t>(mesh.faces.size());
  if (summary) *summary = local;
  return mesh;
}

}  // namespace plantnerf::mesh
