// SPDX-License-Identifier: GPL-3.0-or-later
// The Python module `coseg` (docs/python.md): numpy arrays in and out, the
// library's errors as Python exceptions, heavy work without the GIL.
#include <pybind11/stl.h>
#include <tbb/global_control.h>
#include <tbb/info.h>

#include <filesystem>
#include <optional>
#include <string>
#include <type_traits>

#include "convert.hpp"
#include "coseg/descriptors.hpp"
#include "coseg/dual_graph.hpp"
#include "coseg/errors.hpp"
#include "coseg/eval.hpp"
#include "coseg/memory.hpp"
#include "coseg/model.hpp"
#include "coseg/outputs.hpp"
#include "coseg/run_inputs.hpp"
#include "coseg/version.hpp"

namespace coseg::python {
namespace {

/// A path argument: None -> nullopt; str or os.PathLike -> its text.
std::optional<std::string> optionalPath(const py::object& obj) {
  if (obj.is_none()) return std::nullopt;
  return py::str(py::module_::import("os").attr("fspath")(obj)).cast<std::string>();
}

/// Loads the path items (in the worker) and returns every mesh.
std::vector<Mesh> loadItems(std::vector<MeshItem>& items, const CancelFlag* cancel) {
  std::vector<Mesh> meshes;
  for (MeshItem& item : items) {
    throwIfCancelled(cancel);
    if (auto* path = std::get_if<std::string>(&item)) meshes.push_back(loadMesh(*path));
    else meshes.push_back(std::move(std::get<Mesh>(item)));
  }
  return meshes;
}

py::tuple loadMeshPy(const py::object& path) {
  const std::string file = *optionalPath(path);
  Mesh mesh;
  runInterruptibly([&](const CancelFlag*) { mesh = loadMesh(file); });
  return meshArrays(mesh);
}

py::tuple descriptorsPy(const py::object& V, const py::object& F) {
  const Mesh mesh = meshFromArrays(V, F, "descriptors");
  FaceDescriptors d;
  runInterruptibly([&](const CancelFlag*) { d = computeDescriptors(mesh, buildDualGraph(mesh), DescriptorOptions{}); });
  return py::make_tuple(toNumpy(d.values), d.names);
}

py::array_t<double> faceAreasPy(const py::object& mesh) {
  std::vector<MeshItem> items{meshItem(mesh, "mesh")};
  Eigen::VectorXd areas;
  runInterruptibly([&](const CancelFlag* cancel) { areas = inputFaceAreas(loadItems(items, cancel).front()); });
  return toNumpy(areas);
}

struct MethodArgs {
  py::object k;
  std::uint64_t seed;
  std::string preset;
  /// None: the preset's value.
  py::object iterations, restarts, patches, smoothness, splitMerge, context;
  py::object cache, gt, out;
  bool render, report, obj;
  int threads;
  std::vector<std::string> names;
  /// None, or {index or path: int array (-1 free) or a label file}.
  py::object labeled;
};

std::string typeName(const py::object& v) { return py::str(v.get_type().attr("__name__")).cast<std::string>(); }

/// One entry of `labeled=`, read while the GIL is held: a shape by index
/// or by the path or stem it was given as, and an int array (one label
/// per input face, -1 free) or a label file.
struct LabeledItem {
  long long index = -1;
  std::string key, file;
  Eigen::VectorXi array;
};

std::vector<LabeledItem> labeledItems(const py::object& labeled) {
  std::vector<LabeledItem> items;
  if (labeled.is_none()) return items;
  if (!py::isinstance<py::dict>(labeled)) throw InvalidInput("labeled: expected a dict, got " + typeName(labeled));
  for (const auto& entry : labeled.cast<py::dict>()) {
    LabeledItem item;
    const py::object key = py::reinterpret_borrow<py::object>(entry.first);
    const py::object value = py::reinterpret_borrow<py::object>(entry.second);
    if (py::isinstance<py::int_>(key) && !py::isinstance<py::bool_>(key)) item.index = key.cast<long long>();
    else if (py::isinstance<py::str>(key) || py::hasattr(key, "__fspath__")) item.key = *optionalPath(key);
    else throw InvalidInput("labeled: a key must be a shape index or a path, got " + typeName(key));
    if (py::isinstance<py::str>(value) || py::hasattr(value, "__fspath__")) item.file = *optionalPath(value);
    else item.array = intVector(value, "labeled[" + (item.key.empty() ? std::to_string(item.index) : item.key) + "]");
    items.push_back(std::move(item));
  }
  if (items.empty()) throw InvalidInput("labeled: no labeled shape");
  return items;
}

/// The guide of `labeled=` for the run's shapes.
Guide guideOf(const std::vector<LabeledItem>& items, const RunInputs& inputs) {
  const size_t n = inputs.meshes.size();
  std::vector<Eigen::VectorXi> arrays(n);
  std::vector<std::string> files(n);
  bool anyArray = false, anyFile = false;
  for (const LabeledItem& item : items) {
    size_t shape = n;
    if (item.key.empty()) {
      if (item.index < 0 || item.index >= static_cast<long long>(n))
        throw InvalidInput("labeled: shape index " + std::to_string(item.index) + " out of range 0.." +
                           std::to_string(n - 1));
      shape = static_cast<size_t>(item.index);
    } else {
      for (size_t i = 0; i < n && shape == n; ++i)
        if (inputs.files[i] == item.key || inputs.names[i] == item.key) shape = i;
      if (shape == n) throw InvalidInput("labeled: '" + item.key + "' names no input shape");
    }
    const std::string where = "labeled[" + std::to_string(shape) + "]";
    if (arrays[shape].size() > 0 || !files[shape].empty()) throw InvalidInput(where + ": given twice");
    if (!item.file.empty()) {
      files[shape] = item.file;
      anyFile = true;
    } else {
      if (item.array.size() == 0) throw InvalidInput(where + ": an empty labeling");
      arrays[shape] = item.array;
      anyArray = true;
    }
  }
  if (anyArray && anyFile) throw InvalidInput("labeled: give int arrays or label files, not both");
  return anyFile ? readGuideFiles(files, inputs.meshes) : guideFromArrays(arrays, inputs.meshes);
}


/// `out` = v where v is not None: an int for an integral T (not a bool), an
/// int or a float otherwise; named by its keyword in the error.
template <typename T>
void setIfGiven(const py::object& v, const char* keyword, T& out) {
  if (v.is_none()) return;
  const bool isInt = py::isinstance<py::int_>(v) && !py::isinstance<py::bool_>(v);
  if constexpr (std::is_integral_v<T>) {
    if (!isInt) throw InvalidInput(std::string(keyword) + ": expected an int, got " + typeName(v));
  } else {
    if (!isInt && !py::isinstance<py::float_>(v))
      throw InvalidInput(std::string(keyword) + ": expected a number, got " + typeName(v));
  }
  out = v.cast<T>();
}

RunOptions runOptionsFrom(const MethodArgs& a, std::vector<int>& coarser) {
  RunOptions o;
  // The preset first, then the keywords given, as `--preset` and the flags.
  applyPreset(o, parsePreset(a.preset));
  o.seed = a.seed;
  // k: an int, or "auto" / "auto:LO-HI" (or the number as a string), as `-k`;
  // with labeled=, an int or None (the labels name the parts).
  if (!a.labeled.is_none()) {
    if (!a.k.is_none() && (py::isinstance<py::bool_>(a.k) || !py::isinstance<py::int_>(a.k)))
      throw InvalidInput("k: with labeled=, expected an int or None, got " + typeName(a.k));
    o.clusters = a.k.is_none() ? 0 : a.k.cast<int>();
  } else if (a.k.is_none()) {
    throw InvalidInput("k: expected an int or 'auto' / 'auto:LO-HI' (or labeled=), got None");
  } else {
  if (py::isinstance<py::bool_>(a.k) || !(py::isinstance<py::int_>(a.k) || py::isinstance<py::str>(a.k)))
    throw InvalidInput("k: expected an int or 'auto' / 'auto:LO-HI', got " +
                       typeName(a.k));
  const std::string text =
      py::isinstance<py::str>(a.k) ? a.k.cast<std::string>() : py::str(a.k).cast<std::string>();
  const ClusterArgument k = parseClusterArgument(text, "k =");
  coarser = k.coarser;
  o.clusters = k.clusters;
  o.clusterCount.minClusters = k.minClusters;
  o.clusterCount.maxClusters = k.maxClusters;
  }
  setIfGiven(a.iterations, "iterations", o.iterations);
  setIfGiven(a.restarts, "restarts", o.restarts);
  setIfGiven(a.patches, "patches", o.patches.patches);
  setIfGiven(a.smoothness, "smoothness", o.refine.smoothness);
  setIfGiven(a.splitMerge, "split_merge", o.refine.splitMergeCandidates);
  setIfGiven(a.context, "context", o.refine.contextWeight);
  o.descriptorCache = optionalPath(a.cache).value_or("");
  return o;
}

py::tuple cosegmentPy(const py::sequence& meshes, const MethodArgs& a) {
  if (py::isinstance<py::str>(meshes)) throw InvalidInput("meshes: expected a list of paths or (V, F) pairs, got a str");
  if (a.threads < 0) throw InvalidInput("--threads must be >= 0, got " + std::to_string(a.threads));
  std::vector<int> coarser;
  const RunOptions options = runOptionsFrom(a, coarser);
  const std::optional<std::string> gt = optionalPath(a.gt), out = optionalPath(a.out);
  if (!a.names.empty() && options.clusters == 0)
    throw InvalidInput("--names needs -k N: under -k auto the number of parts is known only after the run");
  std::vector<MeshItem> items;
  for (size_t i = 0; i < py::len(meshes); ++i) items.push_back(meshItem(meshes[i], "meshes[" + std::to_string(i) + "]"));
  const std::vector<LabeledItem> labeled = labeledItems(a.labeled);
  std::vector<Eigen::VectorXi> labels;
  nlohmann::json report;
  runInterruptibly([&](const CancelFlag* cancel) {
    tbb::global_control threads(tbb::global_control::max_allowed_parallelism,
                                a.threads > 0 ? a.threads : tbb::info::default_concurrency());
    RunInputs inputs;
    for (size_t i = 0; i < items.size(); ++i) {
      throwIfCancelled(cancel);
      if (auto* path = std::get_if<std::string>(&items[i])) addMeshFiles(inputs, *path);
      else addMesh(inputs, std::move(std::get<Mesh>(items[i])), "shape" + std::to_string(i));
    }
    checkRunInputs(inputs);
    // As `coseg run`: the memory estimate against what the machine has free.
    const std::uint64_t estimate = checkRunFits(inputs.meshes, options, a.threads);
    const SetScorer scorer = gt ? groundTruthScorer(*gt, inputs) : SetScorer();
    if (!a.names.empty() && static_cast<int>(a.names.size()) != options.clusters)
      throw InvalidInput("--names gives " + std::to_string(a.names.size()) + " names for k = " +
                         std::to_string(options.clusters) + " parts");
    // The model (model.coseg) is fitted only when it is written or levels need it.
    CosegModel model;
    const bool withModel = out || !coarser.empty();
    const bool guided = !labeled.empty();
    if (guided && !a.names.empty()) throw InvalidInput("names: with labeled=, the parts' names come from the labels");
    const Guide guide = guided ? guideOf(labeled, inputs) : Guide{};
    const CoSegmentation result =
        guided ? coSegmentGuided(inputs.meshes, guide, options, scorer, {}, inputs.files, cancel, withModel ? &model : nullptr)
               : coSegment(inputs.meshes, options, scorer, {}, inputs.files, cancel, withModel ? &model : nullptr);
    if (!guided) model.names = a.names;
    ClusterHierarchy hierarchy;
    if (!coarser.empty()) hierarchy = clusterHierarchy(model.set, coarser);
    nlohmann::json optionsJson = runOptionsJson(options);
    optionsJson["threads"] = a.threads;
    OutputOptions written;
    written.render = a.render, written.report = a.report, written.obj = a.obj;
    if (guided) {
      written.confidence = result.confidence;
      written.extra["guided"] = guidedReportJson(guide, inputs.names, result);
    }
    written.estimatedPeakMib = static_cast<double>(estimate) / (1 << 20);
    if (out) written.model = &model;
    if (!coarser.empty()) written.hierarchy = &hierarchy;
    report = out ? writeRunOutputs(*out, inputs.names, inputs.meshes, result, optionsJson, written, cancel)
                 : runReportJson(inputs.names, inputs.meshes, result, optionsJson);
    if (!out && !coarser.empty()) report["hierarchy"] = hierarchyJson(hierarchy);
    if (!out && guided) {
      report["guided"] = written.extra["guided"];
      report["part_names"] = guide.partNames;
    }
    report["estimated_peak_mib"] = written.estimatedPeakMib;
    for (size_t i = 0; i < inputs.meshes.size(); ++i) labels.push_back(toInputFaces(inputs.meshes[i], result.labels[i]));
  });
  py::list perShape;
  for (const Eigen::VectorXi& l : labels) perShape.append(toNumpy(l));
  return py::make_tuple(perShape, toPython(report));
}

struct ApplyArgs {
  py::object cache, out;
  bool render, report, obj;
  int threads;
};

/// coseg.apply: labels, confidences (per input face) and the report.
py::tuple applyPy(const py::object& modelPath, const py::sequence& meshes, const ApplyArgs& a) {
  if (py::isinstance<py::str>(meshes)) throw InvalidInput("meshes: expected a list of paths or (V, F) pairs, got a str");
  if (a.threads < 0) throw InvalidInput("--threads must be >= 0, got " + std::to_string(a.threads));
  const std::string path = *optionalPath(modelPath);
  const std::optional<std::string> out = optionalPath(a.out);
  const std::string cache = optionalPath(a.cache).value_or("");
  std::vector<MeshItem> items;
  for (size_t i = 0; i < py::len(meshes); ++i) items.push_back(meshItem(meshes[i], "meshes[" + std::to_string(i) + "]"));
  std::vector<Eigen::VectorXi> labels;
  std::vector<Eigen::VectorXd> confidence;
  nlohmann::json report;
  runInterruptibly([&](const CancelFlag* cancel) {
    tbb::global_control threads(tbb::global_control::max_allowed_parallelism,
                                a.threads > 0 ? a.threads : tbb::info::default_concurrency());
    const CosegModel model = readModel(path);
    RunInputs inputs;
    for (size_t i = 0; i < items.size(); ++i) {
      throwIfCancelled(cancel);
      if (auto* p = std::get_if<std::string>(&items[i])) addMeshFiles(inputs, *p);
      else addMesh(inputs, std::move(std::get<Mesh>(items[i])), "shape" + std::to_string(i));
    }
    checkRunInputs(inputs, 1);
    const std::vector<AppliedShape> applied = applyModel(model, inputs.meshes, inputs.files, cache, {}, cancel);
    CoSegmentation result;
    OutputOptions written;
    written.render = a.render, written.report = a.report, written.obj = a.obj;
    for (const AppliedShape& s : applied) {
      result.labels.push_back(s.result.labels);
      written.confidence.push_back(s.result.confidence);
    }
    result.initialAccuracy = std::numeric_limits<double>::quiet_NaN();
    written.extra = applyReportJson(path, model, inputs.names, applied);
    nlohmann::json optionsJson = runOptionsJson(model.options);
    optionsJson["threads"] = a.threads;
    report = out ? writeRunOutputs(*out, inputs.names, inputs.meshes, result, optionsJson, written, cancel)
                 : runReportJson(inputs.names, inputs.meshes, result, optionsJson);
    if (!out) report.update(written.extra);
    for (size_t i = 0; i < inputs.meshes.size(); ++i) {
      labels.push_back(toInputFaces(inputs.meshes[i], result.labels[i]));
      confidence.push_back(inputFaceConfidence(inputs.meshes[i], written.confidence[i]));
    }
  });
  py::list perShape, perShapeConfidence;
  for (const Eigen::VectorXi& l : labels) perShape.append(toNumpy(l));
  for (const Eigen::VectorXd& c : confidence) perShapeConfidence.append(toNumpy(c));
  return py::make_tuple(perShape, perShapeConfidence, toPython(report));
}

py::object evaluatePy(const py::sequence& labels, const py::sequence& truth, const py::sequence& areas,
                      const py::object& meshes, const py::object& names) {
  const size_t n = py::len(labels);
  if (py::len(truth) != n || py::len(areas) != n)
    throw InvalidInput("evaluate: " + std::to_string(n) + " labelings, " + std::to_string(py::len(truth)) +
                       " truths and " + std::to_string(py::len(areas)) + " area vectors; one of each per shape");
  std::vector<ShapeLabels> shapes(n);
  for (size_t i = 0; i < n; ++i) {
    const std::string at = "[" + std::to_string(i) + "]";
    shapes[i].name = names.is_none() ? "shape" + std::to_string(i) : py::str(names[py::int_(i)]).cast<std::string>();
    shapes[i].predicted = intVector(labels[i], "labels" + at);
    shapes[i].truth = intVector(truth[i], "truth" + at);
    shapes[i].area = realVector(areas[i], "areas" + at);
    if (shapes[i].truth.size() != shapes[i].predicted.size() || shapes[i].area.size() != shapes[i].predicted.size())
      throw InvalidInput("evaluate: shape " + std::to_string(i) + ": labels" + at + " has " +
                         std::to_string(shapes[i].predicted.size()) + " entries, truth" + at + " " +
                         std::to_string(shapes[i].truth.size()) + " and areas" + at + " " +
                         std::to_string(shapes[i].area.size()) + "; one per face");
  }
  std::vector<MeshItem> items;
  if (!meshes.is_none()) {
    if (py::len(meshes) != n)
      throw InvalidInput("evaluate: " + std::to_string(py::len(meshes)) + " meshes for " + std::to_string(n) + " shapes");
    for (size_t i = 0; i < n; ++i) items.push_back(meshItem(meshes[py::int_(i)], "meshes[" + std::to_string(i) + "]"));
  }
  std::string json;
  runInterruptibly([&](const CancelFlag* cancel) {
    const std::vector<Mesh> loaded = loadItems(items, cancel);
    for (size_t i = 0; i < loaded.size(); ++i) shapes[i].mesh = &loaded[i];
    EvaluateOptions options;
    options.cutDiscrepancy = !loaded.empty();
    json = scoreToJson(evaluateSet(shapes, options));
  });
  return toPython(nlohmann::json::parse(json));
}

void translateErrors(std::exception_ptr failure) {
  try {
    if (failure) std::rethrow_exception(failure);
  } catch (const InvalidInput& e) {
    PyErr_SetString(PyExc_ValueError, e.what());
  } catch (const IoError& e) {
    PyErr_SetString(PyExc_OSError, e.what());
  } catch (const std::filesystem::filesystem_error& e) {
    PyErr_SetString(PyExc_OSError, e.what());
  } catch (const Cancelled& e) {
    PyErr_SetString(PyExc_KeyboardInterrupt, e.what());
  } catch (const InsufficientMemory& e) {
    PyErr_SetString(PyExc_MemoryError, e.what());
  }
}

}  // namespace
}  // namespace coseg::python

PYBIND11_MODULE(coseg, m) {
  using namespace coseg;
  using namespace coseg::python;
  namespace py = pybind11;
  m.doc() =
      "Unsupervised co-segmentation of a family of 3D meshes (Meng et al. 2013): numpy arrays in and out. "
      "See docs/python.md.";
  m.attr("__version__") = version();
  m.attr("__commit__") = gitCommit();
  py::register_exception<SolverError>(m, "SolverError", PyExc_RuntimeError);
  py::register_exception_translator(translateErrors);

  m.def("load_mesh", &loadMeshPy, py::arg("path"),
        "Reads a mesh file (OFF, OBJ, PLY, STL, glTF/GLB) and returns (V, F): V float64 #V x 3, F int32 #F x 3 "
        "(polygons fan-triangulated, coincident vertices merged, unreferenced vertices removed), in the file's "
        "units. Raises OSError naming the file.");
  m.def("descriptors", &descriptorsPy, py::arg("V"), py::arg("F"),
        "Per-face descriptors of the mesh (V #V x 3, F #F x 3 triangles) with the default options, as "
        "`coseg describe` computes them: returns (values float64 #F x d, names: d column names).");
  m.def("face_areas", &faceAreasPy, py::arg("mesh"),
        "Per-face areas (float64) of `mesh`, a path or a (V, F) pair: one per face of the file (a polygon's "
        "triangles summed), as `coseg eval` weighs them.");

  const RunOptions defaults;
  m.def(
      "cosegment",
      [](const py::sequence& meshes, const py::object& k, std::uint64_t seed, const std::string& preset,
         const py::object& iterations, const py::object& restarts, const py::object& patches,
         const py::object& smoothness, const py::object& splitMerge, const py::object& context,
         const py::object& cache, const py::object& gt, const py::object& out, bool render, bool report, bool obj,
         int threads, const std::vector<std::string>& names, const py::object& labeled) {
        return cosegmentPy(meshes, MethodArgs{k, seed, preset, iterations, restarts, patches, smoothness, splitMerge,
                                              context, cache, gt, out, render, report, obj, threads, names, labeled});
      },
      py::arg("meshes"), py::arg("k") = py::none(), py::kw_only(), py::arg("seed") = defaults.seed,
      py::arg("preset") = "default", py::arg("iterations") = py::none(), py::arg("restarts") = py::none(),
      py::arg("patches") = py::none(), py::arg("smoothness") = py::none(), py::arg("split_merge") = py::none(),
      py::arg("context") = py::none(),
      py::arg("cache") = defaultDescriptorCacheDir(), py::arg("gt") = py::none(), py::arg("out") = py::none(),
      py::arg("render") = false, py::arg("report") = false, py::arg("obj") = false, py::arg("threads") = 0,
      py::arg("names") = std::vector<std::string>(), py::arg("labeled") = py::none(),
      "Co-segments `meshes` into k parts, like `coseg run`; k is an int, or 'auto' / 'auto:LO-HI' to choose it "
      "(report['cluster_count'] then holds every candidate's score); each keyword is the flag of the same name "
      "(split_merge is --split-merge; cache=None is --no-cache). preset is --preset ('default' or 'paper'); "
      "iterations, restarts, patches, smoothness, split_merge and context left at None take the preset's values. "
      "`meshes` is a list of paths (mesh files, "
      "folders, @lists) and (V, F) pairs. Returns (labels, report): per shape an int32 array of one label per "
      "input face, in input order; report is what coseg.json holds, as a dict. With out=, the files of "
      "`coseg run -o` are written too, model.coseg included. labeled= is `coseg run --labeled`: a dict "
      "{shape index or path: int array (one label per input face, -1 free) or a label file}; k may then be None "
      "(the labels name the parts) and report['guided'] holds each shape's fit. The GIL is released while it works; Ctrl-C stops "
      "it between steps.");
  m.def(
      "apply",
      [](const py::object& model, const py::sequence& meshes, const py::object& cache, const py::object& out,
         bool render, bool report, bool obj, int threads) {
        return applyPy(model, meshes, ApplyArgs{cache, out, render, report, obj, threads});
      },
      py::arg("model"), py::arg("meshes"), py::kw_only(), py::arg("cache") = defaultDescriptorCacheDir(),
      py::arg("out") = py::none(), py::arg("render") = false, py::arg("report") = false, py::arg("obj") = false,
      py::arg("threads") = 0,
      "Labels new `meshes` with the model of a solved set (model.coseg, as `coseg run` or cosegment(out=) "
      "wrote it), like `coseg apply --model`. Returns (labels, confidence, report): per shape an int32 array "
      "of one label per input face, a float64 array of each face's confidence in [0, 1], and what coseg.json "
      "holds, its \"apply\" entry giving each shape's fit. With out=, the files of `coseg apply -o` are written.");
  m.def("evaluate", &evaluatePy, py::arg("labels"), py::arg("truth"), py::arg("areas"), py::kw_only(),
        py::arg("meshes") = py::none(), py::arg("names") = py::none(),
        "Scores per-shape labelings against ground truth, as `coseg eval --json`: labels, truth and areas are "
        "lists with one 1-D array per shape, one entry per face (truth < 0: unlabeled). The cut discrepancy "
        "needs the geometry: pass meshes= (paths or (V, F) pairs), else it is None. Returns the same dict.");
}
