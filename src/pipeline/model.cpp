// SPDX-License-Identifier: GPL-3.0-or-later
// model.coseg: a solved set's model (model.hpp), its file, and labeling new
// shapes with it.
#include "coseg/model.hpp"
#include "coseg/spread.hpp"

#include <algorithm>
#include <atomic>
#include <cmath>
#include <fstream>
#include <sstream>

#include "coseg/errors.hpp"
#include "coseg/labels.hpp"
#include "coseg/version.hpp"
#include "pipeline/each_shape.hpp"

namespace coseg {
namespace {

using nlohmann::json;

const char* const kKindNames[kDescriptorKinds] = {"agd", "cf", "sdf", "sc", "hks", "extra"};

json vectorJson(const Eigen::VectorXd& v) { return std::vector<double>(v.data(), v.data() + v.size()); }

json matrixJson(const Eigen::MatrixXd& m) {
  json rows = json::array();
  for (Eigen::Index r = 0; r < m.rows(); ++r) rows.push_back(vectorJson(m.row(r).transpose()));
  return rows;
}

json gmmJson(const GaussianMixture& g) {
  if (g.components() == 0) return nullptr;
  json covariances = json::array();
  for (const Eigen::MatrixXd& c : g.covariances()) covariances.push_back(matrixJson(c));
  return {{"weights", vectorJson(g.weights())},
          {"means", matrixJson(g.means())},
          {"covariances", covariances},
          {"extra_log_constant", vectorJson(g.extraLogConstant())}};
}

/// Reads the fields of model.coseg, naming the file and the field at fault.
class ModelReader {
 public:
  explicit ModelReader(std::string source) : source_(std::move(source)) {}

  [[noreturn]] void fail(const std::string& what) const { throw IoError(source_ + ": " + what); }

  const json& at(const json& j, const char* key, const std::string& where) const {
    if (!j.is_object()) fail(where + " is not an object");
    const auto it = j.find(key);
    if (it == j.end()) fail(where + (where.empty() ? "" : ".") + key + " is missing");
    return *it;
  }

  double number(const json& v, const std::string& where) const {
    if (!v.is_number()) fail(where + " is not a number");
    const double x = v.get<double>();
    if (!std::isfinite(x)) fail(where + " is not finite");
    return x;
  }

  long integer(const json& v, const std::string& where, long lo, long hi) const {
    if (!v.is_number_integer()) fail(where + " is not an integer");
    const long x = v.get<long>();
    if (x < lo || x > hi) fail(where + " is " + std::to_string(x) + ", not in [" + std::to_string(lo) + ", " + std::to_string(hi) + "]");
    return x;
  }

  Eigen::VectorXd vector(const json& v, const std::string& where, Eigen::Index size = -1) const {
    if (!v.is_array()) fail(where + " is not a list");
    if (size >= 0 && static_cast<Eigen::Index>(v.size()) != size)
      fail(where + " has " + std::to_string(v.size()) + " entries, expected " + std::to_string(size));
    Eigen::VectorXd out(static_cast<Eigen::Index>(v.size()));
    for (size_t i = 0; i < v.size(); ++i) out[static_cast<Eigen::Index>(i)] = number(v[i], where);
    return out;
  }

  Eigen::MatrixXd matrix(const json& v, const std::string& where, Eigen::Index rows, Eigen::Index cols) const {
    if (!v.is_array() || static_cast<Eigen::Index>(v.size()) != rows)
      fail(where + " is not a list of " + std::to_string(rows) + " rows");
    Eigen::MatrixXd out(rows, cols);
    for (Eigen::Index r = 0; r < rows; ++r) out.row(r) = vector(v[static_cast<size_t>(r)], where, cols).transpose();
    return out;
  }

  GaussianMixture gmm(const json& v, const std::string& where, Eigen::Index dimension) const {
    const json& w = at(v, "weights", where);
    if (!w.is_array() || w.empty() || w.size() > 64) fail(where + ".weights is not a list of 1 to 64 weights");
    const Eigen::Index k = static_cast<Eigen::Index>(w.size());
    const Eigen::VectorXd weights = vector(w, where + ".weights");
    const Eigen::MatrixXd means = matrix(at(v, "means", where), where + ".means", k, dimension);
    const json& c = at(v, "covariances", where);
    if (!c.is_array() || static_cast<Eigen::Index>(c.size()) != k) fail(where + ".covariances is not a list of " + std::to_string(k));
    std::vector<Eigen::MatrixXd> covariances;
    for (Eigen::Index i = 0; i < k; ++i) {
      covariances.push_back(matrix(c[static_cast<size_t>(i)], where + ".covariances", dimension, dimension));
      if (!covariances.back().isApprox(covariances.back().transpose(), 1e-12)) fail(where + ".covariances: a matrix is not symmetric");
    }
    const Eigen::VectorXd extra = vector(at(v, "extra_log_constant", where), where + ".extra_log_constant", k);
    try {
      return GaussianMixture(weights, means, covariances, extra);
    } catch (const InvalidInput& e) {
      fail(where + ": " + e.what());
    }
  }

 private:
  std::string source_;
};

/// The SetModel part of the file: scaling, cluster models, fits.
SetModel readSetModel(const ModelReader& r, const json& j, Eigen::Index columns, bool context) {
  SetModel set;
  set.clusters = static_cast<int>(r.integer(r.at(j, "clusters", ""), "clusters", 1, 1000));
  const json& scaling = r.at(j, "scaling", "");
  set.scaling.weight = r.vector(r.at(scaling, "weight", "scaling"), "scaling.weight", columns);
  const json& kept = r.at(scaling, "kept", "scaling");
  if (!kept.is_array() || kept.empty()) r.fail("scaling.kept is not a non-empty list");
  for (const json& c : kept) {
    const long index = r.integer(c, "scaling.kept", 0, static_cast<long>(columns) - 1);
    if (!set.scaling.kept.empty() && index <= set.scaling.kept.back()) r.fail("scaling.kept is not increasing");
    set.scaling.kept.push_back(index);
  }
  const auto d = static_cast<Eigen::Index>(set.scaling.kept.size());
  const json& models = r.at(j, "models", "");
  if (!models.is_array() || models.empty() || static_cast<int>(models.size()) > set.clusters)
    r.fail("models is not a list of 1 to " + std::to_string(set.clusters) + " clusters");
  for (size_t i = 0; i < models.size(); ++i) {
    const std::string where = "models[" + std::to_string(i) + "]";
    ClusterModel cm;
    cm.label = static_cast<int>(r.integer(r.at(models[i], "label", where), where + ".label", 0, set.clusters - 1));
    if (!set.models.empty() && cm.label <= set.models.back().label) r.fail(where + ".label is not increasing");
    cm.logPrior = r.number(r.at(models[i], "log_prior", where), where + ".log_prior");
    cm.features = r.gmm(r.at(models[i], "features", where), where + ".features", d);
    const json& withContext = r.at(models[i], "with_context", where);
    if (context != !withContext.is_null())
      r.fail(where + ".with_context " + (context ? "is missing, the label context is on" : "is there, the label context is off"));
    if (context) cm.withContext = r.gmm(withContext, where + ".with_context", d + set.clusters - 1);
    const Eigen::VectorXd q = r.vector(r.at(models[i], "fit_quantiles", where), where + ".fit_quantiles");
    if (q.size() < 2) r.fail(where + ".fit_quantiles has fewer than 2 values");
    for (Eigen::Index t = 1; t < q.size(); ++t)
      if (q[t] < q[t - 1]) r.fail(where + ".fit_quantiles is not non-decreasing");
    cm.fitQuantiles.assign(q.data(), q.data() + q.size());
    set.models.push_back(std::move(cm));
  }
  const Eigen::VectorXd fits = r.vector(r.at(j, "shape_fits", ""), "shape_fits");
  if (fits.size() == 0) r.fail("shape_fits is empty");
  set.shapeFits.assign(fits.data(), fits.data() + fits.size());
  return set;
}

}  // namespace

CosegModel buildModel(const std::vector<PreparedShape>& shapes, const std::vector<Eigen::VectorXi>& labels,
                      const RunOptions& options, const std::vector<std::string>& names) {
  if (shapes.empty()) throw InvalidInput("buildModel: no shapes");
  if (!names.empty() && static_cast<int>(names.size()) != options.clusters)
    throw InvalidInput("buildModel: " + std::to_string(names.size()) + " part names for k = " +
                       std::to_string(options.clusters));
  std::vector<RefineShape> refineShapes;
  for (const PreparedShape& s : shapes) refineShapes.push_back(RefineShape{&s.graph, &s.descriptors.values});
  RefineOptions ro = options.refine;
  ro.columnKinds = shapes[0].descriptors.kinds;
  CosegModel model;
  model.set = fitSetModel(refineShapes, labels, options, ro);
  model.options = options;
  model.options.descriptors = neededDescriptors(options);
  model.descriptorKey = descriptorOptionsText(model.options.descriptors);
  model.columns = shapes[0].descriptors.names;
  model.kinds = shapes[0].descriptors.kinds;
  model.names = names;
  model.writtenBy = std::string("coseg ") + version() + " (commit " + gitCommit() + ")";
  return model;
}

nlohmann::json modelJson(const CosegModel& m) {
  json kinds = json::array();
  for (DescriptorKind k : m.kinds) kinds.push_back(kKindNames[static_cast<int>(k)]);
  json models = json::array();
  for (const ClusterModel& c : m.set.models)
    models.push_back({{"label", c.label},
                      {"log_prior", c.logPrior},
                      {"features", gmmJson(c.features)},
                      {"with_context", gmmJson(c.withContext)},
                      {"fit_quantiles", c.fitQuantiles}});
  return {{"format", "coseg-model"},
          {"version", kModelVersion},
          {"written_by", m.writtenBy},
          {"descriptor_key", m.descriptorKey},
          {"columns", m.columns},
          {"kinds", kinds},
          {"names", m.names},
          {"options", runOptionsJson(m.options)},
          {"clusters", m.set.clusters},
          {"scaling", {{"kept", m.set.scaling.kept}, {"weight", vectorJson(m.set.scaling.weight)}}},
          {"models", models},
          {"shape_fits", m.set.shapeFits}};
}

namespace {

CosegModel readModelJson(const nlohmann::json& j, const std::string& source) {
  const ModelReader r(source);
  if (!j.is_object() || !j.contains("format") || j["format"] != "coseg-model") r.fail("not a coseg model (no \"format\": \"coseg-model\")");
  const long v = r.integer(r.at(j, "version", ""), "version", 0, 1L << 30);
  if (v != kModelVersion)
    r.fail("model version " + std::to_string(v) + "; this coseg reads version " + std::to_string(kModelVersion));
  CosegModel m;
  try {
    m.options = runOptionsFromJson(r.at(j, "options", ""));
    validateCommonOptions(m.options, 1, "options");
  } catch (const InvalidInput& e) {
    r.fail(e.what());
  }
  const json& key = r.at(j, "descriptor_key", "");
  m.descriptorKey = key.is_string() ? key.get<std::string>() : "";
  if (m.descriptorKey != descriptorOptionsText(m.options.descriptors))
    r.fail("made with descriptors this coseg computes differently (descriptor_key '" + m.descriptorKey +
           "', this coseg: '" + descriptorOptionsText(m.options.descriptors) + "')");
  const json& columns = r.at(j, "columns", "");
  const json& kinds = r.at(j, "kinds", "");
  if (!columns.is_array() || !kinds.is_array() || columns.empty() || columns.size() != kinds.size())
    r.fail("columns and kinds are not two lists of the same length");
  for (size_t c = 0; c < columns.size(); ++c) {
    if (!columns[c].is_string() || !kinds[c].is_string()) r.fail("columns or kinds holds a non-string");
    m.columns.push_back(columns[c].get<std::string>());
    const auto name = kinds[c].get<std::string>();
    const auto* it = std::find(std::begin(kKindNames), std::end(kKindNames), name);
    if (it == std::end(kKindNames)) r.fail("kinds: '" + name + "' is not a descriptor kind");
    m.kinds.push_back(static_cast<DescriptorKind>(it - std::begin(kKindNames)));
  }
  m.set = readSetModel(r, j, static_cast<Eigen::Index>(m.columns.size()), m.options.refine.contextWeight > 0);
  if (m.set.clusters != m.options.clusters) r.fail("clusters differs from options.clusters");
  const json& names = r.at(j, "names", "");
  if (!names.is_array() || (!names.empty() && static_cast<int>(names.size()) != m.set.clusters))
    r.fail("names is not a list of none or " + std::to_string(m.set.clusters) + " names");
  for (const json& n : names) {
    if (!n.is_string()) r.fail("names holds a non-string");
    m.names.push_back(n.get<std::string>());
  }
  const json& by = r.at(j, "written_by", "");
  m.writtenBy = by.is_string() ? by.get<std::string>() : "";
  return m;
}

}  // namespace

CosegModel modelFromJson(const nlohmann::json& j, const std::string& source) {
  try {
    return readModelJson(j, source);
  } catch (const json::exception& e) {  // what the checks do not foresee
    throw IoError(source + ": malformed (" + e.what() + ")");
  }
}

CosegModel parseModel(const std::string& text, const std::string& source) {
  json j;
  try {
    j = json::parse(text);
  } catch (const json::parse_error& e) {
    throw IoError(source + ": not a coseg model, or cut short (JSON error at byte " + std::to_string(e.byte) + ")");
  } catch (const json::exception& e) {  // a number too large for a double, ...
    throw IoError(source + ": not a coseg model (" + e.what() + ")");
  }
  return modelFromJson(j, source);
}

void writeModel(const std::string& path, const CosegModel& model) {
  writeFileAtomically(path, modelJson(model).dump(1) + "\n");
}

CosegModel readModel(const std::string& path) {
  std::ifstream in(path, std::ios::binary);
  if (!in) throw IoError(path + ": cannot open the model for reading");
  std::ostringstream text;
  text << in.rdbuf();
  if (in.bad()) throw IoError(path + ": read error");
  return parseModel(text.str(), path);
}

std::vector<AppliedShape> applyModel(const CosegModel& model, const std::vector<Mesh>& meshes,
                                     const std::vector<std::string>& files, const std::string& cacheDir,
                                     const ProgressCallback& progress, const CancelFlag* cancel) {
  const int n = static_cast<int>(meshes.size());
  if (!files.empty() && static_cast<int>(files.size()) != n)
    throw InvalidInput("applyModel: " + std::to_string(files.size()) + " file names for " + std::to_string(n) + " meshes");
  RefineOptions ro = model.options.refine;
  ro.columnKinds = model.kinds;
  const double lowestFit = model.set.shapeFits.empty() ? 0.0 : model.set.shapeFits.front();
  std::vector<AppliedShape> out(n);
  std::atomic<int> done{0};
  if (progress) progress("shapes", 0, n);
  // With several processes (spread.hpp) each labels the shapes it owns.
  const ShapeSpread& spread = shapeSpread();
  std::vector<std::int64_t> faces;
  for (const Mesh& m : meshes) faces.push_back(m.triangleCount());
  const std::vector<int> owners = shapeOwners(faces, spread.ranks());
  forEachShape(n, [&](int i) {
    if (owners[i] != spread.rank()) return;
    throwIfCancelled(cancel);
    if (meshes[i].triangleCount() < 1) throw InvalidInput(meshes[i].source + ": has no triangle");
    const DualGraph graph = buildDualGraph(meshes[i]);
    const FaceDescriptors d = cachedDescriptors(meshes[i], graph, model.options.descriptors,
                                                files.empty() ? std::string() : files[i], cacheDir);
    if (d.names != model.columns)
      throw InvalidInput(meshes[i].source + ": its descriptors have other columns than the model's");
    throwIfCancelled(cancel);
    out[i].result = labelWithModel(model.set, RefineShape{&graph, &d.values}, model.options, ro);
    out[i].fits = out[i].result.fit >= 0.5 * lowestFit;
    if (progress) progress("shapes", ++done, n);
  });
  if (spread.ranks() == 1) return out;
  const ShareTopic topic("apply");
  std::vector<std::string> shared(static_cast<size_t>(n));
  for (int i = 0; i < n; ++i) {
    if (owners[i] != spread.rank()) continue;
    bytes::putMatrix(shared[i], out[i].result.labels);
    bytes::putMatrix(shared[i], out[i].result.confidence);
    bytes::put<double>(shared[i], out[i].result.fit);
    bytes::put<char>(shared[i], out[i].fits);
  }
  spread.share(owners, shared);
  for (int i = 0; i < n; ++i) {
    if (owners[i] == spread.rank()) continue;
    bytes::Reader in(shared[i]);
    out[i].result.labels = in.getMatrix<Eigen::VectorXi>();
    out[i].result.confidence = in.getMatrix<Eigen::VectorXd>();
    out[i].result.fit = in.get<double>();
    out[i].fits = in.get<char>() != 0;
  }
  return out;
}

nlohmann::json applyReportJson(const std::string& modelPath, const CosegModel& model,
                               const std::vector<std::string>& names, const std::vector<AppliedShape>& applied) {
  json perShape = json::array();
  for (size_t i = 0; i < applied.size(); ++i)
    perShape.push_back({{"name", i < names.size() ? names[i] : "shape" + std::to_string(i)},
                        {"fit", applied[i].result.fit},
                        {"fits", applied[i].fits}});
  const std::vector<double>& fits = model.set.shapeFits;
  json apply = {{"model", modelPath},
                {"model_written_by", model.writtenBy},
                {"set_fits", {{"lowest", fits.empty() ? 0.0 : fits.front()}, {"highest", fits.empty() ? 0.0 : fits.back()}}},
                {"shapes", perShape}};
  return {{"apply", apply}, {"part_names", model.names}};
}

}  // namespace coseg
