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

FaceDescriptors computeDescriptors(const Mesh& mesh, const DualGraph& dual, const DescriptorOptions& options) {
  const int nt = mesh.triangleCount();
  if (dual.nodeCount() != nt)
    throw InvalidInput("computeDescriptors: dual graph has " + std::to_string(dual.nodeCount()) + " nodes, mesh '" +
                       mesh.source + "' has " + std::to_string(nt) + " faces");

  Eigen::VectorXd agd, cf, sdf;
  Eigen::MatrixXd sc, hks;
  // The SDF (ray casting) runs as its own task beside the intrinsic chain;
  // inside the chain, HeatGeodesics factorizes its two matrices side by side,
  // then the conformal factor reuses its Laplacian, and the AGD and the shape
  // contexts share its samples. Each task stores its own exception; the first
  // in column order is rethrown.
  std::exception_ptr geodesicError, sdfError, hksError;
  tbb::task_group tasks;
  if (options.hks.scales != 0)
    tasks.run([&] {
      try {
        hks = heatKernelSignature(mesh, dual, options.hks);
      } catch (...) {
        hksError = std::current_exception();
      }
    });
  tasks.run([&] {
    try {
      sdf = shapeDiameter(mesh, dual, options.sdf);
    } catch (...) {
      sdfError = std::current_exception();
    }
  });
  try {
    const HeatGeodesics geodesics(mesh, options.agd.heat);
    const bool sameHeat = options.sc.heat.timeFactor == options.agd.heat.timeFactor;
    tbb::task_group inner;
    inner.run([&] { cf = conformalFactor(mesh, dual, geodesics, options.cf); });
    try {
      const GeodesicSamples samples = farthestPointSamples(geodesics, dual, options.agd.sampling);
      agd = averageGeodesicDistance(mesh, dual, samples, options.agd);
      if (sameHeat && sameSampling(options.sc.sampling, options.agd.sampling))
        sc = shapeContexts(mesh, dual, samples, options.sc);
      else if (sameHeat)
        sc = shapeContexts(mesh, dual, geodesics, options.sc);
      else
        sc = shapeContexts(mesh, dual, options.sc);
    } catch (...) {
      inner.wait();
      throw;
    }
    inner.wait();  // rethrows the conformal factor's exception, if any
  } catch (...) {
    geodesicError = std::current_exception();
  }
  tasks.wait();
  if (geodesicError) std::rethrow_exception(geodesicError);
  if (sdfError) std::rethrow_exception(sdfError);
  if (hksError) std::rethrow_exception(hksError);

  FaceDescriptors out;
  const int scColumns = static_cast<int>(sc.cols());
  const int hksColumns = static_cast<int>(hks.cols());
  out.values.resize(nt, 3 + scColumns + hksColumns);
  out.values.col(0) = agd;
  out.values.col(1) = cf;
  out.values.col(2) = sdf;
  out.values.middleCols(3, scColumns) = sc;
  out.values.rightCols(hksColumns) = hks;
  out.names = {"agd", "cf", "sdf"};
  out.kinds = {DescriptorKind::Agd, DescriptorKind::ConformalFactor, DescriptorKind::Sdf};
  for (int j = 0; j < scColumns; ++j) {
    out.names.push_back("sc" + std::to_string(j));
    out.kinds.push_back(DescriptorKind::ShapeContext);
  }
  for (int j = 0; j < hksColumns; ++j) {
    out.names.push_back("hks" + std::to_string(j));
    out.kinds.push_back(DescriptorKind::Hks);
  }
  return out;
}

}  // namespace coseg
