// SPDX-License-Identifier: GPL-3.0-or-later
#include "coseg/mesh.hpp"

#include <Eigen/Geometry>
#include <atomic>
#include <cmath>
#include <filesystem>
#include <fstream>
#include <random>
#include <sstream>
#include <unistd.h>

#include "coseg/errors.hpp"

namespace coseg {

Mesh makeMesh(const Eigen::MatrixXd& V, const Eigen::MatrixXi& F, const std::string& source) {
  if (F.rows() == 0) throw InvalidInput(source + ": empty mesh (no faces)");
  if (V.cols() != 3) throw InvalidInput(source + ": vertices must have 3 coordinates");
  if (F.cols() != 3) throw InvalidInput(source + ": faces must be triangles (3 indices per row)");
  for (Eigen::Index i = 0; i < V.rows(); ++i)
    for (int c = 0; c < 3; ++c)
      if (!std::isfinite(V(i, c)))
        throw InvalidInput(source + ": vertex " + std::to_string(i) + " has a non-finite coordinate");
  for (Eigen::Index f = 0; f < F.rows(); ++f)
    for (int c = 0; c < 3; ++c)
      if (F(f, c) < 0 || F(f, c) >= V.rows())
        throw InvalidInput(source + ": face " + std::to_string(f) + " refers to vertex " +
                           std::to_string(F(f, c)) + ", but there are " + std::to_string(V.rows()) +
                           " vertices");
  Mesh m;
  m.V = V;
  m.F = F;
  m.inputFace = Eigen::VectorXi::LinSpaced(F.rows(), 0, static_cast<int>(F.rows()) - 1);
  m.inputFaceCount = static_cast<int>(F.rows());
  m.source = source;
  return m;
}

Mesh hollowMesh(const Mesh& mesh) {
  Mesh out;
  out.V.resize(mesh.V.rows(), 0);
  out.F.resize(mesh.F.rows(), 0);
  out.inputFace = mesh.inputFace;
  out.inputFaceCount = mesh.inputFaceCount;
  out.source = mesh.source;
  out.origin = mesh.origin;
  out.unit = mesh.unit;
  out.defects = mesh.defects;
  return out;
}

bool hasGeometry(const Mesh& mesh) { return mesh.F.cols() == 3 && mesh.V.cols() == 3; }

void requireGeometry(const Mesh& mesh, const char* what) {
  if (!hasGeometry(mesh))
    throw InvalidInput(mesh.source + ": " + what + " needs the mesh's geometry, which another process holds");
}

Eigen::VectorXd triangleAreas(const Mesh& mesh) {
  requireGeometry(mesh, "triangleAreas");
  Eigen::VectorXd a(mesh.F.rows());
  for (Eigen::Index f = 0; f < mesh.F.rows(); ++f) {
    Eigen::Vector3d p0 = mesh.V.row(mesh.F(f, 0)), p1 = mesh.V.row(mesh.F(f, 1)), p2 = mesh.V.row(mesh.F(f, 2));
    a[f] = 0.5 * (p1 - p0).cross(p2 - p0).norm();
  }
  return a;
}

double boundingBoxDiagonal(const Mesh& mesh) {
  if (mesh.V.rows() == 0) return 0;
  return (mesh.V.colwise().maxCoeff() - mesh.V.colwise().minCoeff()).norm();
}

Eigen::VectorXi toInputFaces(const Mesh& mesh, const Eigen::VectorXi& triangleLabels) {
  if (triangleLabels.size() != mesh.F.rows())
    throw InvalidInput(mesh.source + ": labeling has " + std::to_string(triangleLabels.size()) +
                       " entries, mesh has " + std::to_string(mesh.F.rows()) + " triangles");
  Eigen::VectorXi out = Eigen::VectorXi::Constant(mesh.inputFaceCount, -1);
  if (mesh.F.rows() == mesh.inputFaceCount) {
    // Triangles only: the common case, a permutation-free copy.
    for (Eigen::Index t = 0; t < mesh.F.rows(); ++t) out[mesh.inputFace[t]] = triangleLabels[t];
    return out;
  }
  const Eigen::VectorXd area = triangleAreas(mesh);
  // Triangles of one input face are consecutive (fan triangulation), so a
  // running vote per face suffices.
  Eigen::Index t = 0;
  while (t < mesh.F.rows()) {
    const int face = mesh.inputFace[t];
    Eigen::Index end = t;
    while (end < mesh.F.rows() && mesh.inputFace[end] == face) ++end;
    int best = triangleLabels[t];
    double bestArea = -1;
    for (Eigen::Index i = t; i < end; ++i) {
      double sum = 0;
      for (Eigen::Index j = t; j < end; ++j)
        if (triangleLabels[j] == triangleLabels[i]) sum += area[j];
      if (sum > bestArea) { bestArea = sum; best = triangleLabels[i]; }
    }
    out[face] = best;
    t = end;
  }
  return out;
}

Eigen::VectorXi toTriangles(const Mesh& mesh, const Eigen::VectorXi& inputFaceLabels) {
  if (inputFaceLabels.size() != mesh.inputFaceCount)
    throw InvalidInput(mesh.source + ": labeling has " + std::to_string(inputFaceLabels.size()) +
                       " entries, mesh has " + std::to_string(mesh.inputFaceCount) + " faces");
  Eigen::VectorXi out(mesh.F.rows());
  for (Eigen::Index t = 0; t < mesh.F.rows(); ++t) out[t] = inputFaceLabels[mesh.inputFace[t]];
  return out;
}

void writeFileAtomically(const std::string& path, const std::string& contents) {
  namespace fs = std::filesystem;
  static std::atomic<unsigned> counter{0};
  const fs::path target(path);
  const fs::path tmp = target.parent_path() /
                       ("." + target.filename().string() + ".tmp" + std::to_string(::getpid()) + "." +
                        std::to_string(counter++));
  {
    std::ofstream out(tmp, std::ios::binary | std::ios::trunc);
    if (!out) throw IoError(path + ": cannot open for writing");
    out.write(contents.data(), static_cast<std::streamsize>(contents.size()));
    out.flush();
    if (!out) {
      std::error_code ec;
      fs::remove(tmp, ec);
      throw IoError(path + ": write failed (disk full?)");
    }
  }
  std::error_code ec;
  fs::rename(tmp, target, ec);
  if (ec) {
    fs::remove(tmp, ec);
    throw IoError(path + ": cannot rename the temporary file into place");
  }
}

}  // namespace coseg
