// SPDX-License-Identifier: GPL-3.0-or-later
// `coseg bench --labeled 1|3|strokes`: the guided co-segmentation of every
// category from a fixed choice of labeled shapes, scored by part name on
// the other shapes.
#include <chrono>
#include <cmath>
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
#include "coseg/eval.hpp"
#include "coseg/labels.hpp"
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
                                            std::vector<std::string>* partNames, GuidedStartCache* reuse) {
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
  CoSegmentation r = coSegmentGuided(set.meshes, guide, o, {}, progress, set.meshFiles, nullptr, nullptr, reuse);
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

namespace {

/// One choice's accuracy by part name on the shapes not `labeled`, with no
/// mapping, and the truth parts there that the labels lack.
void scoreChoice(const LabeledSet& set, const std::vector<int>& labeled, const std::vector<Eigen::VectorXi>& labels,
                 const std::vector<std::string>& names, GuidedBenchChoice& c) {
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
      const int truth = set.truth[i][f];
      if (truth < 0) continue;
      total += area[f];
      if (labels[i][f] == truth) right += area[f];
      if (!inLabels[static_cast<size_t>(truth)]) c.missingParts.insert(set.partNames[static_cast<size_t>(truth)]);
    }
    sum += total > 0 ? right / total : 0.0;
    ++others;
  }
  c.accuracy = others > 0 ? sum / others : 0.0;
}

/// The mean Rand index error against the human segmentations on the
/// shapes not `labeled` (labels split into connected pieces, as coseg eval).
double humanError(const LabeledSet& set, const std::vector<int>& labeled, const std::vector<Eigen::VectorXi>& labels,
                  const std::vector<std::vector<Eigen::VectorXi>>& human) {
  double sum = 0;
  int n = 0;
  for (size_t i = 0; i < set.meshes.size(); ++i) {
    if (std::find(labeled.begin(), labeled.end(), static_cast<int>(i)) != labeled.end()) continue;
    sum += scoreAgainstHumans(set.meshes[i], labels[i], human[i]).randIndexError;
    ++n;
  }
  return n > 0 ? sum / n : std::numeric_limits<double>::quiet_NaN();
}

/// The mean, range, missing parts and seconds over a protocol's choices.
void summarize(GuidedBenchResult& out) {
  double sum = 0, human = 0;
  out.accuracyMin = 1, out.accuracyMax = 0;
  for (const GuidedBenchChoice& c : out.choices) {
    sum += c.accuracy;
    human += c.humanRandIndexError / static_cast<double>(out.choices.size());
    out.accuracyMin = std::min(out.accuracyMin, c.accuracy);
    out.accuracyMax = std::max(out.accuracyMax, c.accuracy);
    out.partsMissingFromLabels.insert(c.missingParts.begin(), c.missingParts.end());
  }
  out.accuracy = sum / static_cast<double>(out.choices.size());
  out.humanRandIndexError = human;
}

}  // namespace

std::vector<GuidedBenchResult> runGuidedCategory(const LabeledSet& set, const std::string& category,
                                                 const std::vector<GuidedProtocol>& protocols,
                                                 const BenchOptions& options, const ProgressCallback& progress) {
  const fs::path scratch = fs::temp_directory_path() / fmt::format("coseg-bench-labeled-{}", ::getpid());
  RunOptions run = options.run;
  // A descriptor cache of the bench's own: empty at the first run (cold),
  // filled for the second (warm). Those two are whole runs; the other
  // choices reuse the unsupervised restarts, which do not depend on the labels.
  run.descriptorCache = (scratch / "cache").string();
  std::error_code ec;
  fs::remove_all(run.descriptorCache, ec);
  GuidedStartCache reuse;
  int whole = 0;
  // The benchmark's human segmentations of every shape (BenchOptions::humanDir).
  std::vector<std::vector<Eigen::VectorXi>> human;
  if (!options.humanDir.empty())
    for (size_t i = 0; i < set.meshes.size(); ++i)
      human.push_back(readHumanSegmentations(options.humanDir, set.names[i], set.meshes[i].inputFaceCount));
  std::vector<GuidedBenchResult> results;
  for (GuidedProtocol protocol : protocols) {
    GuidedBenchResult out;
    out.category = category;
    out.protocol = protocol;
    out.shapes = static_cast<int>(set.meshes.size());
    for (const std::vector<int>& labeled : guidedChoices(protocol, out.shapes)) {
      GuidedBenchChoice c;
      for (int i : labeled) c.labeled.push_back(set.names[static_cast<size_t>(i)]);
      const bool timed = whole < 2;
      const auto t0 = std::chrono::steady_clock::now();
      std::vector<std::string> names;
      const std::vector<Eigen::VectorXi> labels = guidedBenchRun(
          set, labeled, protocol, run, (scratch / "labels").string(), progress, nullptr, &names, timed ? nullptr : &reuse);
      c.seconds = secondsSince(t0);
      if (timed) (whole++ == 0 ? out.secondsCold : out.secondsWarm) = c.seconds;
      scoreChoice(set, labeled, labels, names, c);
      if (!human.empty()) c.humanRandIndexError = humanError(set, labeled, labels, human);
      out.choices.push_back(std::move(c));
    }
    summarize(out);
    out.peakRssMib = peakRssMib();
    results.push_back(std::move(out));
  }
  fs::remove_all(scratch, ec);
  // The timings belong to the first protocol, whose first two choices ran whole.
  for (GuidedBenchResult& r : results)
    if (r.secondsCold == 0) r.secondsCold = results.front().secondsCold, r.secondsWarm = results.front().secondsWarm;
  return results;
}

std::vector<GuidedBenchResult> runGuidedBench(const std::string& dataDir, const std::vector<GuidedProtocol>& protocols,
                                              const BenchOptions& options,
                                              const std::function<void(const GuidedBenchResult&)>& onResult,
                                              const ProgressCallback& progress) {
  std::vector<GuidedBenchResult> results;
  for (const std::string& category : benchCategories(dataDir, options.categories)) {
    resetPeakRss();
    const LabeledSet set = loadLabeledSet((fs::path(dataDir) / category).string(), options.maxShapes);
    for (GuidedBenchResult& r : runGuidedCategory(set, category, protocols, options, progress)) {
      if (onResult) onResult(r);
      results.push_back(std::move(r));
    }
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
  j["human_rand_index_error"] =
      std::isfinite(r.humanRandIndexError) ? nlohmann::json(r.humanRandIndexError) : nlohmann::json(nullptr);
  j["seconds_cold"] = r.secondsCold;
  j["seconds_warm"] = r.secondsWarm;
  j["peak_rss_mib"] = r.peakRssMib;
  j["choices"] = nlohmann::json::array();
  for (const GuidedBenchChoice& c : r.choices)
    j["choices"].push_back({{"labeled", c.labeled},
                            {"accuracy", c.accuracy},
                            {"human_rand_index_error", std::isfinite(c.humanRandIndexError)
                                                           ? nlohmann::json(c.humanRandIndexError)
                                                           : nlohmann::json(nullptr)},
                            {"seconds", c.seconds},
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
