// SPDX-License-Identifier: GPL-3.0-or-later
// Every knob of a run as JSON: what `coseg run --print-defaults` prints and
// coseg.json records.
#include <array>
#include <cmath>
#include <string>
#include <type_traits>

#include "coseg/errors.hpp"

#include "coseg/pipeline.hpp"

namespace coseg {
namespace {

using nlohmann::json;

const char* agdNormalizationName(AgdNormalization n) {
  switch (n) {
    case AgdNormalization::MinMax: return "min-max";
    case AgdNormalization::Mean: return "mean";
    case AgdNormalization::SqrtArea: return "sqrt-area";
    case AgdNormalization::None: return "none";
  }
  return "?";
}

const char* sdfScaleName(SdfScale s) {
  switch (s) {
    case SdfScale::None: return "none";
    case SdfScale::BoundingBoxDiagonal: return "bounding-box-diagonal";
    case SdfScale::SqrtArea: return "sqrt-area";
  }
  return "?";
}

json weightsJson(const std::array<double, kDescriptorKinds>& w) {
  return {{"agd", w[0]}, {"cf", w[1]}, {"sdf", w[2]}, {"sc", w[3]}, {"hks", w[4]}, {"extra", w[5]}};
}

json samplingJson(const GeodesicSamplingOptions& s) {
  return {{"count", s.count}, {"min_per_component", s.minPerComponent}};
}

json descriptorsJson(const DescriptorOptions& o) {
  json compute = json::array();
  const char* names[kDescriptorKinds] = {"agd", "cf", "sdf", "sc", "hks", "extra"};
  for (int k = 0; k < kDescriptorKinds; ++k)
    if (o.compute[k]) compute.push_back(names[k]);
  return {{"compute", compute},
          {"agd",
           {{"sampling", samplingJson(o.agd.sampling)},
            {"heat_time_factor", o.agd.heat.timeFactor},
            {"normalization", agdNormalizationName(o.agd.normalization)}}},
          {"cf", {{"boundary", o.cf.boundary == CfBoundary::GeodesicCurvature ? "geodesic-curvature" : "exclude"}}},
          {"sdf",
           {{"cone_angle_degrees", o.sdf.coneAngleDegrees},
            {"rays", o.sdf.rayCount},
            {"outlier_deviations", o.sdf.outlierDeviations},
            {"inverse_angle_weights", o.sdf.inverseAngleWeights},
            {"relative_tnear", o.sdf.relativeTnear},
            {"smoothing_iterations", o.sdf.smoothingIterations},
            {"smoothing_range_sigma", o.sdf.smoothingRangeSigma},
            {"scale", sdfScaleName(o.sdf.scale)},
            {"log_normalize", o.sdf.logNormalize},
            {"log_alpha", o.sdf.logAlpha}}},
          {"sc",
           {{"sampling", samplingJson(o.sc.sampling)},
            {"heat_time_factor", o.sc.heat.timeFactor},
            {"bands", o.sc.bands},
            {"first_band_edge", o.sc.firstBandEdge},
            {"near_cutoff", o.sc.nearCutoff}}},
          {"hks",
           {{"eigenpairs", o.hks.eigenpairs},
            {"scales", o.hks.scales},
            {"times", o.hks.times == HksTimes::FromSpectrum ? "from-spectrum" : "fixed-on-unit-area"},
            {"t_min", o.hks.tMin},
            {"t_max", o.hks.tMax}}}};
}

json patchesJson(const OverSegmentationOptions& o) {
  return {{"patches", o.patches},
          {"super_faces", o.superFaces},
          {"convex_angle_factor", o.convexAngleFactor},
          {"geodesic_weight", o.geodesicWeight},
          {"refine_boundaries", o.refineBoundaries},
          {"fuzzy_band_width", o.fuzzyBandWidth},
          {"min_patch_area", o.minPatchArea},
          {"kmeans_restarts", o.kmeansRestarts}};
}

json initialJson(const InitialOptions& o) {
  return {{"weights", weightsJson(o.weights)},
          {"bins", o.bins},
          {"range_quantile", o.rangeQuantile},
          {"kmeans_restarts", o.kmeansRestarts},
          {"dense_limit", o.denseLimit},
          {"neighbors", o.neighbors},
          {"scale_neighbor", o.scaleNeighbor}};
}

json refineJson(const RefineOptions& o) {
  return {{"weights", weightsJson(o.weights)},
          {"gmm",
           {{"components", o.gmm.components},
            {"restarts", o.gmm.restarts},
            {"max_iterations", o.gmm.maxIterations},
            {"tolerance", o.gmm.tolerance},
            {"regularization", o.gmm.regularization},
            {"max_samples", o.gmm.maxSamples}}},
          {"smoothness", o.smoothness},
          {"reference_faces", o.referenceFaces},
          {"min_bend", o.minBend},
          {"changed_area_threshold", o.changedAreaThreshold},
          {"epsilon", o.epsilon},
          {"split_merge_candidates", o.splitMergeCandidates},
          {"split_merge_min_share", o.splitMergeMinShare},
          {"split_merge_min_gain", o.splitMergeMinGain},
          {"refill_share", o.refillShare},
          {"split_merge_rounds", o.splitMergeRounds},
          {"split_merge_iterations", o.splitMergeIterations},
          {"tightness_prior", o.tightnessPrior},
          {"context_weight", o.contextWeight},
          {"context_scale", o.contextScale},
          {"context_floor", o.contextFloor},
          {"expansion_max_sweeps", o.expansion.maxSweeps}};
}

}  // namespace

nlohmann::json runOptionsJson(const RunOptions& o) {
  return {{"clusters", o.clusters},
          {"seed", o.seed},
          {"iterations", o.iterations},
          {"restarts", o.restarts},
          {"descriptor_cache", o.descriptorCache},
          {"descriptors", descriptorsJson(neededDescriptors(o))},
          {"patches", patchesJson(o.patches)},
          {"initial", initialJson(o.initial)},
          {"cluster_count",
           {{"min_clusters", o.clusterCount.minClusters},
            {"max_clusters", o.clusterCount.maxClusters},
            {"criterion", clusterCountCriterionName(o.clusterCount.criterion)},
            {"tolerance", o.clusterCount.tolerance},
            {"resamples", o.clusterCount.resamples},
            {"keep_shapes", o.clusterCount.keepShapes},
            {"presence_share", o.clusterCount.presenceShare}}},
          {"refine", refineJson(o.refine)},
          {"guided",
           {{"extra_clusters", o.guided.extraClusters},
            {"labeled_weight", o.guided.labeledWeight},
            {"weights", weightsJson(o.guided.weights)},
            {"warn_share", o.guided.warnShare},
            {"low_confidence", o.guided.lowConfidence},
            {"transfer_samples", o.guided.transferSamples},
            {"transfer_margin", o.guided.transferMargin}}}};
}

namespace {

/// Reads one object of options, naming the path of a missing or mistyped
/// key in its error ("refine.gmm.components").
class Reader {
 public:
  Reader(const json& j, std::string path) : j_(j), path_(std::move(path)) {
    if (!j_.is_object()) throw InvalidInput(where() + "is not an object");
  }
  template <typename T>
  void get(const char* key, T& out) const {
    const json& v = at(key);
    try {
      out = v.get<T>();
    } catch (const json::exception&) {
      throw InvalidInput(where(key) + "has the wrong type");
    }
    if constexpr (std::is_floating_point_v<T>)
      if (!std::isfinite(out)) throw InvalidInput(where(key) + "is not finite");
  }
  /// get(), or `absent` where the key is missing (a field added since v1).
  template <typename T>
  void getOptional(const char* key, T& out, T absent) const {
    if (j_.contains(key)) get(key, out);
    else out = absent;
  }
  Reader child(const char* key) const { return Reader(at(key), path_.empty() ? key : path_ + "." + key); }
  std::string text(const char* key) const {
    std::string s;
    get(key, s);
    return s;
  }
  [[noreturn]] void bad(const char* key, const std::string& value) const {
    throw InvalidInput(where(key) + "'" + value + "' is not a known value");
  }

 private:
  const json& at(const char* key) const {
    const auto it = j_.find(key);
    if (it == j_.end()) throw InvalidInput(where(key) + "is missing");
    return *it;
  }
  std::string where(const char* key = nullptr) const {
    const std::string p = key ? (path_.empty() ? std::string(key) : path_ + "." + key) : path_;
    return "options" + (p.empty() ? std::string() : "." + p) + ": ";
  }
  const json& j_;
  std::string path_;
};

std::array<double, kDescriptorKinds> readWeights(const Reader& r) {
  std::array<double, kDescriptorKinds> w{};
  const char* names[kDescriptorKinds] = {"agd", "cf", "sdf", "sc", "hks", "extra"};
  for (int k = 0; k < kDescriptorKinds; ++k) r.get(names[k], w[k]);
  return w;
}

GeodesicSamplingOptions readSampling(const Reader& r) {
  GeodesicSamplingOptions s;
  r.get("count", s.count);
  r.get("min_per_component", s.minPerComponent);
  return s;
}

void readCompute(const json& list, DescriptorOptions& o) {
  const char* names[kDescriptorKinds] = {"agd", "cf", "sdf", "sc", "hks", "extra"};
  o.compute.fill(false);
  if (!list.is_array()) throw InvalidInput("options.descriptors.compute: is not a list");
  for (const json& e : list) {
    const std::string name = e.is_string() ? e.get<std::string>() : "";
    int k = 0;
    while (k < kDescriptorKinds && name != names[k]) ++k;
    if (k == kDescriptorKinds) throw InvalidInput("options.descriptors.compute: '" + name + "' is not a descriptor");
    o.compute[k] = true;
  }
}

DescriptorOptions readDescriptors(const Reader& r, const json& j) {
  DescriptorOptions o;
  if (!j.contains("compute")) throw InvalidInput("options.descriptors.compute: is missing");
  readCompute(j.at("compute"), o);
  const Reader agd = r.child("agd");
  o.agd.sampling = readSampling(agd.child("sampling"));
  agd.get("heat_time_factor", o.agd.heat.timeFactor);
  const std::string norm = agd.text("normalization");
  bool known = false;
  for (AgdNormalization n : {AgdNormalization::MinMax, AgdNormalization::Mean, AgdNormalization::SqrtArea, AgdNormalization::None})
    if (norm == agdNormalizationName(n)) o.agd.normalization = n, known = true;
  if (!known) agd.bad("normalization", norm);
  const Reader cf = r.child("cf");
  const std::string boundary = cf.text("boundary");
  if (boundary != "geodesic-curvature" && boundary != "exclude") cf.bad("boundary", boundary);
  o.cf.boundary = boundary == "exclude" ? CfBoundary::Exclude : CfBoundary::GeodesicCurvature;
  const Reader sdf = r.child("sdf");
  sdf.get("cone_angle_degrees", o.sdf.coneAngleDegrees);
  sdf.get("rays", o.sdf.rayCount);
  sdf.get("outlier_deviations", o.sdf.outlierDeviations);
  sdf.get("inverse_angle_weights", o.sdf.inverseAngleWeights);
  sdf.get("relative_tnear", o.sdf.relativeTnear);
  sdf.get("smoothing_iterations", o.sdf.smoothingIterations);
  sdf.get("smoothing_range_sigma", o.sdf.smoothingRangeSigma);
  const std::string scale = sdf.text("scale");
  known = false;
  for (SdfScale v : {SdfScale::None, SdfScale::BoundingBoxDiagonal, SdfScale::SqrtArea})
    if (scale == sdfScaleName(v)) o.sdf.scale = v, known = true;
  if (!known) sdf.bad("scale", scale);
  sdf.get("log_normalize", o.sdf.logNormalize);
  sdf.get("log_alpha", o.sdf.logAlpha);
  const Reader sc = r.child("sc");
  o.sc.sampling = readSampling(sc.child("sampling"));
  sc.get("heat_time_factor", o.sc.heat.timeFactor);
  sc.get("bands", o.sc.bands);
  sc.get("first_band_edge", o.sc.firstBandEdge);
  sc.get("near_cutoff", o.sc.nearCutoff);
  const Reader hks = r.child("hks");
  hks.get("eigenpairs", o.hks.eigenpairs);
  hks.get("scales", o.hks.scales);
  const std::string times = hks.text("times");
  if (times != "from-spectrum" && times != "fixed-on-unit-area") hks.bad("times", times);
  o.hks.times = times == "from-spectrum" ? HksTimes::FromSpectrum : HksTimes::FixedOnUnitArea;
  hks.get("t_min", o.hks.tMin);
  hks.get("t_max", o.hks.tMax);
  return o;
}

OverSegmentationOptions readPatches(const Reader& r) {
  OverSegmentationOptions o;
  r.get("patches", o.patches);
  r.get("super_faces", o.superFaces);
  r.get("convex_angle_factor", o.convexAngleFactor);
  r.get("geodesic_weight", o.geodesicWeight);
  r.get("refine_boundaries", o.refineBoundaries);
  r.get("fuzzy_band_width", o.fuzzyBandWidth);
  r.get("min_patch_area", o.minPatchArea);
  r.get("kmeans_restarts", o.kmeansRestarts);
  return o;
}

InitialOptions readInitial(const Reader& r) {
  InitialOptions o;
  o.weights = readWeights(r.child("weights"));
  r.get("bins", o.bins);
  r.get("range_quantile", o.rangeQuantile);
  r.get("kmeans_restarts", o.kmeansRestarts);
  r.get("dense_limit", o.denseLimit);
  r.get("neighbors", o.neighbors);
  r.get("scale_neighbor", o.scaleNeighbor);
  return o;
}

RefineOptions readRefine(const Reader& r) {
  RefineOptions o;
  o.weights = readWeights(r.child("weights"));
  const Reader gmm = r.child("gmm");
  gmm.get("components", o.gmm.components);
  gmm.get("restarts", o.gmm.restarts);
  gmm.get("max_iterations", o.gmm.maxIterations);
  gmm.get("tolerance", o.gmm.tolerance);
  gmm.get("regularization", o.gmm.regularization);
  gmm.get("max_samples", o.gmm.maxSamples);
  r.get("smoothness", o.smoothness);
  r.get("reference_faces", o.referenceFaces);
  r.get("min_bend", o.minBend);
  r.get("changed_area_threshold", o.changedAreaThreshold);
  r.get("epsilon", o.epsilon);
  r.get("split_merge_candidates", o.splitMergeCandidates);
  r.get("split_merge_min_share", o.splitMergeMinShare);
  r.get("split_merge_min_gain", o.splitMergeMinGain);
  r.getOptional("refill_share", o.refillShare, 0.0);  // absent: written before refills
  r.get("split_merge_rounds", o.splitMergeRounds);
  r.get("split_merge_iterations", o.splitMergeIterations);
  r.get("tightness_prior", o.tightnessPrior);
  r.get("context_weight", o.contextWeight);
  r.get("context_scale", o.contextScale);
  r.get("context_floor", o.contextFloor);
  r.get("expansion_max_sweeps", o.expansion.maxSweeps);
  return o;
}

}  // namespace

namespace {

RunOptions readRunOptions(const nlohmann::json& j) {
  const Reader r(j, "");
  RunOptions o;
  r.get("clusters", o.clusters);
  r.get("seed", o.seed);
  r.get("iterations", o.iterations);
  r.get("restarts", o.restarts);
  r.get("descriptor_cache", o.descriptorCache);
  const Reader descriptors = r.child("descriptors");  // checks that the key is there
  o.descriptors = readDescriptors(descriptors, j.at("descriptors"));
  o.patches = readPatches(r.child("patches"));
  o.initial = readInitial(r.child("initial"));
  const Reader count = r.child("cluster_count");
  count.get("min_clusters", o.clusterCount.minClusters);
  count.get("max_clusters", o.clusterCount.maxClusters);
  o.clusterCount.criterion = parseClusterCountCriterion(count.text("criterion"));
  count.get("tolerance", o.clusterCount.tolerance);
  count.get("resamples", o.clusterCount.resamples);
  count.get("keep_shapes", o.clusterCount.keepShapes);
  count.get("presence_share", o.clusterCount.presenceShare);
  o.refine = readRefine(r.child("refine"));
  if (j.contains("guided")) {  // absent: written before guided runs
    const Reader guided = r.child("guided");
    guided.get("extra_clusters", o.guided.extraClusters);
    guided.get("labeled_weight", o.guided.labeledWeight);
    o.guided.weights = readWeights(guided.child("weights"));
    guided.get("warn_share", o.guided.warnShare);
    guided.get("low_confidence", o.guided.lowConfidence);
    // Absent: written before the second start, which such runs did not have.
    guided.getOptional("transfer_samples", o.guided.transferSamples, 0);
    guided.getOptional("transfer_margin", o.guided.transferMargin, GuidedOptions{}.transferMargin);
  }
  return o;
}

}  // namespace

RunOptions runOptionsFromJson(const nlohmann::json& j) {
  try {
    return readRunOptions(j);
  } catch (const json::exception& e) {  // what the checks above do not foresee
    throw InvalidInput(std::string("options: malformed (") + e.what() + ")");
  }
}

}  // namespace coseg
