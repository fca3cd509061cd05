// SPDX-License-Identifier: GPL-3.0-or-later
#pragma once
// Procedural test shapes of the patches stage: unions of unit voxels whose
// boundary squares are split into s x s quads (2 s^2 triangles each), with a
// planted part label per voxel, so every triangle knows its part. Parts meet
// at concave 90-degree creases when the shape is built that way (legs inset
// under a slab), which is where a segmentation should cut.
#include <Eigen/Core>
#include <array>
#include <map>
#include <tuple>
#include <vector>

#include "coseg/mesh.hpp"

namespace coseg::testing {

struct VoxelShape {
  // part label of voxel (x, y, z); absent = empty
  std::map<std::array<int, 3>, int> voxels;
  void box(int x0, int y0, int z0, int x1, int y1, int z1, int part) {  // half-open ranges
    for (int x = x0; x < x1; ++x)
      for (int y = y0; y < y1; ++y)
        for (int z = z0; z < z1; ++z) voxels[{x, y, z}] = part;
  }
};

struct PlantedMesh {
  Mesh mesh;
  Eigen::VectorXi part;  // per triangle
};

inline PlantedMesh meshVoxels(const VoxelShape& shape, int s, double scale = 1.0) {
  std::map<std::array<int, 3>, int> vertexId;
  std::vector<Eigen::Vector3d> V;
  std::vector<Eigen::Vector3i> F;
  std::vector<int> part;
  auto vertex = [&](const std::array<int, 3>& p) {
    auto it = vertexId.find(p);
    if (it != vertexId.end()) return it->second;
    int id = static_cast<int>(V.size());
    vertexId[p] = id;
    V.emplace_back(scale * p[0] / s, scale * p[1] / s, scale * p[2] / s);
    return id;
  };
  for (const auto& [voxel, label] : shape.voxels) {
    const std::array<int, 3>& v = voxel;  // a lambda below uses it: clang 14 cannot capture a binding
    for (int axis = 0; axis < 3; ++axis)
      for (int dir : {-1, 1}) {
        std::array<int, 3> n = v;
        n[axis] += dir;
        if (shape.voxels.count(n)) continue;
        // The square on side `dir` of the voxel, in lattice units of 1/s.
        const int u = (axis + 1) % 3, w = (axis + 2) % 3;
        for (int i = 0; i < s; ++i)
          for (int j = 0; j < s; ++j) {
            auto corner = [&](int di, int dj) {
              std::array<int, 3> p{v[0] * s, v[1] * s, v[2] * s};
              p[axis] += dir > 0 ? s : 0;
              p[u] += i + di;
              p[w] += j + dj;
              return vertex(p);
            };
            int a = corner(0, 0), b = corner(1, 0), c = corner(1, 1), d = corner(0, 1);
            // (u, w, axis) is right-handed: counter-clockwise seen from +axis.
            if (dir > 0) {
              F.emplace_back(a, b, c), F.emplace_back(a, c, d);
            } else {
              F.emplace_back(a, c, b), F.emplace_back(a, d, c);
            }
            part.push_back(label), part.push_back(label);
          }
      }
  }
  Eigen::MatrixXd Vm(V.size(), 3);
  for (std::size_t i = 0; i < V.size(); ++i) Vm.row(i) = V[i].transpose();
  Eigen::MatrixXi Fm(F.size(), 3);
  for (std::size_t i = 0; i < F.size(); ++i) Fm.row(i) = F[i].transpose();
  PlantedMesh out;
  out.mesh = makeMesh(Vm, Fm, "voxels");
  out.part = Eigen::Map<Eigen::VectorXi>(part.data(), static_cast<int>(part.size()));
  return out;
}

/// A table: a slab (part 0) of size top x top x thick and four legs (part 1..4,
/// or all 1 when `oneLegLabel`) of height `leg`, inset by one voxel.
inline VoxelShape table(int top, int thick, int leg, bool oneLegLabel = false, int legWidth = 1) {
  VoxelShape t;
  t.box(0, 0, leg, top, top, leg + thick, 0);
  int k = 1;
  for (int x : {1, top - 1 - legWidth})
    for (int y : {1, top - 1 - legWidth}) {
      t.box(x, y, 0, x + legWidth, y + legWidth, leg, oneLegLabel ? 1 : k);
      ++k;
    }
  return t;
}

}  // namespace coseg::testing
