// SPDX-License-Identifier: GPL-3.0-or-later
#include "coseg/outputs.hpp"

#include <malloc.h>
#include <unistd.h>

#include <tbb/parallel_for.h>

#include <algorithm>
#include <cmath>
#include <filesystem>
#include <fstream>
#include <sstream>

#include "coseg/errors.hpp"
#include "coseg/spread.hpp"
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
  // The allocator keeps freed memory mapped, so without the trim the reset
  // peak would start at the last category's high water mark.
  malloc_trim(0);
  std::ofstream out("/proc/self/clear_refs");
  if (out) out << "5";
}

nlohmann::json hierarchyJson(const ClusterHierarchy& h) {
  nlohmann::json merges = nlohmann::json::array();
  for (const auto& m : h.merges) merges.push_back({{"a", m.a}, {"b", m.b}, {"distance", m.distance}});
  return {{"levels", h.levels}, {"parent", h.parent}, {"merges", merges}};
}

Eigen::VectorXd inputFaceConfidence(const Mesh& mesh, const Eigen::VectorXd& confidence) {
  const Eigen::VectorXd area = triangleAreas(mesh);
  Eigen::VectorXd sum = Eigen::VectorXd::Zero(mesh.inputFaceCount), weight = sum, first = sum;
  std::vector<bool> seen(static_cast<size_t>(mesh.inputFaceCount), false);
  for (Eigen::Index t = 0; t < confidence.size(); ++t) {
    const int f = mesh.inputFace[t];
    if (f < 0 || f >= mesh.inputFaceCount) continue;
    if (!seen[f]) first[f] = confidence[t], seen[f] = true;
    sum[f] += area[t] * confidence[t];
    weight[f] += area[t];
  }
  Eigen::VectorXd out(mesh.inputFaceCount);
  for (Eigen::Index f = 0; f < out.size(); ++f) out[f] = weight[f] > 0 ? sum[f] / weight[f] : first[f];
  return out;
}

namespace {
nlohmann::json numberOrNull(double v) { return std::isfinite(v) ? nlohmann::json(v) : nlohmann::json(nullptr); }
}  // namespace

nlohmann::json clusterCountJson(const ClusterCountChoice& choice) {
  nlohmann::json j;
  j["clusters"] = choice.clusters;
  j["criterion"] = clusterCountCriterionName(choice.criterion);
  j["candidates"] = nlohmann::json::array();
  for (const ClusterCountCandidate& c : choice.candidates)
    j["candidates"].push_back({{"clusters", c.clusters},
                               {"score", numberOrNull(c.score)},
                               {"eigengap", numberOrNull(c.eigengap)},
                               {"stability", numberOrNull(c.stability)},
                               {"presence", numberOrNull(c.presence)},
                               {"subset_stability", c.subsetStability}});
  j["eigenvalues"] = choice.eigenvalues;
  return j;
}

nlohmann::json runReportJson(const std::vector<std::string>& names, const std::vector<Mesh>& meshes,
                             const CoSegmentation& result, const nlohmann::json& runOptions) {
  const int n = static_cast<int>(meshes.size());
  const int k = result.clusters > 0 ? result.clusters : runOptions.value("clusters", 0);
  nlohmann::json j;
  j["options"] = runOptions;
  j["clusters"] = k;
  j["cluster_count"] = result.clusterCount.candidates.empty() ? nlohmann::json(nullptr)
                                                               : clusterCountJson(result.clusterCount);
  j["shapes"] = nlohmann::json::array();
  for (int i = 0; i < n; ++i) {
    const Eigen::VectorXd area = triangleAreas(meshes[i]);
    std::vector<double> labelArea(std::max(k, 1), 0.0);
    for (Eigen::Index t = 0; t < area.size(); ++t) {
      const int l = result.labels[i][t];
      if (l >= static_cast<int>(labelArea.size())) labelArea.resize(l + 1, 0.0);
      if (l >= 0) labelArea[l] += area[t];
    }
    for (double& a : labelArea) a *= meshes[i].unit * meshes[i].unit;  // in the file's units
    j["shapes"].push_back({{"name", names[i]},
                           {"source", meshes[i].source},
                           {"faces", meshes[i].inputFaceCount},
                           {"triangles", meshes[i].triangleCount()},
                           {"patches", i < static_cast<int>(result.patchCounts.size()) ? result.patchCounts[i] : 0},
                           {"label_area", labelArea},
                           {"defects", describeDefects(meshes[i].defects)}});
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
                  {"patches", result.seconds.patches}, {"cluster_count", result.seconds.clusterCount},
                  {"initial", result.seconds.initial},
                  {"refine", result.seconds.refine},   {"total", result.seconds.total}};
  j["peak_rss_mib"] = peakRssMib();
  return j;
}

nlohmann::json guidedReportJson(const Guide& guide, const std::vector<std::string>& names, const CoSegmentation& result) {
  nlohmann::json j;
  j["parts"] = guide.partNames;
  const auto number = [](double v) { return std::isfinite(v) ? nlohmann::json(v) : nlohmann::json(nullptr); };
  j["start"] = result.guidedStart;
  j["carry_back"] = {{"clusters", number(result.carryBackClusters)}, {"transfer", number(result.carryBackTransfer)}};
  j["shapes"] = nlohmann::json::array();
  for (size_t i = 0; i < names.size(); ++i) {
    const bool warned = std::find(result.warned.begin(), result.warned.end(), static_cast<int>(i)) != result.warned.end();
    j["shapes"].push_back({{"name", names[i]},
                           {"labels", guide.files[i].empty() ? nlohmann::json(nullptr) : nlohmann::json(guide.files[i])},
                           {"fit", result.fit[i]},
                           {"unlabeled_share", result.unlabeledShare[i]},
                           {"warned", warned}});
  }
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

namespace {

// `<stem>.conf`: one confidence per input face (OutputOptions::confidence).
void writeConfidence(const std::string& path, const Mesh& mesh, const Eigen::VectorXd& confidence) {
  const Eigen::VectorXd perFace = inputFaceConfidence(mesh, confidence);
  std::ostringstream text;
  text.precision(4);
  for (Eigen::Index f = 0; f < perFace.size(); ++f) text << perFace[f] << "\n";
  writeFileAtomically(path, text.str());
}

// Writes every output of the run into `dir` (an empty folder) and returns
// coseg.json's contents, without writing coseg.json.
nlohmann::json writeRunFiles(const fs::path& dir, const std::vector<std::string>& names, const std::vector<Mesh>& meshes,
                             const CoSegmentation& result, const nlohmann::json& runOptions,
                             const OutputOptions& options, const CancelFlag* cancel) {
  const int n = static_cast<int>(meshes.size());
  const int k = result.clusters > 0 ? result.clusters : runOptions.value("clusters", 0);
  tbb::parallel_for(0, n, [&](int i) {
    throwIfCancelled(cancel);
    const Eigen::VectorXi faceLabels = toInputFaces(meshes[i], result.labels[i]);
    writeSeg((dir / (names[i] + ".seg")).string(), faceLabels);
    writeLabeledPly((dir / (names[i] + ".ply")).string(), meshes[i], faceLabels);
    if (options.obj) writeLabeledObj((dir / (names[i] + ".obj")).string(), meshes[i], faceLabels);
    if (i < static_cast<int>(options.confidence.size()))
      writeConfidence((dir / (names[i] + ".conf")).string(), meshes[i], options.confidence[i]);
    if (options.hierarchy)
      for (size_t l = 0; l + 1 < options.hierarchy->levels.size(); ++l) {
        Eigen::VectorXi coarse = faceLabels;
        for (Eigen::Index f = 0; f < coarse.size(); ++f)
          if (coarse[f] >= 0) coarse[f] = options.hierarchy->parent[l][coarse[f]];
        writeSeg((dir / (names[i] + ".k" + std::to_string(options.hierarchy->levels[l]) + ".seg")).string(), coarse);
      }
  });
  nlohmann::json j = runReportJson(names, meshes, result, runOptions);
  if (std::isfinite(options.estimatedPeakMib)) j["estimated_peak_mib"] = options.estimatedPeakMib;
  if (options.model) {
    writeModel((dir / "model.coseg").string(), *options.model);
    j["model"] = "model.coseg";
    j["part_names"] = options.model->names;
  }
  if (options.hierarchy) j["hierarchy"] = hierarchyJson(*options.hierarchy);
  if (options.extra.is_object()) j.update(options.extra);
  if (options.render || options.report) {
    std::vector<Image> tiles(n);
    tbb::parallel_for(0, n, [&](int i) {
      throwIfCancelled(cancel);
      tiles[i] = renderLabeledMesh(meshes[i], result.labels[i], RenderOptions{});
      writePng(tiles[i], (dir / (names[i] + ".png")).string());
    });
    writePng(contactSheet(tiles, names, k), (dir / "contact-sheet.png").string());
    j["contact_sheet"] = "contact-sheet.png";
  }
  throwIfCancelled(cancel);
  if (options.report) {
    ReportData data;
    data.title = "coseg: " + std::to_string(n) + " shapes, k = " + std::to_string(k);
    data.clusters = k;
    if (options.model) data.partNames = options.model->names;
    for (int i = 0; i < n; ++i) data.shapes.push_back(ReportShape{names[i], &meshes[i], result.labels[i], names[i] + ".png"});
    for (const auto& it : result.iterations) data.iterations.push_back(ReportIteration{it.energy, it.changedArea, it.accuracy});
    data.contactSheetFile = "contact-sheet.png";
    data.options = runOptions;
    writeReport(data, dir.string());
    j["report"] = "report.html";
  }
  return j;
}

// The files an earlier run wrote into `dir`: coseg.json's "files", or for a
// coseg.json without them, the files its shapes' names give.
std::vector<std::string> previousRunFiles(const fs::path& dir) {
  std::vector<std::string> files;
  std::error_code ec;
  if (!fs::is_regular_file(dir / "coseg.json", ec)) return files;
  try {
    std::ifstream in(dir / "coseg.json");
    const nlohmann::json j = nlohmann::json::parse(in);
    if (j.contains("files")) return j.at("files").get<std::vector<std::string>>();
    for (const auto& shape : j.at("shapes"))
      for (const char* ext : {".seg", ".ply", ".obj", ".mtl", ".png", ".conf"}) files.push_back(shape.at("name").get<std::string>() + ext);
    files.insert(files.end(), {"contact-sheet.png", "report.html", "model.coseg", "coseg.json"});
  } catch (const std::exception&) {
    files = {"coseg.json"};  // unreadable: only coseg.json is surely ours
  }
  return files;
}

// Only plain names: a "files" entry never reaches outside the folder.
bool plainName(const std::string& name) {
  return !name.empty() && name != "." && name != ".." && name.find('/') == std::string::npos;
}

// Moves the staged run into `target`, replacing the outputs of an earlier
// run there as a whole. A folder that holds nothing else is swapped with
// the staging folder; otherwise the old files go, coseg.json first, and the
// new ones come in, coseg.json last.
void publishRun(const fs::path& staging, const fs::path& target, const std::vector<std::string>& files) {
  std::error_code ec;
  if (!fs::exists(target, ec)) {
    fs::create_directories(target.parent_path(), ec);
    fs::rename(staging, target, ec);
    if (ec) throw IoError(target.string() + ": cannot move the outputs into place (" + ec.message() + ")");
    return;
  }
  const std::vector<std::string> previous = previousRunFiles(target);
  bool onlyOurs = true;
  for (const auto& entry : fs::directory_iterator(target, ec))
    onlyOurs = onlyOurs && std::find(previous.begin(), previous.end(), entry.path().filename().string()) != previous.end();
  if (onlyOurs) {
    const fs::path old = staging.string() + "-old";
    fs::rename(target, old, ec);
    if (!ec) fs::rename(staging, target, ec);
    if (ec) throw IoError(target.string() + ": cannot move the outputs into place (" + ec.message() + ")");
    fs::remove_all(old, ec);
    return;
  }
  fs::remove(target / "coseg.json", ec);
  for (const std::string& name : previous)
    if (plainName(name)) fs::remove(target / name, ec);
  for (const std::string& name : files) {
    if (name == "coseg.json") continue;
    fs::rename(staging / name, target / name, ec);
    if (ec) throw IoError((target / name).string() + ": cannot move into place (" + ec.message() + ")");
  }
  fs::rename(staging / "coseg.json", target / "coseg.json", ec);
  if (ec) throw IoError((target / "coseg.json").string() + ": cannot move into place (" + ec.message() + ")");
  fs::remove_all(staging, ec);
}

}  // namespace

nlohmann::json writeRunOutputs(const std::string& outDir, const std::vector<std::string>& names,
                               const std::vector<Mesh>& meshes, const CoSegmentation& result,
                               const nlohmann::json& runOptions, const OutputOptions& options,
                               const CancelFlag* cancel) {
  // Every process has its labels before anything is written (one that
  // failed has ended the job).
  {
    const ShareTopic topic("outputs");
    shapeSpread().barrier();
  }
  if (shapeSpread().rank() != 0) return nlohmann::json::object();
  checkOutputFolder(outDir);
  std::error_code ec;
  const fs::path target = fs::absolute(fs::path(outDir)).lexically_normal();
  const fs::path folder = target.has_filename() ? target : target.parent_path();
  const std::string stagingName = "." + folder.filename().string() + ".coseg-staging-" + std::to_string(::getpid());
  // Beside the output folder; inside it when its parent cannot be written.
  fs::path staging = folder.parent_path() / stagingName;
  fs::remove_all(staging, ec);
  if (!fs::create_directories(staging, ec)) {
    staging = folder / stagingName;
    fs::remove_all(staging, ec);
    fs::create_directories(staging, ec);
  }
  if (ec || !fs::is_directory(staging)) throw IoError(outDir + ": cannot create the staging folder " + staging.string());
  try {
    nlohmann::json j = writeRunFiles(staging, names, meshes, result, runOptions, options, cancel);
    std::vector<std::string> files{"coseg.json"};
    for (const auto& entry : fs::directory_iterator(staging)) files.push_back(entry.path().filename().string());
    std::sort(files.begin(), files.end());
    j["files"] = files;
    writeFileAtomically((staging / "coseg.json").string(), j.dump(2) + "\n");
    throwIfCancelled(cancel);
    publishRun(staging, folder, files);
    return j;
  } catch (...) {
    fs::remove_all(staging, ec);
    throw;
  }
}

}  // namespace coseg
