// SPDX-License-Identifier: GPL-3.0-or-later
#include "coseg/run_inputs.hpp"

#include <filesystem>
#include <memory>

#include "coseg/dataset.hpp"
#include "coseg/errors.hpp"

namespace coseg {

void addMeshFiles(RunInputs& inputs, const std::string& input) {
  for (const std::string& file : collectMeshFiles({input})) {
    inputs.meshes.push_back(loadMesh(file));
    inputs.names.push_back(std::filesystem::path(file).stem().string());
    inputs.files.push_back(file);
  }
}

void keepOwnedGeometry(RunInputs& inputs, const ShapeSpread& spread) {
  if (spread.ranks() == 1) return;
  std::vector<std::int64_t> faces;
  for (const Mesh& m : inputs.meshes) faces.push_back(m.triangleCount());
  const std::vector<int> owners = shapeOwners(faces, spread.ranks());
  for (size_t i = 0; i < inputs.meshes.size(); ++i)
    if (owners[i] != spread.rank()) inputs.meshes[i] = hollowMesh(inputs.meshes[i]);
}

void addMesh(RunInputs& inputs, Mesh mesh, const std::string& name) {
  inputs.meshes.push_back(std::move(mesh));
  inputs.names.push_back(name);
  inputs.files.emplace_back();
}

void checkRunInputs(const RunInputs& inputs, int minShapes) {
  const size_t n = inputs.meshes.size();
  if (minShapes >= 2 && n < static_cast<size_t>(minShapes))
    throw InvalidInput("co-segmentation needs at least " + std::to_string(minShapes) + " shapes; " + std::to_string(n) + " given");
  if (n < static_cast<size_t>(minShapes)) throw InvalidInput("no shape given");
  for (size_t i = 0; i < n; ++i)
    for (size_t j = i + 1; j < n; ++j)
      if (inputs.names[i] == inputs.names[j])
        throw InvalidInput(inputs.meshes[j].source + ": two inputs are named '" + inputs.names[i] +
                           "'; their outputs would collide");
}

SetScorer groundTruthScorer(const std::string& gtDir, const RunInputs& inputs) {
  auto truth = std::make_shared<const std::vector<Eigen::VectorXi>>(loadGroundTruthFor(gtDir, inputs.names, inputs.meshes));
  const std::vector<Mesh>* meshes = &inputs.meshes;
  return [truth, meshes](const std::vector<Eigen::VectorXi>& labels) { return setAccuracy(*meshes, *truth, labels); };
}

}  // namespace coseg
