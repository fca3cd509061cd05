// SPDX-License-Identifier: GPL-3.0-or-later
#include "coseg/pipeline.hpp"

#include <algorithm>
#include <atomic>
#include <chrono>
#include <cmath>
#include <filesystem>
#include <fstream>
#include <iomanip>
#include <limits>
#include <sstream>

#include "coseg/checkpoint.hpp"
#include "coseg/describe_io.hpp"
#include "coseg/dual_graph.hpp"
#include "coseg/errors.hpp"
#include "coseg/model.hpp"
#include "coseg/spread.hpp"
#include "pipeline/each_shape.hpp"
#include "pipeline/fnv.hpp"
#include "pipeline/restarts.hpp"

namespace coseg {
namespace fs = std::filesystem;

namespace {

double secondsSince(std::chrono::steady_clock::time_point t0) {
  return std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
}

std::string lowerExtension(const fs::path& p) {
  std::string e = p.extension().string();
  std::transform(e.begin(), e.end(), e.begin(), [](unsigned char c) { return std::tolower(c); });
  return e;
}

const std::string kMeshExtensions = ".off, .obj, .ply, .stl, .gltf or .glb";

bool isMeshExtension(const std::string& e) {
  return e == ".off" || e == ".obj" || e == ".ply" || e == ".stl" || e == ".gltf" || e == ".glb";
}

/// The entries of a mesh list (`@LIST`): one path per line, blank lines and
/// lines starting with '#' skipped, relative paths taken from the list's
/// folder. \throw IoError naming the list (and the line) at fault.
std::vector<std::string> readMeshList(const std::string& list) {
  std::error_code ec;
  if (!fs::is_regular_file(list, ec)) throw IoError("@" + list + ": no such mesh list");
  std::ifstream in(list);
  if (!in) throw IoError(list + ": cannot open the mesh list for reading");
  std::vector<std::string> entries;
  std::string line;
  for (int number = 1; std::getline(in, line); ++number) {
    while (!line.empty() && std::isspace(static_cast<unsigned char>(line.back()))) line.pop_back();
    const size_t start = line.find_first_not_of(" \t");
    if (start == std::string::npos || line[start] == '#') continue;
    const fs::path entry = fs::path(line.substr(start));
    const std::string path = entry.is_absolute() ? entry.string() : (fs::path(list).parent_path() / entry).string();
    if (!fs::exists(path, ec) || (!fs::is_directory(path, ec) && !isMeshExtension(lowerExtension(path))))
      throw IoError(list + ": line " + std::to_string(number) + ": " + path +
                    (fs::exists(path, ec) ? ": not a mesh file (" + kMeshExtensions + ")" : ": no such file or folder"));
    entries.push_back(path);
  }
  if (in.bad()) throw IoError(list + ": read error");
  if (entries.empty()) throw IoError(list + ": the mesh list names no mesh");
  return entries;
}

}  // namespace

bool naturalLess(const std::string& a, const std::string& b) {
  size_t i = 0, j = 0;
  while (i < a.size() && j < b.size()) {
    if (std::isdigit(static_cast<unsigned char>(a[i])) && std::isdigit(static_cast<unsigned char>(b[j]))) {
      size_t i2 = i, j2 = j;
      while (i2 < a.size() && std::isdigit(static_cast<unsigned char>(a[i2]))) ++i2;
      while (j2 < b.size() && std::isdigit(static_cast<unsigned char>(b[j2]))) ++j2;
      std::string x = a.substr(i, i2 - i), y = b.substr(j, j2 - j);
      x.erase(0, std::min(x.find_first_not_of('0'), x.size()));
      y.erase(0, std::min(y.find_first_not_of('0'), y.size()));
      if (x.size() != y.size()) return x.size() < y.size();
      if (x != y) return x < y;
      i = i2;
      j = j2;
    } else {
      if (a[i] != b[j]) return a[i] < b[j];
      ++i;
      ++j;
    }
  }
  if ((a.size() - i) != (b.size() - j)) return a.size() - i < b.size() - j;
  return a < b;
}

std::vector<std::string> collectMeshFiles(const std::vector<std::string>& inputs) {
  std::vector<std::string> files;
  // A mesh file, or a folder's mesh files in natural name order.
  auto collect = [&files](const std::string& in) {
    std::error_code ec;
    if (!fs::exists(in, ec)) throw IoError(in + ": no such file or folder");
    if (fs::is_directory(in, ec)) {
      std::vector<std::string> found;
      for (const auto& e : fs::directory_iterator(in))
        if (e.is_regular_file() && isMeshExtension(lowerExtension(e.path()))) found.push_back(e.path().string());
      if (found.empty()) throw IoError(in + ": folder holds no mesh file (" + kMeshExtensions + ")");
      std::sort(found.begin(), found.end(), [](const std::string& x, const std::string& y) {
        return naturalLess(fs::path(x).filename().string(), fs::path(y).filename().string());
      });
      files.insert(files.end(), found.begin(), found.end());
    } else {
      if (!isMeshExtension(lowerExtension(in)))
        throw IoError(in + ": unknown mesh extension '" + lowerExtension(in) + "' (expected " + kMeshExtensions + ")");
      files.push_back(in);
    }
  };
  for (const auto& in : inputs) {
    if (!in.empty() && in[0] == '@') {
      // A list names files and folders, not other lists.
      for (const std::string& entry : readMeshList(in.substr(1))) collect(entry);
    } else {
      collect(in);
    }
  }
  return files;
}

std::string defaultDescriptorCacheDir() {
  if (const char* xdg = std::getenv("XDG_CACHE_HOME"); xdg && *xdg) return std::string(xdg) + "/coseg/descriptors";
  if (const char* home = std::getenv("HOME"); home && *home) return std::string(home) + "/.cache/coseg/descriptors";
  return "";
}

std::string descriptorOptionsText(const DescriptorOptions& o) {
  // Every field that changes the values; the cache key hashes this text, so a
  // new option must be added here (and the version bumped when a descriptor's
  // algorithm changes; v3: meshes are in the unit frame, mesh.hpp).
  std::ostringstream s;
  s << std::setprecision(17) << "v3";
  s << " sdf.cone=" << o.sdf.coneAngleDegrees << " sdf.rays=" << o.sdf.rayCount << " sdf.outlier=" << o.sdf.outlierDeviations
    << " sdf.invAngle=" << o.sdf.inverseAngleWeights << " sdf.tnear=" << o.sdf.relativeTnear
    << " sdf.smooth=" << o.sdf.smoothingIterations << " sdf.smoothSigma=" << o.sdf.smoothingRangeSigma
    << " sdf.scale=" << static_cast<int>(o.sdf.scale) << " sdf.log=" << o.sdf.logNormalize << " sdf.logAlpha=" << o.sdf.logAlpha;
  s << " agd.samples=" << o.agd.sampling.count << " agd.minPerComponent=" << o.agd.sampling.minPerComponent
    << " agd.heat=" << o.agd.heat.timeFactor << " agd.norm=" << static_cast<int>(o.agd.normalization);
  s << " cf.boundary=" << static_cast<int>(o.cf.boundary);
  s << " sc.samples=" << o.sc.sampling.count << " sc.minPerComponent=" << o.sc.sampling.minPerComponent
    << " sc.heat=" << o.sc.heat.timeFactor << " sc.bands=" << o.sc.bands << " sc.firstBand=" << o.sc.firstBandEdge
    << " sc.near=" << o.sc.nearCutoff;
  s << " hks.pairs=" << o.hks.eigenpairs << " hks.scales=" << o.hks.scales << " hks.times=" << static_cast<int>(o.hks.times)
    << " hks.tmin=" << o.hks.tMin << " hks.tmax=" << o.hks.tMax;
  s << " compute=";
  for (bool c : o.compute) s << (c ? '1' : '0');
  return s.str();
}

FaceDescriptors cachedDescriptors(const Mesh& mesh, const DualGraph& graph, const DescriptorOptions& options,
                                  const std::string& meshFile, const std::string& cacheDir) {
  if (cacheDir.empty() || meshFile.empty()) return computeDescriptors(mesh, graph, options);
  std::ifstream in(meshFile, std::ios::binary);
  std::ostringstream bytes;
  bytes << in.rdbuf();
  const std::string optionsText = descriptorOptionsText(options);
  const uint64_t key = fnv::hash(optionsText, fnv::hash(bytes.str()));
  std::ostringstream name;
  name << fs::path(meshFile).stem().string() << "-" << std::hex << std::setw(16) << std::setfill('0') << key << ".desc";
  const fs::path file = fs::path(cacheDir) / name.str();
  std::error_code ec;
  if (fs::exists(file, ec)) {
    try {
      std::string storedOptions;
      FaceDescriptors d = readDescriptors(file.string(), &storedOptions);
      if (storedOptions == optionsText && d.values.rows() == mesh.triangleCount()) return d;
    } catch (const IoError&) {
      // A damaged cache entry is recomputed and overwritten.
    }
  }
  FaceDescriptors d = computeDescriptors(mesh, graph, options);
  fs::create_directories(cacheDir, ec);
  try {
    writeDescriptors(file.string(), d, optionsText);
  } catch (const IoError&) {
    // A cache that cannot be written is skipped (coseg run warns of it
    // before the heavy work): the run goes on without it.
  }
  return d;
}

void validateRunOptions(const std::vector<Mesh>& meshes, const RunOptions& options) {
  const int n = static_cast<int>(meshes.size());
  if (n < 2) throw InvalidInput("co-segmentation needs at least 2 shapes, got " + std::to_string(n));
  // With k chosen (-k auto), the smallest candidate must fit.
  RunOptions checked = options;
  if (options.clusters == 0) {
    validateClusterCountOptions(options.clusterCount);
    checked.clusters = options.clusterCount.minClusters;
  }
  validateCommonOptions(checked, 2, "coseg run");
  if (options.restarts < 1) throw InvalidInput("--restarts must be >= 1, got " + std::to_string(options.restarts));
  const int k = checked.clusters;
  if (k > options.patches.patches * n)
    throw InvalidInput("k = " + std::to_string(k) + " parts, but " + std::to_string(n) + " shapes of " +
                       std::to_string(options.patches.patches) + " patches give only " +
                       std::to_string(options.patches.patches * n) + " patches to cluster (raise --patches)");
  for (const auto& m : meshes)
    if (m.triangleCount() < k)
      throw InvalidInput(m.source + ": has " + std::to_string(m.triangleCount()) + " triangles, fewer than k = " +
                         std::to_string(k));
}

DescriptorOptions neededDescriptors(const RunOptions& options) {
  DescriptorOptions d = options.descriptors;
  for (int k = 0; k < kDescriptorKinds; ++k)
    d.compute[k] = d.compute[k] && (options.initial.weights[k] > 0 || options.refine.weights[k] > 0);
  return d;
}

namespace {

// Each mesh is in its own unit frame (mesh.hpp), where its descriptors and
// patches are computed. The set-wide stages weigh faces by area and sum
// edge lengths over all shapes: they see every graph scaled by `scale` =
// its unit over the set's largest, so that the shapes keep the sizes their
// files give them relative to each other (and no value overflows).
void toSetFrame(DualGraph& g, double scale) {
  if (scale == 1) return;
  g.area *= scale * scale;
  g.totalArea *= scale * scale;
  g.centroid *= scale;
  for (DualEdge& e : g.edges) e.length *= scale;
}

std::vector<std::int64_t> triangleCounts(const std::vector<Mesh>& meshes) {
  std::vector<std::int64_t> faces;
  for (const Mesh& m : meshes) faces.push_back(m.triangleCount());
  return faces;
}

/// A prepared shape's descriptors and patches as bytes, and back (the dual
/// graph is rebuilt from the mesh): with `values`, all of them (a
/// checkpoint's); without, what the other processes keep of a shape they
/// do not own: the descriptors' columns and the patch counts.
void putPrepared(std::string& out, const PreparedShape& s, bool values) {
  auto putPatches = [&out, values](const OverSegmentation& p) {
    bytes::putMatrix(out, values ? p.patchOfTriangle : Eigen::VectorXi());
    bytes::put<int>(out, p.patchCount);
  };
  if (values) bytes::putMatrix(out, s.descriptors.values);
  bytes::put<std::int64_t>(out, static_cast<std::int64_t>(s.descriptors.names.size()));
  for (size_t c = 0; c < s.descriptors.names.size(); ++c) {
    bytes::putString(out, s.descriptors.names[c]);
    bytes::put<DescriptorKind>(out, s.descriptors.kinds[c]);
  }
  putPatches(s.patches);
  bytes::put<std::int64_t>(out, static_cast<std::int64_t>(s.restartPatches.size()));
  for (const OverSegmentation& p : s.restartPatches) putPatches(p);
}

void getPrepared(bytes::Reader& in, PreparedShape& s, bool values) {
  if (values) s.descriptors.values = in.getMatrix<Eigen::MatrixXd>();
  const auto columns = in.get<std::int64_t>();
  if (!values) s.descriptors.values.resize(0, columns);
  s.descriptors.names.clear(), s.descriptors.kinds.clear(), s.restartPatches.clear();
  for (std::int64_t c = 0; c < columns; ++c) {
    s.descriptors.names.push_back(in.getString());
    s.descriptors.kinds.push_back(in.get<DescriptorKind>());
  }
  auto getPatches = [&in]() {
    OverSegmentation p;
    p.patchOfTriangle = in.getMatrix<Eigen::VectorXi>();
    p.patchCount = in.get<int>();
    return p;
  };
  s.patches = getPatches();
  const auto restarts = in.get<std::int64_t>();
  for (std::int64_t r = 0; r < restarts; ++r) s.restartPatches.push_back(getPatches());
}

/// Every process receives, of the shapes the others own, their patch
/// counts, their descriptors' columns and their faces' areas (in the set
/// frame): the descriptor values, the triangles' patch ids and the rest of
/// the graph stay on the owner (none elsewhere), which computes what the
/// set-wide stages need of them.
void shareShapes(const ShapeSpread& spread, const std::vector<int>& owners, std::vector<PreparedShape>& shapes) {
  const ShareTopic topic("shapes");
  std::vector<std::string> bytes(shapes.size());
  for (size_t i = 0; i < shapes.size(); ++i)
    if (owners[i] == spread.rank()) {
      putPrepared(bytes[i], shapes[i], false);
      bytes::putMatrix(bytes[i], shapes[i].graph.area);
      bytes::put<double>(bytes[i], shapes[i].graph.totalArea);
      bytes::put<int>(bytes[i], shapes[i].graph.componentCount);
    }
  spread.share(owners, bytes);
  for (size_t i = 0; i < shapes.size(); ++i) {
    if (owners[i] == spread.rank()) continue;
    bytes::Reader in(bytes[i]);
    getPrepared(in, shapes[i], false);
    // A shape another process owns keeps of its graph only what the
    // set-wide stages read: its faces' areas. Its edges, centroids and
    // normals (most of a graph's bytes) are read by its owner's stages.
    shapes[i].graph.area = in.getMatrix<Eigen::VectorXd>();
    shapes[i].graph.totalArea = in.get<double>();
    shapes[i].graph.componentCount = in.get<int>();
  }
}

/// Shape i's descriptors and patches, as a checkpoint keeps them.
std::string shapeFile(int i) { return "shape-" + std::to_string(i) + ".bin"; }

/// Shape i's descriptors and patches from `checkpoint`, if it kept them.
bool resumeShape(const Checkpoint* checkpoint, int i, PreparedShape& s) {
  if (!checkpoint) return false;
  const std::optional<std::string> kept = checkpoint->read(shapeFile(i));
  if (!kept) return false;
  try {
    bytes::Reader in(*kept);
    getPrepared(in, s, true);
    return true;
  } catch (const InvalidInput&) {
    return false;  // cut short: computed again
  }
}

}  // namespace

std::vector<PreparedShape> prepareShapes(const std::vector<Mesh>& meshes, const RunOptions& options,
                                         const ProgressCallback& progress, const std::vector<std::string>& meshFiles,
                                         StageSeconds* seconds, const CancelFlag* cancel, bool withPatches,
                                         const Checkpoint* checkpoint) {
  const int n = static_cast<int>(meshes.size());
  if (!meshFiles.empty() && static_cast<int>(meshFiles.size()) != n)
    throw InvalidInput("prepareShapes: " + std::to_string(meshFiles.size()) + " file names for " + std::to_string(n) + " meshes");
  const auto t0 = std::chrono::steady_clock::now();
  std::vector<PreparedShape> shapes(n);
  const DescriptorOptions descriptorOptions = neededDescriptors(options);
  double largestUnit = 0;
  for (const Mesh& m : meshes) largestUnit = std::max(largestUnit, m.unit);
  std::vector<double> tg(n), td(n), tp(n);
  std::atomic<int> done{0};
  if (progress) progress("shapes", 0, n);
  // With several processes (spread.hpp), each describes and over-segments
  // the shapes it owns, and the others receive them (shareShapes).
  const ShapeSpread& spread = shapeSpread();
  const std::vector<int> owners = shapeOwners(triangleCounts(meshes), spread.ranks());
  // Shapes run in parallel; each stage is deterministic, so order does not matter.
  forEachShape(n, [&](int i) {
    throwIfCancelled(cancel);
    if (owners[i] != spread.rank()) return;  // received from its owner (shareShapes)
    auto a = std::chrono::steady_clock::now();
    shapes[i].graph = buildDualGraph(meshes[i]);
    tg[i] = secondsSince(a);
    if (resumeShape(checkpoint, i, shapes[i])) {
      toSetFrame(shapes[i].graph, meshes[i].unit / largestUnit);
      if (progress) progress("shapes", ++done, n);
      return;
    }
    throwIfCancelled(cancel);
    a = std::chrono::steady_clock::now();
    shapes[i].descriptors = cachedDescriptors(meshes[i], shapes[i].graph, descriptorOptions,
                                              meshFiles.empty() ? std::string() : meshFiles[i], options.descriptorCache);
    td[i] = secondsSince(a);
    throwIfCancelled(cancel);
    a = std::chrono::steady_clock::now();
    // Each restart draws its own patches (docs/defaults.md, "Restarts").
    if (withPatches) shapes[i].patches = overSegment(meshes[i], shapes[i].graph, options.patches, options.seed + static_cast<uint64_t>(i));
    for (int r = 1; withPatches && r < options.restarts; ++r) {
      throwIfCancelled(cancel);
      shapes[i].restartPatches.push_back(overSegment(meshes[i], shapes[i].graph, options.patches,
                                                     restartSeed(options.seed, r) + static_cast<uint64_t>(i)));
    }
    tp[i] = secondsSince(a);
    if (checkpoint) {
      std::string kept;
      putPrepared(kept, shapes[i], true);
      checkpoint->write(shapeFile(i), kept);
    }
    toSetFrame(shapes[i].graph, meshes[i].unit / largestUnit);
    if (progress) progress("shapes", ++done, n);
  });
  if (spread.ranks() > 1) shareShapes(spread, owners, shapes);
  if (seconds) {
    // Per-stage seconds are summed over shapes and scaled to the wall time
    // of the parallel loop, so that the stages add up to it.
    const double wall = secondsSince(t0);
    double g = 0, d = 0, p = 0;
    for (int i = 0; i < n; ++i) {
      g += tg[i];
      d += td[i];
      p += tp[i];
    }
    const double busy = std::max(1e-12, g + d + p);
    seconds->graph = wall * g / busy;
    seconds->descriptors = wall * d / busy;
    seconds->patches = wall * p / busy;
  }
  return shapes;
}

RefineResult refinePrepared(const std::vector<PreparedShape>& prepared, const std::vector<Eigen::VectorXi>& start,
                            const RunOptions& options, const SetScorer& scorer, const CancelFlag* cancel) {
  if (prepared.empty()) throw InvalidInput("refinePrepared: no shapes");
  std::vector<RefineShape> shapes(prepared.size());
  for (size_t i = 0; i < prepared.size(); ++i)
    shapes[i] = RefineShape{&prepared[i].graph, &prepared[i].descriptors.values};
  RefineOptions ro = options.refine;
  ro.columnKinds = prepared[0].descriptors.kinds;
  return refine(shapes, start, options, ro, scorer, cancel);
}

ClusterCountChoice chooseClusterCountPrepared(const std::vector<PreparedShape>& shapes, const RunOptions& options) {
  std::vector<InitialShape> initialShapes(shapes.size());
  for (size_t i = 0; i < shapes.size(); ++i)
    initialShapes[i] = InitialShape{&shapes[i].graph.area, &shapes[i].descriptors, &shapes[i].patches};
  ClusterCountOptions o = options.clusterCount;
  // No candidate may exceed a mesh's triangles (each part needs one).
  for (const PreparedShape& s : shapes) o.maxClusters = std::min<int>(o.maxClusters, s.graph.area.size());
  o.maxClusters = std::max(o.maxClusters, o.minClusters);
  return chooseClusterCount(initialShapes, options, options.initial, o);
}

namespace {

// The set-wide stages, with k chosen first where options.clusters is 0.
CoSegmentation setWideStages(const std::vector<Mesh>& meshes, const std::vector<PreparedShape>& prepared,
                             const RunOptions& options, const SetScorer& scorer, const ProgressCallback& progress,
                             const CancelFlag* cancel, const Checkpoint* checkpoint = nullptr) {
  if (options.clusters > 0) {
    CoSegmentation out = runRestarts(meshes, prepared, options, scorer, progress, cancel, nullptr, checkpoint);
    out.clusters = options.clusters;
    return out;
  }
  const auto t0 = std::chrono::steady_clock::now();
  if (progress) progress("choosing k", 0, 1);
  ClusterCountChoice choice = chooseClusterCountPrepared(prepared, options);
  if (progress) progress("choosing k", 1, 1);
  const double seconds = secondsSince(t0);
  throwIfCancelled(cancel);
  RunOptions chosen = options;
  chosen.clusters = choice.clusters;
  CoSegmentation out = runRestarts(meshes, prepared, chosen, scorer, progress, cancel, nullptr, checkpoint);
  out.clusters = choice.clusters;
  out.clusterCount = std::move(choice);
  out.seconds.clusterCount = seconds;
  return out;
}

}  // namespace

CoSegmentation coSegmentPrepared(const std::vector<Mesh>& meshes, const std::vector<PreparedShape>& prepared,
                                 const RunOptions& options, const SetScorer& scorer, const ProgressCallback& progress,
                                 const CancelFlag* cancel) {
  validateRunOptions(meshes, options);
  return setWideStages(meshes, prepared, options, scorer, progress, cancel);
}

CoSegmentation coSegment(const std::vector<Mesh>& meshes, const RunOptions& options, const SetScorer& scorer,
                         const ProgressCallback& progress, const std::vector<std::string>& meshFiles,
                         const CancelFlag* cancel, CosegModel* model, const Checkpoint* checkpoint) {
  const auto t0 = std::chrono::steady_clock::now();
  validateRunOptions(meshes, options);
  StageSeconds perShape;
  const std::vector<PreparedShape> prepared =
      prepareShapes(meshes, options, progress, meshFiles, &perShape, cancel, true, checkpoint);
  CoSegmentation out = setWideStages(meshes, prepared, options, scorer, progress, cancel, checkpoint);
  out.seconds.graph = perShape.graph;
  out.seconds.descriptors = perShape.descriptors;
  out.seconds.patches = perShape.patches;
  if (model) {
    throwIfCancelled(cancel);
    RunOptions solved = options;  // with the k of the run (chosen, under -k auto)
    solved.clusters = out.clusters;
    *model = buildModel(prepared, out.labels, solved);
  }
  out.seconds.total = secondsSince(t0);
  return out;
}

}  // namespace coseg
