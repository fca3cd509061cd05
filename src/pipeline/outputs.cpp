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

namespace {

/// What coseg.json records of one shape's labels: its area per label, in
/// the file's units, and its part of clusterAreaShares.
struct ShapeAreas {
  std::vector<double> labelArea, share;
};

ShapeAreas shapeAreas(const Mesh& mesh, const Eigen::VectorXi& labels, int k) {
  ShapeAreas out;
  const Eigen::VectorXd area = triangleAreas(mesh);
  out.labelArea.assign(static_cast<size_t>(std::max(k, 1)), 0.0);
  for (Eigen::Index t = 0; t < area.size(); ++t) {
    const int l = labels[t];
    if (l >= static_cast<int>(out.labelArea.size())) out.labelArea.resize(static_cast<size_t>(l) + 1, 0.0);
    if (l >= 0) out.labelArea[static_cast<size_t>(l)] += area[t];
  }
  for (double& a : out.labelArea) a *= mesh.unit * mesh.unit;  // in the file's units
  out.share = shapeClusterShares(mesh, labels, k);
  return out;
}

int reportedClusters(const CoSegmentation& result, const nlohmann::json& runOptions) {
  return result.clusters > 0 ? result.clusters : runOptions.value("clusters", 0);
}

nlohmann::json reportJson(const std::vector<std::string>& names, const std::vector<Mesh>& meshes,
                          const std::vector<ShapeAreas>& areas, const CoSegmentation& result,
                          const nlohmann::json& runOptions) {
  const int n = static_cast<int>(meshes.size());
  const int k = reportedClusters(result, runOptions);
  nlohmann::json j;
  j["options"] = runOptions;
  j["clusters"] = k;
  j["cluster_count"] = result.clusterCount.candidates.empty() ? nlohmann::json(nullptr)
                                                               : clusterCountJson(result.clusterCount);
  j["shapes"] = nlohmann::json::array();
  std::vector<double> shares(static_cast<size_t>(std::max(k, 0)), 0.0);
  for (int i = 0; i < n; ++i) {
    j["shapes"].push_back({{"name", names[i]},
                           {"source", meshes[i].source},
                           {"faces", meshes[i].inputFaceCount},
                           {"triangles", meshes[i].triangleCount()},
                           {"patches", i < static_cast<int>(result.patchCounts.size()) ? result.patchCounts[i] : 0},
                           {"label_area", areas[i].labelArea},
                           {"defects", describeDefects(meshes[i].defects)}});
    for (size_t l = 0; l < shares.size(); ++l) shares[l] += areas[i].share[l] / static_cast<double>(n);
  }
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

}  // namespace

nlohmann::json runReportJson(const std::vector<std::string>& names, const std::vector<Mesh>& meshes,
                             const CoSegmentation& result, const nlohmann::json& runOptions) {
  const int k = reportedClusters(result, runOptions);
  std::vector<ShapeAreas> areas;
  for (size_t i = 0; i < meshes.size(); ++i) areas.push_back(shapeAreas(meshes[i], result.labels[i], k));
  return reportJson(names, meshes, areas, result, runOptions);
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

// One shape's files in `dir`: its .seg, .ply, and as asked its .obj,
// .conf and coarser levels' .seg.
void writeShapeFiles(const fs::path& dir, const std::string& name, const Mesh& mesh, const Eigen::VectorXi& labels,
                     const OutputOptions& options, const Eigen::VectorXd* confidence) {
  const Eigen::VectorXi faceLabels = toInputFaces(mesh, labels);
  writeSeg((dir / (name + ".seg")).string(), faceLabels);
  writeLabeledPly((dir / (name + ".ply")).string(), mesh, faceLabels);
  if (options.obj) writeLabeledObj((dir / (name + ".obj")).string(), mesh, faceLabels);
  if (confidence) writeConfidence((dir / (name + ".conf")).string(), mesh, *confidence);
  if (options.hierarchy)
    for (size_t l = 0; l + 1 < options.hierarchy->levels.size(); ++l) {
      Eigen::VectorXi coarse = faceLabels;
      for (Eigen::Index f = 0; f < coarse.size(); ++f)
        if (coarse[f] >= 0) coarse[f] = options.hierarchy->parent[l][coarse[f]];
      writeSeg((dir / (name + ".k" + std::to_string(options.hierarchy->levels[l]) + ".seg")).string(), coarse);
    }
}

void putImage(std::string& out, const Image& image) {
  bytes::put<int>(out, image.width), bytes::put<int>(out, image.height);
  bytes::putString(out, std::string(image.rgb.begin(), image.rgb.end()));
}

Image getImage(bytes::Reader& in) {
  Image image;
  image.width = in.get<int>(), image.height = in.get<int>();
  const std::string rgb = in.getString();
  image.rgb.assign(rgb.begin(), rgb.end());
  return image;
}

void putMesh(std::string& out, const Mesh& mesh) {
  bytes::putMatrix(out, mesh.V), bytes::putMatrix(out, mesh.F), bytes::putMatrix(out, mesh.inputFace);
  bytes::put<int>(out, mesh.inputFaceCount), bytes::putString(out, mesh.source);
  bytes::putMatrix(out, mesh.origin), bytes::put<double>(out, mesh.unit);
}

Mesh getMesh(bytes::Reader& in) {
  Mesh mesh;
  mesh.V = in.getMatrix<Eigen::MatrixXd>(), mesh.F = in.getMatrix<Eigen::MatrixXi>();
  mesh.inputFace = in.getMatrix<Eigen::VectorXi>();
  mesh.inputFaceCount = in.get<int>(), mesh.source = in.getString();
  mesh.origin = in.getMatrix<Eigen::RowVector3d>(), mesh.unit = in.get<double>();
  return mesh;
}

// Items owned as `owners` says, each to rank 0 (the others' entries are
// left unspecified).
template <class Put>
std::vector<std::string> toRankZero(const ShapeSpread& spread, const std::vector<int>& owners, const Put& put) {
  std::vector<std::string> items(owners.size());
  for (size_t i = 0; i < owners.size(); ++i)
    if (owners[i] == spread.rank()) put(i, items[i]);
  spread.deliver(owners, std::vector<int>(owners.size(), 0), items);
  return items;
}

// Writes every output of the run into `dir` (an empty folder) and returns
// coseg.json's contents, without writing coseg.json. Collective: each
// shape's files are written by the process that owns it (shapeOwners of
// the triangle counts, as the run spread them), which holds its geometry;
// rank 0 receives each shape's label areas (and, for the renders and the
// report, its tile and mesh) and writes the rest. The others return {}.
nlohmann::json writeRunFiles(const fs::path& dir, const std::vector<std::string>& names, const std::vector<Mesh>& meshes,
                             const CoSegmentation& result, const nlohmann::json& runOptions,
                             const OutputOptions& options, const CancelFlag* cancel) {
  const ShapeSpread& spread = shapeSpread();
  const ShareTopic topic("outputs");
  const int n = static_cast<int>(meshes.size());
  const int k = reportedClusters(result, runOptions);
  std::vector<std::int64_t> faces;
  for (const Mesh& m : meshes) faces.push_back(m.triangleCount());
  const std::vector<int> owners = shapeOwners(faces, spread.ranks());
  const bool render = options.render || options.report;
  std::vector<ShapeAreas> areas(static_cast<size_t>(n));
  std::vector<Image> tiles(render ? static_cast<size_t>(n) : 0);
  runOwned(
      spread, owners,
      [&](size_t i) {
        throwIfCancelled(cancel);
        const Eigen::VectorXd* confidence = i < options.confidence.size() ? &options.confidence[i] : nullptr;
        writeShapeFiles(dir, names[i], meshes[i], result.labels[i], options, confidence);
        areas[i] = shapeAreas(meshes[i], result.labels[i], k);
        if (render) {
          tiles[i] = renderLabeledMesh(meshes[i], result.labels[i], RenderOptions{});
          writePng(tiles[i], (dir / (names[i] + ".png")).string());
        }
      },
      [&](size_t i, std::string& out) {
        bytes::putMatrix(out, Eigen::Map<const Eigen::VectorXd>(areas[i].labelArea.data(),
                                                                 static_cast<Eigen::Index>(areas[i].labelArea.size())));
        bytes::putMatrix(out, Eigen::Map<const Eigen::VectorXd>(areas[i].share.data(),
                                                                 static_cast<Eigen::Index>(areas[i].share.size())));
      },
      [&](size_t i, bytes::Reader& in) {
        const Eigen::VectorXd labelArea = in.getMatrix<Eigen::VectorXd>(), share = in.getMatrix<Eigen::VectorXd>();
        areas[i].labelArea.assign(labelArea.data(), labelArea.data() + labelArea.size());
        areas[i].share.assign(share.data(), share.data() + share.size());
      });
  // Rank 0 draws the contact sheet from every tile, and the report every
  // mesh: those come to it from their owners.
  std::vector<Mesh> received(static_cast<size_t>(n));
  if (spread.ranks() > 1 && render) {
    const auto tileBytes = toRankZero(spread, owners, [&](size_t i, std::string& out) { putImage(out, tiles[i]); });
    const auto meshBytes = options.report ? toRankZero(spread, owners, [&](size_t i, std::string& out) {
      putMesh(out, meshes[i]);
    }) : std::vector<std::string>();
    for (int i = 0; spread.rank() == 0 && i < n; ++i)
      if (owners[i] != 0) {
        bytes::Reader tile(tileBytes[i]);
        tiles[i] = getImage(tile);
        if (!options.report) continue;
        bytes::Reader mesh(meshBytes[i]);
        received[i] = getMesh(mesh);
      }
  }
  if (spread.rank() != 0) return nlohmann::json::object();
  nlohmann::json j = reportJson(names, meshes, areas, result, runOptions);
  if (std::isfinite(options.estimatedPeakMib)) j["estimated_peak_mib"] = options.estimatedPeakMib;
  if (options.model) {
    writeModel((dir / "model.coseg").string(), *options.model);
    j["model"] = "model.coseg";
    j["part_names"] = options.model->names;
  }
  if (options.hierarchy) j["hierarchy"] = hierarchyJson(*options.hierarchy);
  if (options.extra.is_object()) j.update(options.extra);
  if (render) {
    writePng(contactSheet(tiles, names, k), (dir / "contact-sheet.png").string());
    j["contact_sheet"] = "contact-sheet.png";
  }
  throwIfCancelled(cancel);
  if (options.report) {
    ReportData data;
    data.title = "coseg: " + std::to_string(n) + " shapes, k = " + std::to_string(k);
    data.clusters = k;
    if (options.model) data.partNames = options.model->names;
    for (int i = 0; i < n; ++i)
      data.shapes.push_back(ReportShape{names[i], owners[i] == 0 ? &meshes[i] : &received[i], result.labels[i],
                                        names[i] + ".png"});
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

// A fresh staging folder for the outputs of `outDir`: beside it, or
// inside it when its parent cannot be written.
fs::path makeStaging(const std::string& outDir) {
  checkOutputFolder(outDir);
  std::error_code ec;
  const fs::path target = fs::absolute(fs::path(outDir)).lexically_normal();
  const fs::path folder = target.has_filename() ? target : target.parent_path();
  const std::string stagingName = "." + folder.filename().string() + ".coseg-staging-" + std::to_string(::getpid());
  fs::path staging = folder.parent_path() / stagingName;
  fs::remove_all(staging, ec);
  if (!fs::create_directories(staging, ec)) {
    staging = folder / stagingName;
    fs::remove_all(staging, ec);
    fs::create_directories(staging, ec);
  }
  if (ec || !fs::is_directory(staging)) throw IoError(outDir + ": cannot create the staging folder " + staging.string());
  return staging;
}

}  // namespace

nlohmann::json writeRunOutputs(const std::string& outDir, const std::vector<std::string>& names,
                               const std::vector<Mesh>& meshes, const CoSegmentation& result,
                               const nlohmann::json& runOptions, const OutputOptions& options,
                               const CancelFlag* cancel) {
  const ShapeSpread& spread = shapeSpread();
  // Every process has its labels before anything is written (one that
  // failed has ended the job); rank 0 makes the staging folder, and every
  // process writes its shapes' files there.
  std::vector<std::string> where(1);
  {
    const ShareTopic topic("outputs");
    spread.barrier();
    if (spread.rank() == 0) where[0] = makeStaging(outDir).string();
    spread.share({0}, where);
  }
  const fs::path staging = where[0];
  const fs::path target = fs::absolute(fs::path(outDir)).lexically_normal();
  const fs::path folder = target.has_filename() ? target : target.parent_path();
  std::error_code ec;
  try {
    nlohmann::json j = writeRunFiles(staging, names, meshes, result, runOptions, options, cancel);
    if (spread.rank() != 0) return j;
    std::vector<std::string> files{"coseg.json"};
    for (const auto& entry : fs::directory_iterator(staging)) files.push_back(entry.path().filename().string());
    std::sort(files.begin(), files.end());
    j["files"] = files;
    writeFileAtomically((staging / "coseg.json").string(), j.dump(2) + "\n");
    throwIfCancelled(cancel);
    publishRun(staging, folder, files);
    return j;
  } catch (...) {
    if (spread.rank() == 0) fs::remove_all(staging, ec);
    throw;
  }
}

}  // namespace coseg
