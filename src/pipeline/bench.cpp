// SPDX-License-Identifier: GPL-3.0-or-later
#include "coseg/bench.hpp"

#include <tbb/parallel_for.h>

#include <chrono>
#include <algorithm>
#include <cmath>
#include <filesystem>
#include <fstream>
#include <limits>
#include <nlohmann/json.hpp>
#include <sstream>

#include <fmt/format.h>

#include "coseg/dataset.hpp"
#include "coseg/memory.hpp"
#include "coseg/model.hpp"
#include "coseg/errors.hpp"
#include "coseg/eval.hpp"
#include "coseg/labels.hpp"
#include "coseg/outputs.hpp"

namespace coseg {
namespace fs = std::filesystem;

std::map<std::string, double> readPaperTable(const std::string& csvPath) {
  std::ifstream in(csvPath);
  if (!in) throw IoError(csvPath + ": cannot open the paper's table");
  std::map<std::string, double> table;
  std::string line;
  int lineNo = 0;
  while (std::getline(in, line)) {
    ++lineNo;
    if (!line.empty() && line.back() == '\r') line.pop_back();
    if (lineNo == 1 || line.empty()) continue;  // header
    std::istringstream s(line);
    std::string category, dataset, percent;
    if (!std::getline(s, category, ',') || !std::getline(s, dataset, ',') || !std::getline(s, percent))
      throw IoError(csvPath + ": line " + std::to_string(lineNo) + ": expected category,dataset,accuracy_percent");
    try {
      table[category] = std::stod(percent) / 100.0;
    } catch (const std::exception&) {
      throw IoError(csvPath + ": line " + std::to_string(lineNo) + ": '" + percent + "' is not a number");
    }
  }
  return table;
}

namespace {

// The human segmentations of every shape of a category, in shape order.
// \throw IoError naming the first file at fault, in shape order.
std::vector<std::vector<Eigen::VectorXi>> readCategoryHumans(const std::string& humanDir,
                                                              const std::vector<std::string>& meshFiles,
                                                              const std::vector<Mesh>* meshes) {
  std::vector<std::vector<Eigen::VectorXi>> human(meshFiles.size());
  std::vector<std::string> problem(meshFiles.size());
  tbb::parallel_for(std::size_t(0), meshFiles.size(), [&](std::size_t i) {
    try {
      const int faces = meshes ? (*meshes)[i].inputFaceCount : loadMesh(meshFiles[i]).inputFaceCount;
      human[i] = readHumanSegmentations(humanDir, fs::path(meshFiles[i]).stem().string(), faces);
    } catch (const Error& e) {
      problem[i] = e.what();
    }
  });
  for (const std::string& p : problem)
    if (!p.empty()) throw IoError(p);
  return human;
}

}  // namespace

namespace {

/// The coarser level of `labels` that merging the parts of `set` by `merge`
/// asks for, scored against the merged truth.
BenchResult::Coarse scoreCoarseLevel(const LabeledSet& set, const PartMerge& merge, const CosegModel& model,
                                     const std::vector<Eigen::VectorXi>& labels) {
  LabeledSet merged = set;
  mergeParts(merged, merge);
  BenchResult::Coarse out;
  if (merged.labelCount >= model.set.clusters) return out;
  const auto t0 = std::chrono::steady_clock::now();
  const ClusterHierarchy h = clusterHierarchy(model.set, {merged.labelCount});
  std::vector<Eigen::VectorXi> coarse = labels;
  for (Eigen::VectorXi& l : coarse)
    for (Eigen::Index t = 0; t < l.size(); ++t) l[t] = h.parent.front()[l[t]];
  out.seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  out.clusters = h.levels.front();
  const SetScore score = scoreTriangleLabels(merged.meshes, merged.truth, coarse);
  out.accuracy = score.accuracy;
  out.accuracyPerShape = score.accuracyPerShape;
  return out;
}

/// BenchResult's clustersUsed, smallest shares and partsMissing.
void countParts(const LabeledSet& set, const CoSegmentation& result, BenchResult& r) {
  const std::vector<double> shares = clusterAreaShares(set.meshes, result.labels, result.clusters);
  r.clustersUsed = result.clusters - static_cast<int>(vanishedClusters(shares).size());
  std::vector<Eigen::VectorXi> truth;
  for (size_t i = 0; i < set.meshes.size(); ++i) truth.push_back(toTriangles(set.meshes[i], set.truth[i]));
  const std::vector<double> truthShares = clusterAreaShares(set.meshes, truth, set.labelCount);
  r.smallestClusterShare = shares.empty() ? 0.0 : *std::min_element(shares.begin(), shares.end());
  r.smallestTruthShare = 1.0;
  for (double a : truthShares)
    if (a > 0) r.smallestTruthShare = std::min(r.smallestTruthShare, a);
  r.partsMissing = static_cast<int>(vanishedClusters(shares, 0.5 * r.smallestTruthShare).size());
}

}  // namespace

std::vector<std::string> benchCategories(const std::string& dataDir, const std::vector<std::string>& given) {
  std::error_code ec;
  if (!fs::is_directory(dataDir, ec)) throw IoError(dataDir + ": not a folder of categories");
  std::vector<std::string> categories = given;
  if (categories.empty()) {
    for (const auto& e : fs::directory_iterator(dataDir))
      if (e.is_directory() && e.path().filename().string()[0] != '.') categories.push_back(e.path().filename().string());
    std::sort(categories.begin(), categories.end());
  }
  if (categories.empty()) throw IoError(dataDir + ": holds no category folder");
  for (const auto& c : categories)
    if (!fs::is_directory(fs::path(dataDir) / c)) throw IoError((fs::path(dataDir) / c).string() + ": no such category folder");
  return categories;
}

std::vector<BenchResult> runBench(const std::string& dataDir, const BenchOptions& options,
                                  const std::function<void(const BenchResult&)>& onResult,
                                  const ProgressCallback& progress) {
  std::error_code ec;
  const std::vector<std::string> categories = benchCategories(dataDir, options.categories);
  std::map<std::string, double> paper;
  if (!options.paperCsv.empty()) paper = readPaperTable(options.paperCsv);
  std::map<std::string, PartMerge> scheme, levels;
  if (!options.labelScheme.empty()) scheme = readLabelScheme(options.labelScheme);
  if (!options.levelsScheme.empty() && !options.labelScheme.empty())
    throw InvalidInput("--levels-scheme and --label-scheme are two uses of a scheme: give one");
  if (!options.levelsScheme.empty()) levels = readLabelScheme(options.levelsScheme);
  if (options.objective && options.autoClusters)
    throw InvalidInput("--objective measures the objective at the truth's k: not with --auto-k");
  for (const auto& entry : levels)
    if (!fs::is_directory(fs::path(dataDir) / entry.first))
      throw IoError(options.levelsScheme + ": category " + entry.first + " is not a folder of " + dataDir);
  for (const auto& entry : scheme)  // a misspelt category would merge nothing, silently
    if (!fs::is_directory(fs::path(dataDir) / entry.first))
      throw IoError(options.labelScheme + ": category " + entry.first + " is not a folder of " + dataDir);
  if (!options.humanDir.empty()) {
    // Every file once up front (the meshes only for their face counts), so
    // that a bad one refuses the run before any category has run.
    if (!fs::is_directory(options.humanDir, ec)) throw IoError(options.humanDir + ": not a folder of human segmentations");
    for (const auto& category : categories)
      readCategoryHumans(options.humanDir, labeledSetMeshFiles((fs::path(dataDir) / category).string(), options.maxShapes),
                         nullptr);
  }

  std::vector<BenchResult> results;
  for (const auto& category : categories) {
    resetPeakRss();
    const auto t0 = std::chrono::steady_clock::now();
    LabeledSet set = loadLabeledSet((fs::path(dataDir) / category).string(), options.maxShapes);
    if (auto m = scheme.find(category); m != scheme.end()) {
      const std::vector<std::string> missing = mergeParts(set, m->second);
      if (!missing.empty() && options.maxShapes == 0)
        throw IoError(options.labelScheme + ": category " + category + " has no part '" + missing.front() + "'");
    }
    const int n = static_cast<int>(set.meshes.size());
    // Scores a per-triangle labeling of the set (each iteration's accuracy).
    auto score = [&](const std::vector<Eigen::VectorXi>& triangleLabels) {
      return scoreTriangleLabels(set.meshes, set.truth, triangleLabels, set.names);
    };
    RunOptions run = options.run;
    run.clusters = options.autoClusters ? 0 : set.labelCount;
    const auto coarser = levels.find(category);
    CosegModel model;
    CoSegmentation result = coSegment(
        set.meshes, run, [&](const std::vector<Eigen::VectorXi>& l) { return setAccuracy(set.meshes, set.truth, l); },
        progress, set.meshFiles, nullptr, coarser != levels.end() ? &model : nullptr);
    const SetScore final = score(result.labels);
    BenchResult r;
    r.category = category;
    r.shapes = n;
    double faces = 0;
    for (const auto& m : set.meshes) faces += m.inputFaceCount;
    r.faces = faces / std::max(n, 1);
    r.clusters = result.clusters;
    r.truthClusters = set.labelCount;
    r.clusterCount = result.clusterCount;
    countParts(set, result, r);
    r.accuracy = final.accuracy;
    r.accuracyManyToOne = final.accuracyManyToOne;
    r.accuracyPerShape = final.accuracyPerShape;
    r.randIndexError = final.randIndexError;
    r.initialAccuracy = result.initialAccuracy;
    r.seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
    r.peakRssMib = peakRssMib();
    r.stageSeconds = result.seconds;
    r.estimatedPeakMib = static_cast<double>(estimatePeakBytes(set.meshes, run)) / (1 << 20);
    if (!options.humanDir.empty()) {
      const auto human = readCategoryHumans(options.humanDir, set.meshFiles, &set.meshes);
      r.human = scoreTriangleLabels(set.meshes, set.truth, result.labels, set.names, false, human).human;
    }
    if (options.heldOut > 0) r.heldOut = scoreHeldOut(set, run, final, options.heldOut, progress);
    if (coarser != levels.end()) r.coarse = scoreCoarseLevel(set, coarser->second, model, result.labels);
    if (options.objective) r.objective = scoreObjective(set, run, result, final);
    auto p = paper.find(category);
    r.paperAccuracy = p == paper.end() ? std::numeric_limits<double>::quiet_NaN() : p->second;
    results.push_back(r);
    if (onResult) onResult(r);
  }
  return results;
}

std::string benchJsonLine(const BenchResult& r) {
  nlohmann::ordered_json j;
  j["category"] = r.category;
  j["shapes"] = r.shapes;
  j["faces"] = r.faces;
  j["clusters"] = r.clusters;
  j["clusters_used"] = r.clustersUsed;
  j["smallest_cluster_share"] = r.smallestClusterShare;
  j["smallest_truth_share"] = r.smallestTruthShare;
  j["parts_missing"] = r.partsMissing;
  j["truth_clusters"] = r.truthClusters;
  j["cluster_count"] = r.clusterCount.candidates.empty() ? nlohmann::ordered_json(nullptr)
                                                          : nlohmann::ordered_json(clusterCountJson(r.clusterCount));
  j["accuracy"] = r.accuracy;
  j["accuracy_many_to_one"] = r.accuracyManyToOne;
  j["accuracy_per_shape"] = r.accuracyPerShape;
  j["rand_index_error"] = r.randIndexError;
  j["initial_accuracy"] = std::isfinite(r.initialAccuracy) ? nlohmann::ordered_json(r.initialAccuracy) : nlohmann::ordered_json(nullptr);
  j["seconds"] = r.seconds;
  j["peak_rss_mib"] = r.peakRssMib;
  j["estimated_peak_mib"] = r.estimatedPeakMib;
  const StageSeconds& st = r.stageSeconds;
  j["stage_seconds"] = {{"graph", st.graph},     {"descriptors", st.descriptors}, {"patches", st.patches},
                        {"cluster_count", st.clusterCount}, {"initial", st.initial}, {"refine", st.refine},           {"total", st.total}};
  const auto number = [](double x) { return std::isfinite(x) ? nlohmann::ordered_json(x) : nlohmann::ordered_json(nullptr); };
  j["human_segmentations"] = r.human.segmentations;
  j["human_rand_index_error"] = number(r.human.randIndexError);
  j["human_rand_index_error_area"] = number(r.human.randIndexErrorArea);
  j["human_rand_index_error_labels"] = number(r.human.randIndexErrorLabels);
  j["human_cut_discrepancy"] = number(r.human.cutDiscrepancy);
  j["human_hamming_rm"] = number(r.human.hammingRm);
  j["human_hamming_rf"] = number(r.human.hammingRf);
  j["human_hamming"] = number(r.human.hamming);
  j["human_gce"] = number(r.human.gce);
  j["human_lce"] = number(r.human.lce);
  j["coarse"] = r.coarse.clusters == 0 ? nlohmann::ordered_json(nullptr)
                                      : nlohmann::ordered_json{{"clusters", r.coarse.clusters},
                                                               {"accuracy", number(r.coarse.accuracy)},
                                                               {"accuracy_per_shape", number(r.coarse.accuracyPerShape)},
                                                               {"seconds", number(r.coarse.seconds)}};
  const HeldOutScore& h = r.heldOut;
  j["held_out"] = h.shapes == 0 ? nlohmann::ordered_json(nullptr)
                                : nlohmann::ordered_json{{"shapes", h.shapes},
                                                         {"solved_accuracy", number(h.solvedAccuracy)},
                                                         {"together_accuracy", number(h.togetherAccuracy)},
                                                         {"applied_accuracy", number(h.appliedAccuracy)},
                                                         {"apply_seconds_per_shape", number(h.applySecondsPerShape)},
                                                         {"descriptor_seconds_per_shape", number(h.descriptorSecondsPerShape)}};
  const ObjectiveScore& o = r.objective;
  j["objective"] = !o.measured ? nlohmann::ordered_json(nullptr)
                               : nlohmann::ordered_json{{"truth", number(o.truth)},
                                                        {"run", number(o.run)},
                                                        {"truth_better", o.truthBetter()},
                                                        {"from_truth", number(o.fromTruth)},
                                                        {"from_truth_accuracy", number(o.fromTruthAccuracy)},
                                                        {"part_truth", number(o.partTruth)},
                                                        {"part_run", number(o.partRun)},
                                                        {"faces", o.faces},
                                                        {"seconds", number(o.seconds)}};
  return j.dump();
}

namespace {
std::string pct(double v) { return std::isfinite(v) ? fmt::format("{:.1f}", 100 * v) : std::string("-"); }
std::string fixed3(double v) { return std::isfinite(v) ? fmt::format("{:.3f}", v) : std::string("-"); }
}  // namespace

std::string benchTableHeader(bool withPaper, bool withHuman) {
  std::string h = fmt::format("{:<10} {:>6} {:>8} {:>3} {:>4} {:>4} {:>7} {:>9} {:>7} {:>7} {:>8} {:>8}", "category", "shapes",
                              "faces", "k", "used", "miss", "acc%", "acc/sh%", "RIerr%", "init%", "seconds", "MiB");
  if (withPaper) h += fmt::format(" {:>7}", "paper%");
  if (withHuman)
    h += fmt::format(" {:>6} {:>6} {:>6} {:>6} {:>6} {:>6} {:>6}", "hRI%", "hRIa%", "hRIl%", "hCD", "hHD%", "hGCE%",
                     "hLCE%");
  return h;
}

std::string benchTableRow(const BenchResult& r, bool withPaper, bool withHuman) {
  std::string s = fmt::format("{:<10} {:>6} {:>8.0f} {:>3} {:>4} {:>4} {:>7} {:>9} {:>7} {:>7} {:>8.1f} {:>8.0f}", r.category, r.shapes,
                              r.faces, r.clusters > 0 ? std::to_string(r.clusters) : std::string("-"),
                              r.clusters > 0 ? std::to_string(r.clustersUsed) : std::string("-"),
                              std::to_string(r.partsMissing), pct(r.accuracy), pct(r.accuracyPerShape), pct(r.randIndexError),
                              pct(r.initialAccuracy), r.seconds, r.peakRssMib);
  if (withPaper) s += fmt::format(" {:>7}", pct(r.paperAccuracy));
  if (withHuman)
    s += fmt::format(" {:>6} {:>6} {:>6} {:>6} {:>6} {:>6} {:>6}", pct(r.human.randIndexError),
                     pct(r.human.randIndexErrorArea), pct(r.human.randIndexErrorLabels), fixed3(r.human.cutDiscrepancy),
                     pct(r.human.hamming), pct(r.human.gce), pct(r.human.lce));
  return s;
}

std::string benchTableMean(const std::vector<BenchResult>& results, bool withPaper, bool withHuman) {
  BenchResult m;
  m.category = "mean";
  double paperSum = 0;
  int paperCount = 0;
  for (const auto& r : results) {
    m.shapes += r.shapes;
    m.faces += r.faces / results.size();
    m.partsMissing += r.partsMissing;
    m.accuracy += r.accuracy / results.size();
    m.accuracyPerShape += r.accuracyPerShape / results.size();
    m.randIndexError += r.randIndexError / results.size();
    m.initialAccuracy += r.initialAccuracy / results.size();
    m.seconds += r.seconds / results.size();
    m.peakRssMib = std::max(m.peakRssMib, r.peakRssMib);
    if (std::isfinite(r.paperAccuracy)) {
      paperSum += r.paperAccuracy;
      ++paperCount;
    }
  }
  m.paperAccuracy = paperCount ? paperSum / paperCount : std::numeric_limits<double>::quiet_NaN();
  std::vector<HumanScore> human;
  for (const auto& r : results) human.push_back(r.human);
  m.human = meanHumanScore(human);
  return benchTableRow(m, withPaper, withHuman);
}

}  // namespace coseg
