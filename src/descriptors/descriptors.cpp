// SPDX-License-Identifier: GPL-3.0-or-later
#include "coseg/descriptors.hpp"

#include <tbb/task_group.h>

#include <exception>
#include <string>

#include "coseg/errors.hpp"
#include "coseg/geodesic.hpp"

namespace coseg {

namespace {

bool sameSampling(const GeodesicSamplingOptions& a, const GeodesicSamplingOptions& b) {
  return a.count == b.count && a.minPerComponent == b.minPerComponent;
}

}  // namespace

namespace {

bool wants(const DescriptorOptions& o, DescriptorKind kind) { return o.compute[static_cast<int>(kind)]; }

/// Appends `values` (#T x m) as columns of one family.
void appendColumns(FaceDescriptors& out, const Eigen::MatrixXd& values, const std::string& name, bool numbered,
                   DescriptorKind kind) {
  const Eigen::Index first = out.values.cols();
  out.values.conservativeResize(values.rows(), first + values.cols());
  out.values.rightCols(values.cols()) = values;
  for (Eigen::Index j = 0; j < values.cols(); ++j) {
    out.names.push_back(numbered ? name + std::to_string(j) : name);
    out.kinds.push_back(kind);
  }
}

/// The geodesic descriptors (AGD, CF, SC) that `o` asks for, from one
/// HeatGeodesics: the conformal factor reuses its Laplacian, and the AGD and
/// the shape contexts share its samples where their options agree.
void geodesicDescriptors(const Mesh& mesh, const DualGraph& dual, const DescriptorOptions& o, Eigen::VectorXd& agd,
                         Eigen::VectorXd& cf, Eigen::MatrixXd& sc) {
  const bool wantAgd = wants(o, DescriptorKind::Agd), wantCf = wants(o, DescriptorKind::ConformalFactor),
             wantSc = wants(o, DescriptorKind::ShapeContext);
  if (!wantAgd && !wantCf && !wantSc) return;
  const HeatGeodesics geodesics(mesh, o.agd.heat);
  const bool sameHeat = o.sc.heat.timeFactor == o.agd.heat.timeFactor;
  tbb::task_group inner;
  if (wantCf) inner.run([&] { cf = conformalFactor(mesh, dual, geodesics, o.cf); });
  try {
    const bool shareSamples = wantAgd && sameHeat && sameSampling(o.sc.sampling, o.agd.sampling);
    if (wantAgd || shareSamples) {
      const GeodesicSamples samples = farthestPointSamples(geodesics, dual, o.agd.sampling);
      agd = averageGeodesicDistance(mesh, dual, samples, o.agd);
      if (wantSc && shareSamples) sc = shapeContexts(mesh, dual, samples, o.sc);
    }
    if (wantSc && !shareSamples)
      sc = sameHeat ? shapeContexts(mesh, dual, geodesics, o.sc) : shapeContexts(mesh, dual, o.sc);
  } catch (...) {
    inner.wait();
    throw;
  }
  inner.wait();  // rethrows the conformal factor's exception, if any
}

}  // namespace

FaceDescriptors computeDescriptors(const Mesh& mesh, const DualGraph& dual, const DescriptorOptions& options) {
  requireGeometry(mesh, "computeDescriptors");
  const int nt = mesh.triangleCount();
  if (dual.nodeCount() != nt)
    throw InvalidInput("computeDescriptors: dual graph has " + std::to_string(dual.nodeCount()) + " nodes, mesh '" +
                       mesh.source + "' has " + std::to_string(nt) + " faces");

  Eigen::VectorXd agd, cf, sdf;
  Eigen::MatrixXd sc, hks;
  // The SDF (ray casting) and the HKS run as their own tasks beside the
  // geodesic chain. Each task stores its own exception; the first in column
  // order is rethrown.
  std::exception_ptr geodesicError, sdfError, hksError;
  tbb::task_group tasks;
  if (wants(options, DescriptorKind::Hks) && options.hks.scales != 0)
    tasks.run([&] {
      try {
        hks = heatKernelSignature(mesh, dual, options.hks);
      } catch (...) {
        hksError = std::current_exception();
      }
    });
  if (wants(options, DescriptorKind::Sdf))
    tasks.run([&] {
      try {
        sdf = shapeDiameter(mesh, dual, options.sdf);
      } catch (...) {
        sdfError = std::current_exception();
      }
    });
  try {
    geodesicDescriptors(mesh, dual, options, agd, cf, sc);
  } catch (...) {
    geodesicError = std::current_exception();
  }
  tasks.wait();
  if (geodesicError) std::rethrow_exception(geodesicError);
  if (sdfError) std::rethrow_exception(sdfError);
  if (hksError) std::rethrow_exception(hksError);

  FaceDescriptors out;
  out.values.resize(nt, 0);
  if (wants(options, DescriptorKind::Agd)) appendColumns(out, agd, "agd", false, DescriptorKind::Agd);
  if (wants(options, DescriptorKind::ConformalFactor)) appendColumns(out, cf, "cf", false, DescriptorKind::ConformalFactor);
  if (wants(options, DescriptorKind::Sdf)) appendColumns(out, sdf, "sdf", false, DescriptorKind::Sdf);
  if (wants(options, DescriptorKind::ShapeContext)) appendColumns(out, sc, "sc", true, DescriptorKind::ShapeContext);
  if (hks.cols() > 0) appendColumns(out, hks, "hks", true, DescriptorKind::Hks);
  if (out.values.cols() == 0)
    throw InvalidInput("computeDescriptors: DescriptorOptions.compute asks for no descriptor of '" + mesh.source + "'");
  return out;
}

}  // namespace coseg
