// SPDX-License-Identifier: GPL-3.0-or-later
// Heat kernel signature; see include/coseg/hks.hpp.
#include "coseg/hks.hpp"

#include <Eigen/Eigenvalues>
#include <Eigen/SparseCholesky>
#include <Spectra/SymGEigsShiftSolver.h>
#include <Spectra/Util/SimpleRandom.h>
#include <algorithm>
#include <cmath>
#include <limits>
#include <string>
#include <utility>
#include <vector>

#include "coseg/errors.hpp"
#include "descriptors/cotan_laplacian.hpp"

namespace coseg {

namespace {

using Eigen::Index;
using Eigen::MatrixXd;
using Eigen::VectorXd;
using SparseMatrixD = Eigen::SparseMatrix<double>;

// Below this many vertices (beyond 4 per wanted eigenpair), a dense solver is
// both fast (~30 ms) and safer than Lanczos, whose subspace would come close
// to the whole space.
constexpr Index kDenseExtraVertices = 200;

// The shift of the shift-invert solver, on the unit-area shape: negative, so
// that L - sigma M is positive definite, and close to 0 next to the smallest
// non-zero eigenvalues (8 pi for a sphere, 1.7-12 on the PSB shapes, ~1 for
// a 10:1 tube), so that the wanted ones are the best separated of the
// largest eigenvalues 1 / (lambda - sigma) of (L - sigma M)^-1 M.
constexpr double kShift = -1e-2;

// The operators restricted to the vertices that touch a non-degenerate
// triangle, on the shape scaled to unit area.
struct UnitAreaOperators {
  std::vector<int> fullIndex;  // n: the mesh vertex of each reduced vertex
  SparseMatrixD stiffness;     // n x n cotangent stiffness (scale invariant)
  VectorXd mass;               // n lumped mass / total area
  Eigen::VectorXi component;   // n
  VectorXd componentArea;      // per component, fraction of the total area
  double area = 0;             // total area before scaling
};

UnitAreaOperators unitAreaOperators(const detail::CotanOperators& ops) {
  UnitAreaOperators u;
  const int nv = ops.vertexCount;
  std::vector<int> reduced(nv, -1);
  for (int v = 0; v < nv; ++v)
    if (ops.vertexComponent[v] >= 0) {
      reduced[v] = static_cast<int>(u.fullIndex.size());
      u.fullIndex.push_back(v);
    }
  const int n = static_cast<int>(u.fullIndex.size());
  u.area = ops.faceArea.sum();
  u.mass.resize(n);
  u.component.resize(n);
  u.componentArea = VectorXd::Zero(ops.componentCount);
  for (int r = 0; r < n; ++r) {
    const int v = u.fullIndex[r];
    u.mass[r] = ops.mass[v] / u.area;
    u.component[r] = ops.vertexComponent[v];
    u.componentArea[u.component[r]] += u.mass[r];
  }
  std::vector<Eigen::Triplet<double>> triplets;
  triplets.reserve(static_cast<size_t>(ops.stiffness.nonZeros()));
  for (int col = 0; col < ops.stiffness.outerSize(); ++col)
    for (SparseMatrixD::InnerIterator it(ops.stiffness, col); it; ++it)
      triplets.emplace_back(reduced[it.row()], reduced[col], it.value());
  u.stiffness.resize(n, n);
  u.stiffness.setFromTriplets(triplets.begin(), triplets.end());
  return u;
}

// L - sigma M (M diagonal; every vertex has a diagonal entry in L, as it is
// in a triangle).
SparseMatrixD shiftedStiffness(const UnitAreaOperators& u, double sigma) {
  SparseMatrixD A = u.stiffness;
  A.diagonal() -= sigma * u.mass;
  return A;
}

// x <- x minus its M-orthogonal projection on the constants of each
// component (their eigenpairs are known exactly and added separately).
void removeConstants(const UnitAreaOperators& u, double* x) {
  const Index n = u.mass.size();
  VectorXd mean = VectorXd::Zero(u.componentArea.size());
  for (Index r = 0; r < n; ++r) mean[u.component[r]] += u.mass[r] * x[r];
  for (Index r = 0; r < n; ++r) x[r] -= mean[u.component[r]] / u.componentArea[u.component[r]];
}

// y = P (L - sigma M)^-1 x, P the M-orthogonal projection that removes the
// constants and the eigenvectors already found (`found`): Spectra multiplies
// by M first, so the iterated operator is P (L - sigma M)^-1 M, M-self-adjoint,
// with eigenvalues 1 / (lambda - sigma) on the eigenvectors not yet found and
// 0 on the others.
class DeflatedShiftSolve {
 public:
  using Scalar = double;
  explicit DeflatedShiftSolve(const UnitAreaOperators& u) : u_(u) {}
  Index rows() const { return u_.mass.size(); }
  Index cols() const { return u_.mass.size(); }
  // Called by every solver built on this operator: factorizes once per shift.
  void set_shift(double sigma) {
    if (factored_ && sigma == sigma_) return;
    ldlt_.compute(shiftedStiffness(u_, sigma));
    ok_ = ldlt_.info() == Eigen::Success;
    factored_ = true;
    sigma_ = sigma;
  }
  bool ok() const { return ok_; }
  // M-orthonormal columns to project out besides the constants (none: empty).
  void setFound(const MatrixXd& found) { massFound_ = u_.mass.asDiagonal() * found, found_ = found; }
  // x <- P x.
  void project(double* x) const {
    removeConstants(u_, x);
    Eigen::Map<VectorXd> v(x, rows());
    if (found_.cols() > 0) v -= found_ * (massFound_.transpose() * v);
  }
  void perform_op(const double* x, double* y) const {
    Eigen::Map<VectorXd>(y, rows()) = ldlt_.solve(Eigen::Map<const VectorXd>(x, rows()));
    project(y);
  }

 private:
  const UnitAreaOperators& u_;
  Eigen::SimplicialLDLT<SparseMatrixD> ldlt_;
  bool ok_ = false, factored_ = false;
  double sigma_ = 0;
  MatrixXd found_, massFound_;
};

// y = M x, M diagonal.
class MassProduct {
 public:
  using Scalar = double;
  explicit MassProduct(const VectorXd& mass) : mass_(mass) {}
  Index rows() const { return mass_.size(); }
  Index cols() const { return mass_.size(); }
  void perform_op(const double* x, double* y) const {
    Eigen::Map<VectorXd>(y, rows()) = mass_.cwiseProduct(Eigen::Map<const VectorXd>(x, rows()));
  }

 private:
  const VectorXd& mass_;
};

struct NonConstantPairs {
  VectorXd values;   // ascending
  MatrixXd vectors;  // n x k, M-orthonormal
};

// How many of `values` (increasing) from `begin` to keep so that the first
// `count` are kept with the rest of the last one's eigenspace (equal within
// 1e-6 relative): the signature sums phi^2 over each eigenspace, which does
// not depend on the basis the solver happened to find.
Index wholeEigenspaces(const VectorXd& values, Index begin, Index count) {
  if (count <= 0) return count;
  const double last = values[begin + count - 1];
  while (begin + count < values.size() && values[begin + count] <= last * (1 + 1e-6)) ++count;
  return count;
}

// All eigenpairs of the dense problem, via M^-1/2 L M^-1/2; the first
// `components` (the zero eigenvalues, exactly the constants) are dropped.
NonConstantPairs denseNonConstant(const UnitAreaOperators& u, Index count, const Mesh& mesh) {
  const VectorXd invSqrtMass = u.mass.cwiseSqrt().cwiseInverse();
  MatrixXd A = invSqrtMass.asDiagonal() * MatrixXd(u.stiffness) * invSqrtMass.asDiagonal();
  A = 0.5 * (A + A.transpose());
  Eigen::SelfAdjointEigenSolver<MatrixXd> es(A);
  if (es.info() != Eigen::Success)
    throw SolverError("mesh '" + mesh.source + "': dense Laplace-Beltrami eigensolver failed");
  const Index skip = u.componentArea.size();
  count = wholeEigenspaces(es.eigenvalues(), skip, std::min<Index>(count, A.rows() - skip));
  NonConstantPairs out;
  out.values = es.eigenvalues().segment(skip, count);
  out.vectors = invSqrtMass.asDiagonal() * es.eigenvectors().middleCols(skip, count);
  return out;
}

// The `count` largest eigenpairs of the deflated operator (the smallest
// eigenvalues not yet found) by implicitly restarted Lanczos, retried with a
// larger subspace and more iterations if it does not converge.
NonConstantPairs runLanczos(DeflatedShiftSolve& op, const UnitAreaOperators& u, Index count, Index rank,
                            const Mesh& mesh) {
  MassProduct massOp(u.mass);
  using Solver = Spectra::SymGEigsShiftSolver<DeflatedShiftSolve, MassProduct, Spectra::GEigsMode::ShiftInvert>;
  // Spectra's own deterministic start vector, in the deflated space.
  Spectra::SimpleRandom<double> random(0);
  VectorXd start = random.random_vec(u.mass.size());
  op.project(start.data());

  Index ncv = std::min<Index>(rank, std::max<Index>(2 * count + 1, count + 20));
  for (int attempt = 0; attempt < 3; ++attempt, ncv = std::min<Index>(rank, 2 * ncv)) {
    Solver eigs(op, massOp, count, ncv, kShift);
    if (!op.ok())
      throw SolverError("mesh '" + mesh.source + "': factorization of the shifted cotangent Laplacian failed");
    eigs.init(start.data());
    eigs.compute(Spectra::SortRule::LargestMagn, 1000 * (attempt + 1), 1e-10, Spectra::SortRule::SmallestAlge);
    if (eigs.info() != Spectra::CompInfo::Successful) continue;
    NonConstantPairs out;
    out.values = eigs.eigenvalues();
    out.vectors = eigs.eigenvectors();
    // Spectra returns M-orthonormal vectors; renormalize against rounding.
    for (Index i = 0; i < out.vectors.cols(); ++i)
      out.vectors.col(i) /= std::sqrt(out.vectors.col(i).cwiseAbs2().dot(u.mass));
    return out;
  }
  throw SolverError("mesh '" + mesh.source + "': Laplace-Beltrami eigensolver (Lanczos, " + std::to_string(count) +
                    " eigenpairs) did not converge");
}

// Number of eigenvalues of L phi = lambda M phi below tau (Sylvester's law of
// inertia: the negative pivots of an LDL^T of L - tau M), or -1 if the
// factorization meets a zero pivot.
Index eigenvaluesBelow(const UnitAreaOperators& u, double tau) {
  Eigen::SimplicialLDLT<SparseMatrixD> ldlt(shiftedStiffness(u, tau));
  if (ldlt.info() != Eigen::Success) return -1;
  return (ldlt.vectorD().array() < 0).count();
}

NonConstantPairs sortedByValue(const NonConstantPairs& a, const NonConstantPairs& b) {
  const Index k = a.values.size() + b.values.size();
  std::vector<std::pair<double, Index>> order(k);
  for (Index i = 0; i < k; ++i) order[i] = {i < a.values.size() ? a.values[i] : b.values[i - a.values.size()], i};
  std::sort(order.begin(), order.end());
  NonConstantPairs out;
  out.values.resize(k);
  out.vectors.resize(a.vectors.rows(), k);
  for (Index j = 0; j < k; ++j) {
    const Index i = order[j].second;
    out.values[j] = order[j].first;
    out.vectors.col(j) = i < a.values.size() ? a.vectors.col(i) : b.vectors.col(i - a.values.size());
  }
  return out;
}

// Lanczos from one start vector can miss copies of a repeated eigenvalue
// (symmetric shapes: the sphere's 5-fold l = 2, the 2-fold pairs of a shape
// of revolution), which would break the symmetry of the HKS. So the count
// found below a gap is checked against the inertia of L - tau M, and the
// missing eigenpairs are found by Lanczos on the operator deflated by those
// already found.
NonConstantPairs lanczosNonConstant(const UnitAreaOperators& u, Index count, const Mesh& mesh) {
  const Index n = u.mass.size();
  const Index components = u.componentArea.size();
  const Index rank = n - components;
  DeflatedShiftSolve op(u);
  // A few more than asked for, to see the gap above the last one.
  NonConstantPairs pairs = runLanczos(op, u, std::min<Index>(rank / 2, count + 4), rank, mesh);
  for (int round = 0; round < 4; ++round) {
    const Index k = pairs.values.size();
    const double last = pairs.values[std::min<Index>(count, k) - 1];
    Index above = std::min<Index>(count, k);
    while (above < k && pairs.values[above] <= last * (1 + 1e-6)) ++above;
    const double tau = above < k ? 0.5 * (last + pairs.values[above]) : last * (1 + 1e-6);
    const Index foundBelow = std::min<Index>(above, k);
    const Index below = eigenvaluesBelow(u, tau);
    // At most 3 x count pairs in all: an eigenvalue of huge multiplicity
    // (thousands of faces on one edge) would otherwise cost quadratic time.
    const Index missing = std::min<Index>(below < 0 ? 0 : below - components - foundBelow, 3 * count - k);
    if (missing <= 0) break;
    op.setFound(pairs.vectors);
    const NonConstantPairs more =
        runLanczos(op, u, std::min<Index>(missing + 2, (rank - k) / 2), rank - k, mesh);
    pairs = sortedByValue(pairs, more);
  }
  const Index keep = wholeEigenspaces(pairs.values, 0, std::min<Index>(count, pairs.values.size()));
  if (pairs.values.size() > keep) {
    pairs.values.conservativeResize(keep);
    pairs.vectors.conservativeResize(Eigen::NoChange, keep);
  }
  return pairs;
}

LaplacianSpectrum spectrumFrom(const Mesh& mesh, const detail::CotanOperators& ops, int nonConstant) {
  if (ops.componentCount == 0)
    throw InvalidInput("mesh '" + mesh.source + "' has no non-degenerate triangle: heat kernel signature undefined");
  const UnitAreaOperators u = unitAreaOperators(ops);
  const Index n = u.mass.size();
  const Index components = u.componentArea.size();
  const Index count = std::min<Index>(nonConstant, n - components);
  const NonConstantPairs pairs = n <= 4 * count + kDenseExtraVertices ? denseNonConstant(u, count, mesh)
                                                                       : lanczosNonConstant(u, count, mesh);
  LaplacianSpectrum s;
  s.components = static_cast<int>(components);
  s.area = u.area;
  const Index k = components + pairs.values.size();
  s.values = VectorXd::Zero(k);
  s.values.tail(pairs.values.size()) = pairs.values;
  s.vectors = MatrixXd::Zero(ops.vertexCount, k);
  for (Index r = 0; r < n; ++r) {
    const int v = u.fullIndex[r];
    const int c = u.component[r];
    s.vectors(v, c) = 1.0 / std::sqrt(u.componentArea[c]);
    s.vectors.row(v).tail(pairs.values.size()) = pairs.vectors.row(r);
  }
  return s;
}

void validate(const HeatKernelSignatureOptions& o) {
  if (o.eigenpairs < 2)
    throw InvalidInput("heat kernel signature: eigenpairs is " + std::to_string(o.eigenpairs) +
                       ", needs >= 2 (the constant and at least one more)");
  if (o.scales < 1) throw InvalidInput("heat kernel signature: scales is " + std::to_string(o.scales) + ", needs >= 1");
  if (o.times == HksTimes::FixedOnUnitArea && !(o.tMin > 0 && o.tMin <= o.tMax && std::isfinite(o.tMax)))
    throw InvalidInput("heat kernel signature: times [" + std::to_string(o.tMin) + ", " + std::to_string(o.tMax) +
                       "] need 0 < tMin <= tMax (units of the total area)");
}

VectorXd logSpaced(double lo, double hi, int count) {
  VectorXd t(count);
  if (count == 1) {
    t[0] = std::sqrt(lo * hi);
    return t;
  }
  for (int s = 0; s < count; ++s) t[s] = lo * std::pow(hi / lo, static_cast<double>(s) / (count - 1));
  return t;
}

}  // namespace

LaplacianSpectrum laplacianSpectrum(const Mesh& mesh, int nonConstant) {
  if (nonConstant < 1)
    throw InvalidInput("laplacianSpectrum: asked for " + std::to_string(nonConstant) +
                       " non-constant eigenpairs of mesh '" + mesh.source + "', needs >= 1");
  return spectrumFrom(mesh, detail::buildCotanOperators(mesh), nonConstant);
}

Eigen::VectorXd heatKernelTimes(const LaplacianSpectrum& spectrum, const HeatKernelSignatureOptions& options) {
  validate(options);
  if (options.times == HksTimes::FixedOnUnitArea || spectrum.values.size() <= spectrum.components)
    return logSpaced(options.tMin, options.tMax, options.scales);
  // Sun et al., section 5: at tMax the first non-constant term has decayed
  // to 1e-4 of its weight, at tMin the last one.
  const double first = spectrum.values[spectrum.components];
  const double last = spectrum.values[spectrum.values.size() - 1];
  return logSpaced(4 * std::log(10.0) / last, 4 * std::log(10.0) / first, options.scales);
}

Eigen::MatrixXd heatKernelSignature(const Mesh& mesh, const DualGraph& dual,
                                    const HeatKernelSignatureOptions& options) {
  validate(options);
  if (dual.nodeCount() != mesh.triangleCount())
    throw InvalidInput("heatKernelSignature: dual graph has " + std::to_string(dual.nodeCount()) + " nodes, mesh '" +
                       mesh.source + "' has " + std::to_string(mesh.triangleCount()) + " faces");
  const detail::CotanOperators ops = detail::buildCotanOperators(mesh);
  const LaplacianSpectrum spectrum = spectrumFrom(mesh, ops, options.eigenpairs - 1);
  const VectorXd t = heatKernelTimes(spectrum, options);

  // decay(i, s) = exp(-lambda_i t_s); the surface mean of HKS(., t_s) on the
  // unit-area shape is sum_i decay(i, s), since each phi_i^2 integrates to 1.
  const Index k = spectrum.values.size();
  MatrixXd decay(k, options.scales);
  for (int s = 0; s < options.scales; ++s) decay.col(s) = (-spectrum.values * t[s]).array().exp();
  const Eigen::RowVectorXd mean = decay.colwise().sum();
  const MatrixXd hks = spectrum.vectors.cwiseAbs2() * decay;  // #V x S

  const int nv = mesh.vertexCount();
  Eigen::MatrixXd out(mesh.triangleCount(), options.scales);
  for (int s = 0; s < options.scales; ++s) {
    VectorXd vertexValue(nv);
    for (int v = 0; v < nv; ++v)
      // The constant term of the vertex's component keeps the sum > 0.
      vertexValue[v] = ops.vertexComponent[v] < 0 ? std::numeric_limits<double>::quiet_NaN()
                                                  : std::log(hks(v, s) / mean[s]);
    detail::fillOrphans(mesh, ops, vertexValue, false);
    VectorXd faceValue = detail::vertexToFaceMean(mesh.F, vertexValue);
    detail::fillFaceValues(mesh.F, nv, faceValue);
    out.col(s) = faceValue;
  }
  return out;
}

}  // namespace coseg
