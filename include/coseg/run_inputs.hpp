// SPDX-License-Identifier: GPL-3.0-or-later
#pragma once
/// \file run_inputs.hpp
/// What `coseg run INPUT...` and Python's `coseg.cosegment` do before any
/// heavy work: load the meshes the inputs name, give each the stem its
/// outputs are named by, check that they can be co-segmented, and read the
/// ground truth of `--gt`. One code path, so that both say the same.
#include <string>
#include <vector>

#include "coseg/mesh.hpp"
#include "coseg/pipeline.hpp"
#include "coseg/spread.hpp"

namespace coseg {

/// The shapes of one run, in order.
struct RunInputs {
  std::vector<Mesh> meshes;
  /// Per shape, the stem of its outputs (`<stem>.seg`, `<stem>.ply`, ...).
  std::vector<std::string> names;
  /// Per shape, its mesh file; "" for a mesh given in memory, whose
  /// descriptors are then not cached.
  std::vector<std::string> files;
};

/// Loads the meshes of one INPUT: a mesh file, a folder of them, or
/// `@LIST` (collectMeshFiles, pipeline.hpp); each is named by its stem.
/// \throw IoError naming the file at fault.
void addMeshFiles(RunInputs& inputs, const std::string& input);

/// With the shapes spread over several processes (spread.hpp), this one
/// keeps the geometry of the shapes it owns (shapeOwners of the triangle
/// counts, as the run spreads them) and a hollowMesh of every other: all
/// that the run, its outputs (writeRunOutputs) and `coseg apply` read of
/// a shape another process owns. One process: nothing changes.
void keepOwnedGeometry(RunInputs& inputs, const ShapeSpread& spread);

/// Adds a mesh given in memory under `name`.
void addMesh(RunInputs& inputs, Mesh mesh, const std::string& name);

/// \throw InvalidInput for fewer than `minShapes` shapes (2 for a
///        co-segmentation, 1 for `coseg apply`), or two shapes of one name
///        (their outputs would collide), naming the file.
void checkRunInputs(const RunInputs& inputs, int minShapes = 2);

/// The scorer of `--gt DIR`: the set accuracy (Eq. 8) of a labeling of
/// `inputs` against the ground truth found in `gtDir` by stem
/// (loadGroundTruthFor, dataset.hpp). It refers to inputs.meshes, which must
/// outlive it. \throw IoError when a shape has no ground truth there.
SetScorer groundTruthScorer(const std::string& gtDir, const RunInputs& inputs);

}  // namespace coseg
