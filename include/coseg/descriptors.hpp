// SPDX-License-Identifier: GPL-3.0-or-later
#pragma once
/// \file descriptors.hpp
/// All per-face descriptors of a mesh together (paper, section 4): the
/// intrinsic AGD and conformal factor, the extrinsic SDF and shape contexts,
/// plus any optional extra descriptors. Each descriptor lives in its own
/// header (sdf.hpp, agd.hpp, conformal_factor.hpp, shape_context.hpp); this
/// one gathers them into one #T x d matrix whose columns are grouped by
/// descriptor, which is what the later stages consume.
#include <Eigen/Core>
#include <array>
#include <string>
#include <vector>

#include "coseg/agd.hpp"
#include "coseg/conformal_factor.hpp"
#include "coseg/dual_graph.hpp"
#include "coseg/hks.hpp"
#include "coseg/mesh.hpp"
#include "coseg/sdf.hpp"
#include "coseg/shape_context.hpp"

namespace coseg {

/// The descriptor families; the stage weights of the paper are given per family.
enum class DescriptorKind { Agd = 0, ConformalFactor = 1, Sdf = 2, ShapeContext = 3, Hks = 4, Extra = 5 };
constexpr int kDescriptorKinds = 6;

/// Per-face descriptors of one mesh.
struct FaceDescriptors {
  /// #T x d values, one row per triangle (mesh triangle order).
  Eigen::MatrixXd values;
  /// d column names, e.g. "agd", "cf", "sdf", "sc0", "sc1", ...
  std::vector<std::string> names;
  /// d: the family of each column.
  std::vector<DescriptorKind> kinds;

  int columns() const { return static_cast<int>(values.cols()); }
};

/// Options of every descriptor of `computeDescriptors`.
struct DescriptorOptions {
  AgdOptions agd;
  ConformalFactorOptions cf;
  SdfOptions sdf;
  ShapeContextOptions sc;
  /// Heat kernel signature (beyond the paper; hks.hpp); scales = 0 leaves it out.
  HeatKernelSignatureOptions hks;
  /// Which families to compute, by DescriptorKind (Extra is not computed
  /// here). A run computes only the families its stages give a weight
  /// (neededDescriptors, pipeline.hpp); `coseg describe` computes them all.
  std::array<bool, kDescriptorKinds> compute = {true, true, true, true, true, false};
};

/// The descriptors of one mesh, in this column order, each family only if
/// options.compute asks for it: "agd", "cf", "sdf", "sc0" .. "sc{B-1}" (B =
/// options.sc.bands), "hks0" .. (options.hks.scales columns), with kinds
/// Agd, ConformalFactor, Sdf, ShapeContext, Hks; one row per triangle,
/// finite everywhere. Each family's values do not depend on which others
/// are computed.
///
/// One HeatGeodesics and, when options.agd and options.sc ask for the same
/// heat time and sampling, one set of geodesic samples serve both the AGD and
/// the shape contexts. The SDF, the conformal factor and the geodesic
/// descriptors run as concurrent tasks; each is deterministic, so the result
/// is bit-identical at any thread count.
/// \pre dual = buildDualGraph(mesh).
/// \throw InvalidInput on invalid options, a dual graph of another size, or a
///        mesh without non-degenerate triangles. \throw SolverError.
FaceDescriptors computeDescriptors(const Mesh& mesh, const DualGraph& dual, const DescriptorOptions& options = {});

}  // namespace coseg
