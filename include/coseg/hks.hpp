// SPDX-License-Identifier: GPL-3.0-or-later
#pragma once
/// \file hks.hpp
/// The heat kernel signature of Sun, Ovsjanikov, Guibas, "A concise and
/// provably informative multi-scale signature based on heat diffusion",
/// SGP 2009: the heat that stays at a point after time t when a unit of heat
/// is put there (eq. 3),
///
///   HKS(x, t) = k_t(x, x) = sum_i exp(-lambda_i t) phi_i(x)^2,
///
/// from the smallest eigenpairs of the Laplace-Beltrami operator, here the
/// linear finite elements L phi = lambda M phi (L the cotangent stiffness, M
/// the lumped mass, phi^T M phi = 1). Large at the tips of protrusions
/// (heat has nowhere to go), small on flat and saddle regions; intrinsic, so
/// unchanged by bending (pose).
///
/// Scale: the shape is scaled to total area 1 before anything else
/// (equivalently lambda -> lambda A, phi -> phi sqrt(A)), so that t and the
/// values mean the same on a small and a large shape of a family. Each time
/// is then divided by the surface mean of HKS(., t), which is
/// sum_i exp(-lambda_i t) on a unit-area surface (Sun et al., section 5), and
/// the log is taken: ~0 on average at every scale, > 0 at tips, < 0 in
/// concave or central regions. Invariant to rotation, translation and
/// uniform scale.
///
/// Components: each connected component contributes its constant
/// eigenfunction (lambda = 0, phi^2 = 1 / area of the component; added
/// exactly, not computed), so small loose pieces do not take eigenpairs away
/// from the main body. Degenerate triangles are left out of L and M (see
/// geodesic.hpp); vertices that touch only such triangles take the value of
/// the nearest other vertex.
///
/// Per face: the mean of its three vertex values.
#include <Eigen/Core>

#include "coseg/dual_graph.hpp"
#include "coseg/mesh.hpp"

namespace coseg {

/// How the diffusion times are chosen.
enum class HksTimes {
  /// Sun et al.'s range per shape (section 5): `scales` times log-spaced in
  /// [4 ln 10 / lambda_last, 4 ln 10 / lambda_1] on the unit-area shape,
  /// lambda_1 the smallest non-zero and lambda_last the largest eigenvalue
  /// used: at tMax the slowest non-constant mode has decayed to 1e-4, at tMin
  /// the fastest. Default, by measurement (see HeatKernelSignatureOptions).
  FromSpectrum,
  /// The same times for every shape: log-spaced in [tMin, tMax] of the
  /// options, on the unit-area shape.
  FixedOnUnitArea,
};

/// The time range comes from each shape's own spectrum by default: at large t
/// the normalized HKS is 1 + O(exp(-lambda_1 t)), so with one fixed t its
/// spread differs by orders of magnitude between a compact and a long-limbed
/// shape, while 4 ln 10 / lambda_1 pins it to ~1e-4 on each
/// (docs/defaults.md has the measurement).
struct HeatKernelSignatureOptions {
  /// Number of eigenpairs, counting the constant one: the constant
  /// eigenfunction of each component plus the eigenpairs - 1 smallest
  /// non-zero ones. >= 2. 48 as Sun et al.'s range needs (tMin is where
  /// the last mode has decayed to 1e-4, so the truncated sum misses little
  /// of the heat at any time used); the cost grows about linearly with it.
  int eigenpairs = 48;
  /// Number of diffusion times (columns of the result). >= 1; with 1, the
  /// geometric middle of the range.
  int scales = 5;
  HksTimes times = HksTimes::FromSpectrum;
  /// Smallest and largest time of FixedOnUnitArea, in units of the total
  /// area (the shape scaled to area 1); 0 < tMin <= tMax. tMin is the median
  /// of 4 ln 10 / lambda_48 over the meshes above, tMax the best fixed value
  /// measured (see above). Ignored by FromSpectrum.
  double tMin = 0.016;
  double tMax = 0.8;
};

/// The smallest eigenpairs of L phi = lambda M phi on `mesh` scaled to total
/// area 1.
struct LaplacianSpectrum {
  /// k eigenvalues, ascending: one 0 per component, then the smallest
  /// non-zero ones.
  Eigen::VectorXd values;
  /// #V x k eigenvectors, M-orthonormal on the unit-area mesh
  /// (phi_i^T M phi_j = delta_ij with M the lumped mass divided by the total
  /// area); rows of orphan vertices (touching only degenerate triangles) are 0.
  Eigen::MatrixXd vectors;
  /// Number of connected components (through non-degenerate triangles):
  /// the first `components` values are 0 and their vectors the constants
  /// 1 / sqrt(component area) on each component.
  int components = 0;
  /// Total area of the non-degenerate triangles of the input mesh (the
  /// factor that scaled it to area 1).
  double area = 0;
};

/// The constant eigenpair of each component and the `nonConstant` smallest
/// non-zero eigenpairs (fewer when the mesh has fewer vertices), by
/// shift-invert Lanczos (Spectra) on the cotangent Laplacian, or a dense
/// solver on small meshes. Deterministic.
/// \throw InvalidInput if nonConstant < 1 or the mesh has no non-degenerate
///        triangle. \throw SolverError if the factorization fails or Lanczos
///        does not converge.
LaplacianSpectrum laplacianSpectrum(const Mesh& mesh, int nonConstant);

/// #T x S (S = options.scales) heat kernel signature of `mesh`, column s at
/// time t_s (ascending), log of HKS(., t_s) over its surface mean, per face,
/// finite everywhere; one row per triangle in mesh order.
/// \pre dual = buildDualGraph(mesh).
/// \throw InvalidInput on invalid options (eigenpairs < 2, scales < 1,
///        tMin / tMax not in 0 < tMin <= tMax), a dual graph of another size, or
///        a mesh without non-degenerate triangles. \throw SolverError if the
///        eigensolver fails.
Eigen::MatrixXd heatKernelSignature(const Mesh& mesh, const DualGraph& dual,
                                    const HeatKernelSignatureOptions& options = {});

/// The S times (on the unit-area shape) that heatKernelSignature uses with
/// `options` for a shape of this spectrum, ascending.
Eigen::VectorXd heatKernelTimes(const LaplacianSpectrum& spectrum, const HeatKernelSignatureOptions& options = {});

}  // namespace coseg
