// SPDX-License-Identifier: GPL-3.0-or-later
#pragma once
/// \file outputs.hpp
/// What `coseg run` writes: per shape `<stem>.seg` (0-based, one label per
/// input face) and `<stem>.ply` (binary, faces coloured by label), and
/// `coseg.json` describing the run. Optionally `<stem>.obj` + `<stem>.mtl`,
/// PNG renders, a contact sheet and `report.html`.
#include <nlohmann/json.hpp>
#include <limits>
#include <string>
#include <vector>

#include "coseg/mesh.hpp"
#include "coseg/model.hpp"
#include "coseg/pipeline.hpp"

namespace coseg {

struct OutputOptions {
  /// Write `<stem>.png` per shape and `contact-sheet.png`.
  bool render = false;
  /// Write `report.html` (implies render).
  bool report = false;
  /// Write `<stem>.obj` with `<stem>.mtl`, one material per part, for tools
  /// that ignore the PLY's face colours.
  bool obj = false;
  /// The run's memory estimate (estimatePeakBytes), in MiB, recorded beside
  /// the measured peak as "estimated_peak_mib"; NaN: not recorded.
  double estimatedPeakMib = std::numeric_limits<double>::quiet_NaN();
  /// When given, written as `model.coseg` (writeModel, model.hpp), and
  /// coseg.json names it ("model") with the part names ("part_names").
  const CosegModel* model = nullptr;
  /// Empty, or per shape, per triangle: a confidence in [0, 1] of each
  /// label, written as `<stem>.conf` (one value per input face, a line
  /// each; a polygon's is the area-weighted mean of its triangles', a face
  /// that loading dropped has 0): `coseg apply`'s.
  std::vector<Eigen::VectorXd> confidence;
  /// When given, the coarser levels of a `-k K1,K2` run (clusterHierarchy,
  /// refine.hpp): per coarser level K, `<stem>.k<K>.seg`, and coseg.json's
  /// "hierarchy" (docs/output.md).
  const ClusterHierarchy* hierarchy = nullptr;
  /// Fields added to coseg.json at its top level (`coseg apply`'s "apply").
  nlohmann::json extra;
};

/// The choice of k as coseg.json records it ("cluster_count", docs/output.md):
/// the k chosen, the criterion, every candidate's scores, the eigenvalues.
nlohmann::json clusterCountJson(const ClusterCountChoice& choice);

/// The record of a run that coseg.json holds (docs/output.md), without the
/// names of the files writeRunOutputs adds: `runOptions` as "options", per
/// shape its faces, triangles, patches and area per label, the clusters
/// used, per iteration and restart the records of `result`, the seconds per
/// stage and the peak memory. Python's `cosegment` returns it as a dict.
nlohmann::json runReportJson(const std::vector<std::string>& names, const std::vector<Mesh>& meshes,
                             const CoSegmentation& result, const nlohmann::json& runOptions);

/// coseg.json's "guided" record of a guided run (coSegmentGuided): the
/// parts, and per shape (named `names`) its label file (null for none),
/// its mean confidence ("fit"), the share of its area like no labeled part
/// ("unlabeled_share") and whether it was warned of.
nlohmann::json guidedReportJson(const Guide& guide, const std::vector<std::string>& names, const CoSegmentation& result);

/// Checks, without writing anything, that `outDir` can take the outputs of a
/// run: it is a writable folder, or it does not exist yet and its nearest
/// existing parent is a writable folder. `coseg run` calls it before any
/// heavy work.
/// \throw IoError naming `outDir` otherwise.
void checkOutputFolder(const std::string& outDir);

/// Writes the outputs of a run into `outDir`, whole or not at all: every file
/// goes into a staging folder beside it (`.<name>.coseg-staging-<pid>`),
/// which is moved into place only when all are written. The outputs of an
/// earlier run in `outDir` (the files its coseg.json lists) are replaced as
/// a whole; other files there are left alone. coseg.json lists the files
/// ("files") and arrives last. `runOptions` is stored as given ("options").
/// \return what coseg.json holds: runReportJson plus the files written
///         ("files", "contact_sheet", "report").
/// \throw IoError if the folder or a file cannot be written; Cancelled when
///        `cancel` is set. Either way the staging folder is removed and
///        `outDir` is as it was.
/// With several processes (spread.hpp), once all have come here, rank 0
/// writes and the others return an empty object.
nlohmann::json writeRunOutputs(const std::string& outDir, const std::vector<std::string>& names,
                               const std::vector<Mesh>& meshes, const CoSegmentation& result,
                               const nlohmann::json& runOptions, const OutputOptions& options = {},
                               const CancelFlag* cancel = nullptr);

/// coseg.json's "hierarchy" (OutputOptions::hierarchy): "levels", "parent"
/// (per level, per fine cluster) and "merges" ({"a", "b", "distance"}).
nlohmann::json hierarchyJson(const ClusterHierarchy& hierarchy);

/// Per-triangle confidences (OutputOptions::confidence) as one per input
/// face: a polygon's is the area-weighted mean of its triangles' (the first
/// triangle's where all are degenerate), a face that loading dropped has 0.
/// \pre confidence.size() == mesh.triangleCount().
Eigen::VectorXd inputFaceConfidence(const Mesh& mesh, const Eigen::VectorXd& confidence);

/// Peak resident memory of this process in MiB (VmHWM), and a reset of that
/// peak where the kernel allows it (so each benchmark category gets its own):
/// freed heap memory is returned to the system first (malloc_trim), so the
/// new peak starts from what is still in use.
double peakRssMib();
void resetPeakRss();

}  // namespace coseg
