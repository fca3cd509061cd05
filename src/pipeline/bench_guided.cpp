// SPDX-License-Identifier: GPL-3.0-or-later
// `coseg bench --labeled 1|3|strokes`: the guided co-segmentation of every
// category from a fixed choice of labeled shapes, scored by part name on
// the other shapes.
#include <chrono>
#include <filesystem>
#include <fstream>
#include <functional>
#include <limits>
#include <queue>
#include <random>

#include <unistd.h>

#include <fmt/format.h>
#include <nlohmann/json.hpp>

#include "coseg/bench.hpp"
#include "coseg/errors.hpp"
#include "coseg/memory.hpp"
#include "coseg/outputs.hpp"

namespace coseg {
namespace fs = std::filesystem;
namespace {

double secondsSince(std::chrono::steady_clock::time_point t0) {
  return std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
}

/// Per triangle, the walk along the surface (centroid steps) from the
/// nearest of `sources`, through the triangles `inside` only.
Eigen::VectorXd walkFrom(const DualGraph& g, const std::vector<int>& sources, const std::vector<bool>& inside) {
  const Eigen::VectorXd step = centroidDistances(g);
  Eigen::VectorXd dist = Eigen::VectorXd::Constant(g.nodeCount(), std::numeric_limits<double>::infinity());
  using Item = std::pair<double, int>;
  std::priority_queue<Item, std::vector<Item>, std::greater<>> queue;
  for (int s : sources) dist[s] = 0, queue.push({0.0, s});
  while (!queue.empty()) {
    const auto [d, t] = queue.top();
    queue.pop();
    if (d > dist[t]) continue;
    for (int j = g.offset[t]; j < g.offset[t + 1]; ++j) {
      const int u = g.neighbor[j];
      const double next = d + step[g.edgeOf[j]];
      if (inside[u] && next < dist[u]) dist[u] = next, queue.push({next, u});
    }
  }
  return dist;
}

}  // namespace

Eigen::VectorXi strokeLabels(const Mesh& mesh, const Eigen::VectorXi& truth, double share) {
  const DualGraph g = buildDualGraph(mesh);
  const Eigen::VectorXi tri = toTriangles(mesh, truth);
  const int n = g.nodeCount();
  Eigen::VectorXi strokes = Eigen::VectorXi::Constant(n, -1);
  const int parts = tri.size() > 0 ? tri.maxCoeff() + 1 : 0;
  for (int p = 0; p < parts; ++p) {
    std::vector<bool> inside(static_cast<size_t>(n), false);
    std::vector<int> boundary, members;
    for (int t = 0; t < n; ++t) {
      if (tri[t] != p) continue;
      inside[static_cast<size_t>(t)] = true;
      members.push_back(t);
      bool edge = g.offset[t + 1] - g.offset[t] < 3;  // an open edge bounds the part too
      for (int j = g.offset[t]; j < g.offset[t + 1]; ++j) edge = edge || tri[g.neighbor[j]] != p;
      if (edge) boundary.push_back(t);
    }
    if (members.empty()) continue;
    if (boundary.empty()) boundary.push_back(members.front());
    // The innermost face: the farthest from the part's boundary.
    const Eigen::VectorXd fromBoundary = walkFrom(g, boundary, inside);
    int innermost = members.front();
    for (int t : members)
      if (std::isfinite(fromBoundary[t]) && fromBoundary[t] > fromBoundary[innermost]) innermost = t;
    const Eigen::VectorXd fromInner = walkFrom(g, {innermost}, inside);
    std::vector<int> order = members;
    std::stable_sort(order.begin(), order.end(), [&](int a, int b) { return fromInner[a] < fromInner[b]; });
    const size_t keep = std::max<size_t>(1, static_cast<size_t>(std::ceil(share * static_cast<double>(members.size()))));
    for (size_t i = 0; i < keep && i < order.size(); ++i) strokes[order[i]] = p;
  }
  return toInputFaces(mesh, strokes);
}

std::vector<std::vector<int>> guidedChoices(GuidedProtocol protocol, int shapes) {
  std::vector<std::vector<int>> out;
  const int groups = protocol == GuidedProtocol::Three ? 5 : 5;
  const int size = protocol == GuidedProtocol::Three ? 3 : 1;
  for (int c = 0; c < groups; ++c) {
    std::vector<int> choice;
    for (int i = 0; i < size; ++i) choice.push_back(c * size + i);
    if (choice.back() >= shapes - 1)
      throw InvalidInput(fmt::format("--labeled: the protocol needs {} shapes and one more to label, the category has {}",
                                     choice.back() + 1, shapes));
    out.push_back(choice);
  }
  return out;
}

std::vector<Eigen::VectorXi> guidedBenchRun(const LabeledSet& set, const std::vector<int>& labeled,
                                            GuidedProtocol protocol, const RunOptions& run, const std::string& folder,
                                            const ProgressCallback& progress, CoSegmentation* result,
                                            std::vector<std::string>* partNames) {
  // The labeled shapes' files, alone in their folder: the run sees nothing else of the truth.
  std::error_code ec;
  fs::remove_all(folder, ec);
  fs::create_directories(folder);
  for (int i : labeled) {
    const Eigen::VectorXi given = protocol == GuidedProtocol::Strokes
                                      ? strokeLabels(set.meshes[i], set.truth[i], kStrokeShare)
                                      : set.truth[i];
    std::ofstream out(fs::path(folder) / (set.names[i] + "_labels.txt"));
    for (size_t p = 0; p < set.partNames.size(); ++p) {
      std::string faces;
      for (Eigen::Index f = 0; f < given.size(); ++f)
        if (given[f] == static_cast<int>(p)) faces += (faces.empty() ? "" : " ") + std::to_string(f + 1);
      if (!faces.empty()) out << set.partNames[p] << "\n" << faces << "\n";
    }
    if (!out) throw IoError(folder + ": cannot write the labeled shapes' files");
  }
  const Guide guide = readGuide({folder}, set.names, set.meshes);
  RunOptions o = run;
  o.clusters = 0;
  CoSegmentation r = coSegmentGuided(set.meshes, guide, o, {}, progress, set.meshFiles);
  fs::remove_all(folder, ec);
  // Per input face, each part as the truth numbers it (-1: a part the truth lacks).
  std::vector<int> truthOf(guide.partNames.size(), -1);
  for (size_t p = 0; p < guide.partNames.size(); ++p)
    for (size_t q = 0; q < set.partNames.size(); ++q)
      if (guide.partNames[p] == set.partNames[q]) truthOf[p] = static_cast<int>(q);
  std::vector<Eigen::VectorXi> labels;
  for (size_t i = 0; i < set.meshes.size(); ++i) {
    Eigen::VectorXi l = toInputFaces(set.meshes[i], r.labels[i]);
    for (Eigen::Index f = 0; f < l.size(); ++f) l[f] = l[f] >= 0 ? truthOf[static_cast<size_t>(l[f])] : -1;
    labels.push_back(std::move(l));
  }
  if (partNames) *partNames = guide.partNames;
  if (result) *result = std::move(r);
  return labels;
}

GuidedBenchResult runGuidedCategory(const LabeledSet& set, const std::string& category, GuidedProtocol protocol,
                                    const BenchOptions& options, const ProgressCallback& progress) {
  GuidedBenchResult out;
  out.category = category;
  out.protocol = protocol;
  out.shapes = static_cast<int>(set.meshes.size());
  const fs::path scratch = fs::temp_directory_path() / fmt::format("coseg-bench-labeled-{}", ::getpid());
  RunOptions run = options.run;
  // Cold: a cache of its own, empty at the first choice; warm: the others.
  run.descriptorCache = (scratch / "cache").string();
  std::error_code ec;
  fs::remove_all(run.descriptorCache, ec);
  for (const std::vector<int>& labeled : guidedChoices(protocol, out.shapes)) {
    GuidedBenchChoice c;
    for (int i : labeled) c.labeled.push_back(set.names[static_cast<size_t>(i)]);
    const auto t0 = std::chrono::steady_clock::now();
    std::vector<std::string> names;
    const std::vector<Eigen::VectorXi> labels =
        guidedBenchRun(set, labeled, protocol, run, (scratch / "labels").string(), progress, nullptr, &names);
    c.seconds = secondsSince(t0);
    // Accuracy by part name on the other shapes, with no mapping.
    double sum = 0;
    int others = 0;
    std::vector<bool> inLabels(set.partNames.size(), false);
    for (const std::string& n : names)
      for (size_t q = 0; q < set.partNames.size(); ++q) inLabels[q] = inLabels[q] || set.partNames[q] == n;
    for (size_t i = 0; i < set.meshes.size(); ++i) {
      if (std::find(labeled.begin(), labeled.end(), static_cast<int>(i)) != labeled.end()) continue;
      const Eigen::VectorXd area = inputFaceAreas(set.meshes[i]);
      double right = 0, total = 0;
      for (Eigen::Index f = 0; f < area.size(); ++f) {
        if (set.truth[i][f] < 0) continue;
        total += area[f];
        if (labels[i][f] == set.truth[i][f]) right += area[f];
        if (!inLabels[static_cast<size_t>(set.truth[i][f])]) c.missingParts.insert(set.partNames[set.truth[i][f]]);
      }
      sum += total > 0 ? right / total : 0.0;
      ++others;
    }
    c.accuracy = others > 0 ? sum / others : 0.0;
    out.choices.push_back(std::move(c));
  }
  fs::remove_all(scratch, ec);
  double sum = 0;
  out.accuracyMin = 1, out.accuracyMax = 0;
  for (const GuidedBenchChoice& c : out.choices) {
    sum += c.accuracy;
    out.accuracyMin = std::min(out.accuracyMin, c.accuracy);
    out.accuracyMax = std::max(out.accuracyMax, c.accuracy);
    out.partsMissingFromLabels.insert(c.missingParts.begin(), c.missingParts.end());
  }
  out.accuracy = sum / static_cast<double>(out.choices.size());
  out.secondsCold = out.choices.front().seconds;
  out.secondsWarm = 0;
  for (size_t i = 1; i < out.choices.size(); ++i) out.secondsWarm += out.choices[i].seconds / (out.choices.size() - 1);
  out.peakRssMib = peakRssMib();
  return out;
}

std::vector<GuidedBenchResult> runGuidedBench(const std::string& dataDir, GuidedProtocol protocol,
                                              const BenchOptions& options,
                                              const std::function<void(const GuidedBenchResult&)>& onResult,
                                              const ProgressCallback& progress) {
  std::vector<GuidedBenchResult> results;
  for (const std::string& category : benchCategories(dataDir, options.categories)) {
    resetPeakRss();
    const LabeledSet set = loadLabeledSet((fs::path(dataDir) / category).string(), options.maxShapes);
    results.push_back(runGuidedCategory(set, category, protocol, options, progress));
    if (onResult) onResult(results.back());
  }
  return results;
}

std::string guidedBenchJsonLine(const GuidedBenchResult& r) {
  nlohmann::json j;
  j["category"] = r.category;
  j["protocol"] = guidedProtocolName(r.protocol);
  j["shapes"] = r.shapes;
  j["accuracy"] = r.accuracy;
  j["accuracy_min"] = r.accuracyMin;
  j["accuracy_max"] = r.accuracyMax;
  j["parts_missing_from_labels"] = r.partsMissingFromLabels;
  j["seconds_cold"] = r.secondsCold;
  j["seconds_warm"] = r.secondsWarm;
  j["peak_rss_mib"] = r.peakRssMib;
  j["choices"] = nlohmann::json::array();
  for (const GuidedBenchChoice& c : r.choices)
    j["choices"].push_back({{"labeled", c.labeled}, {"accuracy", c.accuracy}, {"seconds", c.seconds},
                            {"parts_missing_from_labels", c.missingParts}});
  return j.dump();
}

std::string guidedProtocolName(GuidedProtocol p) {
  switch (p) {
    case GuidedProtocol::One: return "1";
    case GuidedProtocol::Three: return "3";
    case GuidedProtocol::Strokes: return "strokes";
  }
  return "?";
}

GuidedProtocol parseGuidedProtocol(const std::string& text) {
  if (text == "1") return GuidedProtocol::One;
  if (text == "3") return GuidedProtocol::Three;
  if (text == "strokes") return GuidedProtocol::Strokes;
  throw InvalidInput("--labeled " + text + ": expected 1, 3 or strokes");
}

}  // namespace coseg
