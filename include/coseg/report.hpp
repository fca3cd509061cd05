// SPDX-License-Identifier: GPL-3.0-or-later
#pragma once
/// \file report.hpp
/// A self-contained HTML report of a co-segmentation run: the contact sheet, a
/// legend of the clusters with their share of the total surface area, inline
/// SVG plots of the energy, changed area and (with ground truth) accuracy per
/// iteration, a table of every shape's label areas, and an interactive three.js
/// viewer of every shape coloured by label.
///
/// The page opens offline from disk (file://): three.js is inlined as a
/// base64 `data:` URL behind an import map (module scripts loaded from
/// file:// are blocked by Chromium; inline modules and data: imports are not),
/// and the meshes are embedded as base64 typed arrays. When three.js cannot be
/// found the report is still written, with its static parts, and says that the
/// viewer is unavailable.
#include <Eigen/Core>
#include <nlohmann/json.hpp>
#include <string>
#include <vector>

#include "coseg/mesh.hpp"

namespace coseg {

/// One shape of the set.
struct ReportShape {
  /// Shown in the table and the viewer's menu.
  std::string name;
  /// Not owned; must outlive the `writeReport` call. Must not be null.
  const Mesh* mesh = nullptr;
  /// One label per triangle of mesh->F (0..clusters-1, negative = unlabeled).
  Eigen::VectorXi triangleLabels;
  /// The shape's PNG render, relative to the report's folder ("" = none).
  std::string pngFile;
};

/// One iteration of the refinement loop (paper Sec. 5: GMM fit + multi-label
/// graph cut, repeated until the labels settle).
struct ReportIteration {
  /// Total energy of the labeling over the set (paper Eq. 5, summed over the
  /// shapes), any units.
  double energy = 0;
  /// Fraction (0..1) of the set's surface area whose label changed.
  double changedArea = 0;
  /// Labeling accuracy against ground truth (0..1); NaN without ground truth.
  double accuracy = 0;
};

/// Everything the report shows.
struct ReportData {
  std::string title;
  /// Number of clusters (labels 0..clusters-1); >= 1.
  int clusters = 0;
  /// A name per cluster, shown in the legend beside its number (`--names`,
  /// a guided run's parts); empty or "" where unnamed.
  std::vector<std::string> partNames;
  std::vector<ReportShape> shapes;
  std::vector<ReportIteration> iterations;
  /// The contact sheet PNG, relative to the report's folder ("" = none).
  std::string contactSheetFile;
  /// The run's options, shown verbatim.
  nlohmann::json options;
};

/// Options for `writeReport`.
struct ReportOptions {
  /// three.js ES module build to inline (three.module.min.js of the pinned
  /// npm package in report/). Empty: look beside the running executable
  /// (`<exe dir>/three.module.min.js`, then `<exe dir>/../share/coseg/`),
  /// then at the path compiled in as COSEG_THREE_JS (the build tree's
  /// report/node_modules copy).
  std::string threeJsPath;
  /// Cap on the triangles embedded for the viewer over all shapes together;
  /// shapes above their share (this / #shapes, at most
  /// `maxViewerTrianglesPerShape`) are simplified by vertex clustering for
  /// the viewer only (tables and areas always use the full meshes).
  int maxViewerTriangles = 400000;
  int maxViewerTrianglesPerShape = 100000;
};

/// Writes `outDir/report.html` (through a temporary file and a rename),
/// creating outDir if needed. Relative file names in `data` are linked, not
/// checked or copied.
/// \throw InvalidInput if a shape has no mesh, its label count differs from its
///        triangle count, a label is >= clusters, clusters < 1, or the caps are
///        < 1; IoError if the folder or file cannot be written.
void writeReport(const ReportData& data, const std::string& outDir, const ReportOptions& options = {});

/// The three.js file `writeReport` would inline with these options, or "" if
/// none is found.
std::string findThreeJs(const ReportOptions& options = {});

}  // namespace coseg
