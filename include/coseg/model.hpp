// SPDX-License-Identifier: GPL-3.0-or-later
#pragma once
/// \file model.hpp
/// A solved set's model and `coseg apply`: `coseg run` writes `model.coseg`,
/// which labels new shapes consistently with the set's parts without the
/// set (docs/model.md).
///
/// The model holds what labeling a new shape needs: the run's options (the
/// descriptors to compute, the refinement's smoothness and label context),
/// the feature scaling, one GMM per cluster without and with the label
/// context, the clusters' priors, and what the set's own faces and shapes
/// score under them (the confidence of a new face and the fit of a new
/// shape are measured against those). Optionally a name per part.
///
/// A new shape is labeled alone: its descriptors, each column standardized
/// on the shape as the run's were, p(c | v) from the clusters' models, one
/// alpha-expansion, then passes with the label context (labelWithModel,
/// refine.hpp). Nothing of the set is recomputed.
///
/// The file is JSON (docs/model.md gives every field), with "format":
/// "coseg-model" and "version": kModelVersion. A reader takes only its own
/// version, and only a model whose descriptors this coseg computes the same
/// way ("descriptor_key", descriptorOptionsText).
#include <Eigen/Core>
#include <string>
#include <vector>

#include <nlohmann/json.hpp>

#include "coseg/mesh.hpp"
#include "coseg/pipeline.hpp"
#include "coseg/refine.hpp"

namespace coseg {

/// The version of model.coseg this coseg writes and reads.
constexpr int kModelVersion = 1;

struct CosegModel {
  /// The run's options (runOptionsJson's knobs, read back).
  RunOptions options;
  /// descriptorOptionsText of the descriptors the model was fitted on.
  std::string descriptorKey;
  /// The descriptor columns (FaceDescriptors::names, kinds) of the set.
  std::vector<std::string> columns;
  std::vector<DescriptorKind> kinds;
  /// The cluster models and the feature scaling.
  SetModel set;
  /// One name per cluster (k entries, "" where unnamed), or empty: none.
  std::vector<std::string> names;
  /// The coseg version and commit that wrote it (for the record).
  std::string writtenBy;
};

/// The model of a co-segmented set: `shapes` as prepareShapes gave them,
/// `labels` the run's final labels, `options` its options; `names` the part
/// names (k entries, or empty). \throw InvalidInput as fitSetModel.
CosegModel buildModel(const std::vector<PreparedShape>& shapes, const std::vector<Eigen::VectorXi>& labels,
                      const RunOptions& options, const std::vector<std::string>& names = {});

/// The model as model.coseg's JSON, and back. `source` names the file in
/// errors. \throw IoError naming `source` and what is wrong: not JSON (a
/// truncated file), another format or version, descriptors this coseg
/// computes differently, a missing or malformed field, sizes that do not
/// agree, a covariance that is not positive definite.
nlohmann::json modelJson(const CosegModel& model);
CosegModel modelFromJson(const nlohmann::json& j, const std::string& source);
/// Parses model.coseg's text. \throw IoError as modelFromJson.
CosegModel parseModel(const std::string& text, const std::string& source);

/// Writes `path` whole or not at all. \throw IoError.
void writeModel(const std::string& path, const CosegModel& model);
/// Reads `path`. \throw IoError naming it, as modelFromJson.
CosegModel readModel(const std::string& path);

/// What labeling one new shape gave.
struct AppliedShape {
  /// Per triangle: the labels and their confidence (LabelsWithConfidence).
  LabelsWithConfidence result;
  /// result.fit is at least half the lowest fit of the set's own shapes:
  /// the shape's parts look like the set's.
  bool fits = true;
};

/// Labels each of `meshes` with `model`, one shape at a time, in parallel
/// (deterministic at any thread count): descriptors (through the cache
/// folder `cacheDir`, "" = none; `files` as for prepareShapes), then
/// labelWithModel. With several processes (spread.hpp), each labels the
/// shapes it owns and every process gets every result.
/// \throw InvalidInput if a mesh has fewer triangles than 1; Cancelled when
/// `cancel` is set.
std::vector<AppliedShape> applyModel(const CosegModel& model, const std::vector<Mesh>& meshes,
                                     const std::vector<std::string>& files = {}, const std::string& cacheDir = "",
                                     const ProgressCallback& progress = {}, const CancelFlag* cancel = nullptr);

/// What coseg.json holds beside a run's report for `coseg apply`: "apply"
/// (the model's path and writer, the lowest and highest fit of the set's own
/// shapes, and per shape its name, fit and whether it fits) and
/// "part_names" (docs/output.md).
nlohmann::json applyReportJson(const std::string& modelPath, const CosegModel& model,
                               const std::vector<std::string>& names, const std::vector<AppliedShape>& applied);

}  // namespace coseg
