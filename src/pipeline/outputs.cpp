// SPDX-License-Identifier: GPL-3.0-or-later
#include "coseg/outputs.hpp"

#include <unistd.h>

#include <tbb/parallel_for.h>

#include <cmath>
#include <filesystem>
#include <fstream>
#include <sstream>

#include "coseg/errors.hpp"
#include "coseg/labels.hpp"
#include "coseg/render.hpp"
#include "coseg/report.hpp"

namespace coseg {
namespace fs = std::filesystem;

double peakRssMib() {
  std::ifstream in("/proc/self/status");
  std::string line;
  while (std::getline(in, line))
    if (line.rfind("VmHWM:", 0) == 0) return std::stod(line.substr(6)) / 1024.0;
  return 0;
}

void resetPeakRss() {
  std::ofstream out("/proc/self/clear_refs");
  if (out) out << "5";
}

namespace {
nlohmann::json numberOrNull(double v) { return std::isfinite(v) ? nlohmann::json(v) : nlohmann::json(nullptr); }
}  // namespace

nlohmann::json runReportJson(const std::vector<std::string>& names, const std::vector<Mesh>& meshes,
                             const CoSegmentation& result, const nlohmann::json& runOptions) {
  const int n = static_cast<int>(meshes.size());
  const int k = runOptions.value("clusters", 0);
  nlohmann::json j;
  j["options"] = runOptions;
  j["shapes"] = nlohmann::json::array();
  for (int i = 0; i < n; ++i) {
    const Eigen::VectorXd area = triangleAreas(meshes[i]);
    std::vector<double> labelArea(std::max(k, 1), 0.0);
    for (Eigen::Index t = 0; t < area.size(); ++t) {
      const int l = result.labels[i][t];
      if (l >= static_cast<int>(labelArea.size())) labelArea.resize(l + 1, 0.0);
      if (l >= 0) labelArea[l] += area[t];
    }
    j["shapes"].push_back({{"name", names[i]},
                           {"source", meshes[i].source},
                           {"faces", meshes[i].inputFaceCount},
                           {"triangles", meshes[i].triangleCount()},
                           {"patches", i < static_cast<int>(result.patchCounts.size()) ? result.patchCounts[i] : 0},
                           {"label_area", labelArea}});
  }
  const std::vector<double> shares = clusterAreaShares(meshes, result.labels, k);
  const std::vector<int> vanished = vanishedClusters(shares);
  j["cluster_share"] = shares;
  j["clusters_used"] = k - static_cast<int>(vanished.size());
  j["vanished_clusters"] = vanished;
  j["initial_accuracy"] = numberOrNull(result.initialAccuracy);
  j["iterations"] = nlohmann::json::array();
  for (const auto& it : result.iterations)
    j["iterations"].push_back({{"energy", numberOrNull(it.energy)},
                               {"changed_area", numberOrNull(it.changedArea)},
                               {"accuracy", numberOrNull(it.accuracy)},
                               {"active_clusters", it.activeClusters}});
  j["restarts"] = nlohmann::json::array();
  for (const auto& r : result.restarts)
    j["restarts"].push_back({{"seed", r.seed}, {"crease", numberOrNull(r.crease)}, {"energy", numberOrNull(r.energy)}});
  j["chosen_restart"] = result.chosenRestart;
  j["seconds"] = {{"graph", result.seconds.graph},     {"descriptors", result.seconds.descriptors},
                  {"patches", result.seconds.patches}, {"initial", result.seconds.initial},
                  {"refine", result.seconds.refine},   {"total", result.seconds.total}};
  j["peak_rss_mib"] = peakRssMib();
  return j;
}

void checkOutputFolder(const std::string& outDir) {
  if (outDir.empty()) throw IoError("the output folder is an empty path");
  std::error_code ec;
  const fs::path dir = fs::absolute(fs::path(outDir), ec);
  if (ec) throw IoError(outDir + ": cannot resolve the output folder (" + ec.message() + ")");
  const auto status = fs::status(dir, ec);
  if (fs::exists(status)) {
    if (!fs::is_directory(status)) throw IoError(outDir + ": the output folder exists and is not a folder");
    if (::access(dir.c_str(), W_OK | X_OK) != 0) throw IoError(outDir + ": the output folder is not writable");
    return;
  }
  // Not there yet: the nearest existing parent must be a writable folder.
  for (fs::path parent = dir.parent_path();; parent = parent.parent_path()) {
    const auto ps = fs::status(parent, ec);
    if (fs::exists(ps)) {
      if (!fs::is_directory(ps))
        throw IoError(outDir + ": cannot create the output folder (" + parent.string() + " is not a folder)");
      if (::access(parent.c_str(), W_OK | X_OK) != 0)
        throw IoError(outDir + ": cannot create the output folder (" + parent.string() + " is not writable)");
      return;
    }
    if (parent == parent.parent_path()) break;
  }
  throw IoError(outDir + ": cannot create the output folder");
}

nlohmann::json writeRunOutputs(const std::string& outDir, const std::vector<std::string>& names,
                               const std::vector<Mesh>& meshes, const CoSegmentation& result,
                               const nlohmann::json& runOptions, const OutputOptions& options) {
  std::error_code ec;
  fs::create_directories(outDir, ec);
  if (ec || !fs::is_directory(outDir)) throw IoError(outDir + ": cannot create the output folder");
  const int n = static_cast<int>(meshes.size());
  const int k = runOptions.value("clusters", 0);
  std::vector<Eigen::VectorXi> faceLabels(n);
  tbb::parallel_for(0, n, [&](int i) {
    faceLabels[i] = toInputFaces(meshes[i], result.labels[i]);
    writeSeg((fs::path(outDir) / (names[i] + ".seg")).string(), faceLabels[i]);
    writeLabeledPly((fs::path(outDir) / (names[i] + ".ply")).string(), meshes[i], faceLabels[i]);
    if (options.obj) writeLabeledObj((fs::path(outDir) / (names[i] + ".obj")).string(), meshes[i], faceLabels[i]);
  });
  nlohmann::json j = runReportJson(names, meshes, result, runOptions);

  if (options.render || options.report) {
    std::vector<Image> tiles(n);
    tbb::parallel_for(0, n, [&](int i) {
      tiles[i] = renderLabeledMesh(meshes[i], result.labels[i], RenderOptions{});
      writePng(tiles[i], (fs::path(outDir) / (names[i] + ".png")).string());
    });
    writePng(contactSheet(tiles, names, k), (fs::path(outDir) / "contact-sheet.png").string());
    j["contact_sheet"] = "contact-sheet.png";
  }
  if (options.report) {
    ReportData data;
    data.title = "coseg: " + std::to_string(n) + " shapes, k = " + std::to_string(k);
    data.clusters = k;
    for (int i = 0; i < n; ++i) data.shapes.push_back(ReportShape{names[i], &meshes[i], result.labels[i], names[i] + ".png"});
    for (const auto& it : result.iterations) data.iterations.push_back(ReportIteration{it.energy, it.changedArea, it.accuracy});
    data.contactSheetFile = "contact-sheet.png";
    data.options = runOptions;
    writeReport(data, outDir);
    j["report"] = "report.html";
  }
  writeFileAtomically((fs::path(outDir) / "coseg.json").string(), j.dump(2) + "\n");
  return j;
}

}  // namespace coseg
