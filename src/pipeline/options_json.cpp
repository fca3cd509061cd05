// SPDX-License-Identifier: GPL-3.0-or-later
// Every knob of a run as JSON: what `coseg run --print-defaults` prints and
// coseg.json records.
#include <array>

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
          {"refine", refineJson(o.refine)}};
}

}  // namespace coseg
