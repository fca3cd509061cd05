// SPDX-License-Identifier: GPL-3.0-or-later
// libFuzzer target for the path from a loaded mesh to its descriptors and
// one refinement step (docs/robustness.md): the input is an OFF file of at
// most 200 faces; its dual graph, every descriptor family with cheap options
// and one iteration of the refinement with k = 2 must either succeed with
// well-formed results or throw a coseg::Error.
#include <tbb/global_control.h>

#include <cstdint>
#include <cstdio>
#include <cstdlib>
#include <string>

#include "coseg/descriptors.hpp"
#include "coseg/dual_graph.hpp"
#include "coseg/errors.hpp"
#include "coseg/mesh.hpp"
#include "coseg/refine.hpp"

namespace {

constexpr int kMaxFaces = 200;

[[noreturn]] void broken(const char* what) {
  std::fprintf(stderr, "fuzz_describe: result broken: %s\n", what);
  std::abort();
}

coseg::DescriptorOptions cheapDescriptors() {
  coseg::DescriptorOptions o;
  o.sdf.rayCount = 4;
  o.agd.sampling.count = 4;
  o.sc.sampling.count = 4;
  o.sc.bands = 2;
  o.hks.eigenpairs = 4;
  o.hks.scales = 2;
  return o;
}

void run(const coseg::Mesh& mesh) {
  const coseg::DualGraph dual = coseg::buildDualGraph(mesh);
  if (dual.nodeCount() != mesh.triangleCount()) broken("dual graph size");
  const coseg::FaceDescriptors d = coseg::computeDescriptors(mesh, dual, cheapDescriptors());
  if (d.values.rows() != mesh.triangleCount()) broken("descriptor rows");
  if (static_cast<size_t>(d.values.cols()) != d.names.size() || d.names.size() != d.kinds.size())
    broken("descriptor columns");
  if (!d.values.allFinite()) broken("non-finite descriptor");

  coseg::CommonOptions common;
  common.clusters = 2;
  common.iterations = 1;
  coseg::RefineOptions options;
  options.columnKinds = d.kinds;
  options.weights = {1, 1, 1, 1, 1, 1};
  options.splitMergeCandidates = 0;
  options.contextWeight = 0;
  Eigen::VectorXi initial(mesh.triangleCount());
  for (int t = 0; t < mesh.triangleCount(); ++t) initial[t] = t % 2;
  const coseg::RefineResult r = coseg::refine({{&dual, &d.values}}, {initial}, common, options);
  if (r.labels.size() != 1 || r.labels[0].size() != mesh.triangleCount()) broken("label count");
  for (int t = 0; t < mesh.triangleCount(); ++t)
    if (r.labels[0][t] < 0 || r.labels[0][t] >= common.clusters) broken("label out of range");
}

}  // namespace

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* bytes, size_t size) {
  // One thread: the same work for every input, and no pool per input.
  static tbb::global_control oneThread(tbb::global_control::max_allowed_parallelism, 1);
  if (size > 8192) return 0;
  const std::string data(reinterpret_cast<const char*>(bytes), size);
  coseg::Mesh mesh;
  try {
    mesh = coseg::parseMesh(data, ".off", "fuzz");
  } catch (const coseg::Error&) {
    return 0;
  }
  if (mesh.triangleCount() > kMaxFaces) return 0;  // keep each input's work tiny
  try {
    run(mesh);
  } catch (const coseg::Error&) {
    // InvalidInput (e.g. only degenerate triangles) or SolverError.
  }
  return 0;
}
