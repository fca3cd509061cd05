// SPDX-License-Identifier: GPL-3.0-or-later
// libFuzzer target for the model reader (model.hpp, docs/model.md): the
// input is a model.coseg file. It must parse to a model whose sizes agree,
// which then labels a small fixed shape with one label of its clusters per
// face, or be refused with a coseg::Error.
#include <tbb/global_control.h>

#include <cmath>
#include <cstdint>
#include <cstdio>
#include <cstdlib>
#include <string>

#include "coseg/dual_graph.hpp"
#include "coseg/errors.hpp"
#include "coseg/mesh.hpp"
#include "coseg/model.hpp"

namespace {

[[noreturn]] void broken(const char* what) {
  std::fprintf(stderr, "fuzz_model: result broken: %s\n", what);
  std::abort();
}

/// An octahedron: eight faces, every face a different normal.
const coseg::Mesh& shape() {
  static const coseg::Mesh mesh = coseg::parseMesh(
      "OFF\n6 8 0\n1 0 0\n-1 0 0\n0 1 0\n0 -1 0\n0 0 1\n0 0 -1\n"
      "3 0 2 4\n3 2 1 4\n3 1 3 4\n3 3 0 4\n3 2 0 5\n3 1 2 5\n3 3 1 5\n3 0 3 5\n",
      ".off", "octahedron");
  return mesh;
}

void check(const coseg::CosegModel& m) {
  const auto columns = static_cast<Eigen::Index>(m.columns.size());
  if (m.kinds.size() != m.columns.size() || m.set.scaling.weight.size() != columns) broken("column counts");
  if (m.set.models.empty() || m.set.shapeFits.empty()) broken("empty model");
  if (!m.names.empty() && static_cast<int>(m.names.size()) != m.set.clusters) broken("name count");
  const auto d = static_cast<Eigen::Index>(m.set.scaling.kept.size());
  for (const coseg::ClusterModel& c : m.set.models) {
    if (c.label < 0 || c.label >= m.set.clusters) broken("cluster label");
    if (c.features.dimension() != d) broken("model dimension");
  }
  if (columns > 64 || m.options.iterations > 5) return;  // keep each input's work tiny
  const coseg::DualGraph graph = coseg::buildDualGraph(shape());
  Eigen::MatrixXd features(graph.nodeCount(), columns);
  for (Eigen::Index t = 0; t < features.rows(); ++t)
    for (Eigen::Index c = 0; c < columns; ++c) features(t, c) = std::sin(1.7 * static_cast<double>(t) + static_cast<double>(c));
  coseg::RefineOptions options = m.options.refine;
  options.columnKinds = m.kinds;
  const coseg::LabelsWithConfidence r = coseg::labelWithModel(m.set, {&graph, &features}, m.options, options);
  if (r.labels.size() != graph.nodeCount() || r.confidence.size() != graph.nodeCount()) broken("label count");
  for (Eigen::Index t = 0; t < r.labels.size(); ++t) {
    bool known = false;
    for (const coseg::ClusterModel& c : m.set.models) known = known || c.label == r.labels[t];
    if (!known) broken("a label no cluster has");
    if (!(r.confidence[t] >= 0 && r.confidence[t] <= 1)) broken("confidence out of [0, 1]");
  }
}

}  // namespace

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* bytes, size_t size) {
  static tbb::global_control oneThread(tbb::global_control::max_allowed_parallelism, 1);
  if (size > 200000) return 0;
  const std::string data(reinterpret_cast<const char*>(bytes), size);
  coseg::CosegModel model;
  try {
    model = coseg::parseModel(data, "fuzz.coseg");
  } catch (const coseg::Error&) {
    return 0;
  }
  try {
    check(model);
  } catch (const coseg::Error&) {
    // InvalidInput: options the refinement refuses (a negative smoothness).
  }
  return 0;
}
