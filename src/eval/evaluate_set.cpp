// SPDX-License-Identifier: GPL-3.0-or-later
// Scores a set of shapes: the one label mapping of the set, the per-shape
// metrics, their means, and the two textual forms of the result.
#include <tbb/parallel_for.h>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <limits>
#include <sstream>
#include <string>

#include "coseg/errors.hpp"
#include "coseg/eval.hpp"

namespace coseg {
namespace {

constexpr double kNaN = std::numeric_limits<double>::quiet_NaN();

ShapeScore unscored(const std::string& name, const std::string& error) {
  ShapeScore s;
  s.name = name;
  s.accuracy = s.accuracyManyToOne = s.accuracyPerShape = s.randIndexError = s.cutDiscrepancy = kNaN;
  s.hammingRm = s.hammingRf = s.hamming = s.gce = s.lce = kNaN;
  s.scoredArea = kNaN;
  s.error = error;
  return s;
}

// Why a shape cannot be scored, or "" if it can.
std::string shapeProblem(const ShapeLabels& shape) {
  if (!shape.error.empty()) return shape.error;
  const auto n = shape.area.size();
  if (shape.truth.size() != n || shape.predicted.size() != n)
    return "'" + shape.name + "': truth has " + std::to_string(shape.truth.size()) + " faces, prediction " +
           std::to_string(shape.predicted.size()) + ", areas " + std::to_string(n);
  if (shape.mesh && shape.mesh->inputFaceCount != n)
    return "'" + shape.name + "': labels have " + std::to_string(n) + " faces, mesh '" + shape.mesh->source +
           "' has " + std::to_string(shape.mesh->inputFaceCount);
  if (!shape.human.empty() && !shape.mesh)
    return "'" + shape.name + "': human segmentations are scored on the mesh, and there is none";
  for (std::size_t h = 0; h < shape.human.size(); ++h)
    if (shape.human[h].size() != n)
      return "'" + shape.name + "': human segmentation " + std::to_string(h) + " has " +
             std::to_string(shape.human[h].size()) + " faces, the labels " + std::to_string(n);
  return "";
}

void appendJsonString(std::ostringstream& out, const std::string& s) {
  out << '"';
  for (const char c : s) {
    switch (c) {
      case '"': out << "\\\""; break;
      case '\\': out << "\\\\"; break;
      case '\n': out << "\\n"; break;
      case '\t': out << "\\t"; break;
      case '\r': out << "\\r"; break;
      default:
        if (static_cast<unsigned char>(c) < 0x20) {
          char buffer[8];
          std::snprintf(buffer, sizeof buffer, "\\u%04x", static_cast<unsigned char>(c));
          out << buffer;
        } else {
          out << c;
        }
    }
  }
  out << '"';
}

void appendJsonNumber(std::ostringstream& out, double x) {
  if (!std::isfinite(x)) {
    out << "null";
    return;
  }
  char buffer[32];
  std::snprintf(buffer, sizeof buffer, "%.10g", x);
  out << buffer;
}

// Mean of the finite values (NaN if there are none).
double finiteMean(const std::vector<double>& values) {
  double sum = 0;
  int count = 0;
  for (const double v : values)
    if (std::isfinite(v)) {
      sum += v;
      ++count;
    }
  return count > 0 ? sum / count : kNaN;
}

}  // namespace

HumanScore meanHumanScore(const std::vector<HumanScore>& scores) {
  HumanScore mean;
  if (scores.empty()) return mean;
  const auto of = [&](double HumanScore::*measure) {
    std::vector<double> values;
    for (const HumanScore& s : scores) values.push_back(s.*measure);
    return finiteMean(values);
  };
  for (const HumanScore& s : scores) mean.segmentations += s.segmentations;
  for (double HumanScore::*measure :
       {&HumanScore::randIndexError, &HumanScore::randIndexErrorArea, &HumanScore::randIndexErrorLabels,
        &HumanScore::cutDiscrepancy, &HumanScore::hammingRm, &HumanScore::hammingRf, &HumanScore::hamming,
        &HumanScore::gce, &HumanScore::lce})
    mean.*measure = of(measure);
  return mean;
}

SetScore evaluateSet(const std::vector<ShapeLabels>& shapes, const EvaluateOptions& options) {
  const int count = static_cast<int>(shapes.size());
  SetScore result;
  result.shapes.resize(count);

  // Overlap matrices of the scorable shapes (cheap: one pass over faces).
  std::vector<LabelOverlap> overlaps(count);
  std::vector<char> scorable(count, 0);
  for (int s = 0; s < count; ++s) {
    std::string problem = shapeProblem(shapes[s]);
    if (problem.empty()) {
      try {
        overlaps[s] = labelOverlap(shapes[s].area, shapes[s].truth, shapes[s].predicted);
        if (!(overlaps[s].totalArea > 0))
          problem = "'" + shapes[s].name + "': no face of positive area is labeled in the ground truth";
      } catch (const InvalidInput& e) {
        problem = "'" + shapes[s].name + "': " + e.what();
      }
    }
    if (problem.empty())
      scorable[s] = 1;
    else
      result.shapes[s] = unscored(shapes[s].name, problem);
  }

  // The set mapping: one assignment on the sum of the shapes' overlap
  // matrices, each divided by its own scored area so that every shape weighs
  // the same, as the per-shape mean of Eq. 8 does.
  std::vector<int> predictedLabels, truthLabels;
  for (int s = 0; s < count; ++s) {
    if (!scorable[s]) continue;
    for (const int l : overlaps[s].predictedLabels)
      if (l >= 0) predictedLabels.push_back(l);
    for (const int t : overlaps[s].truthLabels) truthLabels.push_back(t);
  }
  std::sort(predictedLabels.begin(), predictedLabels.end());
  predictedLabels.erase(std::unique(predictedLabels.begin(), predictedLabels.end()), predictedLabels.end());
  std::sort(truthLabels.begin(), truthLabels.end());
  truthLabels.erase(std::unique(truthLabels.begin(), truthLabels.end()), truthLabels.end());
  const auto position = [](const std::vector<int>& sorted, int value) {
    return static_cast<Eigen::Index>(std::lower_bound(sorted.begin(), sorted.end(), value) - sorted.begin());
  };
  Eigen::MatrixXd weight = Eigen::MatrixXd::Zero(static_cast<Eigen::Index>(predictedLabels.size()),
                                                 static_cast<Eigen::Index>(truthLabels.size()));
  for (int s = 0; s < count; ++s) {
    if (!scorable[s]) continue;
    const LabelOverlap& o = overlaps[s];
    for (std::size_t p = 0; p < o.predictedLabels.size(); ++p) {
      if (o.predictedLabels[p] < 0) continue;
      const Eigen::Index row = position(predictedLabels, o.predictedLabels[p]);
      for (std::size_t t = 0; t < o.truthLabels.size(); ++t)
        weight(row, position(truthLabels, o.truthLabels[t])) +=
            o.area(static_cast<Eigen::Index>(p), static_cast<Eigen::Index>(t)) / o.totalArea;
    }
  }
  const std::vector<int> column = maximumWeightAssignment(weight);
  result.mapping.assign(predictedLabels.empty() ? 0 : predictedLabels.back() + 1, -1);
  for (std::size_t p = 0; p < predictedLabels.size(); ++p)
    if (column[p] >= 0) result.mapping[predictedLabels[p]] = truthLabels[column[p]];
  // The many-to-one mapping: each predicted label to the truth label it
  // overlaps most on the same weights (the lowest on ties).
  result.manyToOneMapping.assign(result.mapping.size(), -1);
  for (std::size_t p = 0; p < predictedLabels.size(); ++p) {
    Eigen::Index best = 0;
    weight.row(static_cast<Eigen::Index>(p)).maxCoeff(&best);
    if (weight.cols() > 0) result.manyToOneMapping[predictedLabels[p]] = truthLabels[best];
  }

  // Per-shape metrics, each shape into its own slot.
  tbb::parallel_for(0, count, [&](int s) {
    if (!scorable[s]) return;
    const ShapeLabels& shape = shapes[s];
    ShapeScore score;
    score.name = shape.name;
    score.faceCount = static_cast<int>(shape.area.size());
    score.scoredArea = overlaps[s].totalArea;
    try {
      score.accuracy = accuracy(shape.area, shape.truth, shape.predicted, result.mapping);
      score.accuracyManyToOne = accuracy(shape.area, shape.truth, shape.predicted, result.manyToOneMapping);
      if (options.accuracyOnly) {
        score.accuracyPerShape = score.randIndexError = score.cutDiscrepancy = kNaN;
        score.hammingRm = score.hammingRf = score.hamming = score.gce = score.lce = kNaN;
        result.shapes[s] = score;
        return;
      }
      score.accuracyPerShape = accuracyPerShape(shape.area, shape.truth, shape.predicted);
      score.randIndexError = randIndexError(shape.area, shape.truth, shape.predicted);
      const HammingDistance h = hammingDistance(shape.area, shape.truth, shape.predicted);
      score.hammingRm = h.missingRate;
      score.hammingRf = h.falseAlarmRate;
      score.hamming = h.distance;
      const ConsistencyError c = consistencyError(shape.area, shape.truth, shape.predicted);
      score.gce = c.global;
      score.lce = c.local;
      score.cutDiscrepancy = options.cutDiscrepancy && shape.mesh
                                 ? cutDiscrepancy(*shape.mesh, shape.truth, shape.predicted)
                                 : kNaN;
      if (!shape.human.empty()) score.human = scoreAgainstHumans(*shape.mesh, shape.predicted, shape.human);
    } catch (const Error& e) {
      score = unscored(shape.name, "'" + shape.name + "': " + e.what());
    }
    result.shapes[s] = score;
  });

  // Means over the scored shapes, in shape order.
  std::vector<double> acc, accMany, accShape, ri, cd, rm, rf, hd, gce, lce;
  std::vector<HumanScore> human;
  for (const ShapeScore& s : result.shapes) {
    if (!s.error.empty()) {
      ++result.failedCount;
      continue;
    }
    ++result.scoredCount;
    if (s.human.segmentations > 0) human.push_back(s.human);
    acc.push_back(s.accuracy);
    accMany.push_back(s.accuracyManyToOne);
    accShape.push_back(s.accuracyPerShape);
    ri.push_back(s.randIndexError);
    cd.push_back(s.cutDiscrepancy);
    rm.push_back(s.hammingRm);
    rf.push_back(s.hammingRf);
    hd.push_back(s.hamming);
    gce.push_back(s.gce);
    lce.push_back(s.lce);
  }
  result.accuracy = finiteMean(acc);
  result.accuracyManyToOne = finiteMean(accMany);
  result.accuracyPerShape = finiteMean(accShape);
  result.randIndexError = finiteMean(ri);
  result.cutDiscrepancy = finiteMean(cd);
  result.hammingRm = finiteMean(rm);
  result.hammingRf = finiteMean(rf);
  result.hamming = finiteMean(hd);
  result.gce = finiteMean(gce);
  result.lce = finiteMean(lce);
  result.human = meanHumanScore(human);
  return result;
}

std::string formatScoreTable(const SetScore& score) {
  std::ostringstream out;
  const auto number = [](double x) {
    char buffer[16];
    if (std::isfinite(x))
      std::snprintf(buffer, sizeof buffer, "%8.4f", x);
    else
      std::snprintf(buffer, sizeof buffer, "%8s", "-");
    return std::string(buffer);
  };
  std::size_t width = 5;
  for (const ShapeScore& s : score.shapes) width = std::max(width, s.name.size());
  const auto name = [&](const std::string& n) { return n + std::string(width - n.size() + 1, ' '); };
  out << name("shape") << "accuracy acc/shap RI error  cut dis  Hamming       Rm       Rf      GCE      LCE\n";
  const auto row = [&](const std::string& label, double a, double ap, double ri, double cd, double h, double rm,
                       double rf, double g, double l) {
    out << name(label) << number(a) << ' ' << number(ap) << ' ' << number(ri) << ' ' << number(cd) << ' '
        << number(h) << ' ' << number(rm) << ' ' << number(rf) << ' ' << number(g) << ' ' << number(l) << '\n';
  };
  for (const ShapeScore& s : score.shapes)
    if (s.error.empty())
      row(s.name, s.accuracy, s.accuracyPerShape, s.randIndexError, s.cutDiscrepancy, s.hamming, s.hammingRm,
          s.hammingRf, s.gce, s.lce);
  row("mean", score.accuracy, score.accuracyPerShape, score.randIndexError, score.cutDiscrepancy, score.hamming,
      score.hammingRm, score.hammingRf, score.gce, score.lce);
  out << score.scoredCount << " shape(s) scored, " << score.failedCount << " failed\n";
  for (const ShapeScore& s : score.shapes)
    if (!s.error.empty()) out << "  failed " << s.name << ": " << s.error << '\n';
  out << "mapping (predicted -> truth):";
  bool any = false;
  for (std::size_t l = 0; l < score.mapping.size(); ++l) {
    if (score.mapping[l] < 0) continue;
    any = true;
    const int t = score.mapping[l];
    out << ' ' << l << "->" << t;
    if (t < static_cast<int>(score.truthPartNames.size())) out << " (" << score.truthPartNames[t] << ")";
  }
  out << (any ? "\n" : " none\n");
  const bool anyHuman = std::any_of(score.shapes.begin(), score.shapes.end(),
                                    [](const ShapeScore& s) { return s.human.segmentations > 0; });
  if (!anyHuman) return out.str();
  out << "against the human segmentations (each label split into its connected pieces; RI label: as it is):\n"
      << name("shape") << "  humans RI error  RI area RI label  cut dis  Hamming       Rm       Rf      GCE      LCE\n";
  const auto humanRow = [&](const std::string& label, const HumanScore& h) {
    char count[16];
    std::snprintf(count, sizeof count, "%8d", h.segmentations);
    out << name(label) << count;
    for (const double x : {h.randIndexError, h.randIndexErrorArea, h.randIndexErrorLabels, h.cutDiscrepancy, h.hamming,
                           h.hammingRm, h.hammingRf, h.gce, h.lce})
      out << ' ' << number(x);
    out << '\n';
  };
  for (const ShapeScore& s : score.shapes)
    if (s.error.empty() && s.human.segmentations > 0) humanRow(s.name, s.human);
  humanRow("mean", score.human);
  return out.str();
}

std::string scoreToJson(const SetScore& score) {
  std::ostringstream out;
  const auto field = [&](const char* key, double x) {
    out << '"' << key << "\":";
    appendJsonNumber(out, x);
    out << ',';
  };
  const auto humanFields = [&](const HumanScore& h) {
    out << "\"human_segmentations\":" << h.segmentations << ',';
    field("human_rand_index_error", h.randIndexError);
    field("human_rand_index_error_area", h.randIndexErrorArea);
    field("human_rand_index_error_labels", h.randIndexErrorLabels);
    field("human_cut_discrepancy", h.cutDiscrepancy);
    field("human_hamming_rm", h.hammingRm);
    field("human_hamming_rf", h.hammingRf);
    field("human_hamming", h.hamming);
    field("human_gce", h.gce);
    field("human_lce", h.lce);
  };
  out << '{';
  field("accuracy", score.accuracy);
  field("accuracy_many_to_one", score.accuracyManyToOne);
  field("accuracy_per_shape", score.accuracyPerShape);
  field("rand_index_error", score.randIndexError);
  field("cut_discrepancy", score.cutDiscrepancy);
  field("hamming_rm", score.hammingRm);
  field("hamming_rf", score.hammingRf);
  field("hamming", score.hamming);
  field("gce", score.gce);
  field("lce", score.lce);
  humanFields(score.human);
  out << "\"scored\":" << score.scoredCount << ",\"failed\":" << score.failedCount << ",\"mapping\":[";
  for (std::size_t l = 0; l < score.mapping.size(); ++l) out << (l ? "," : "") << score.mapping[l];
  out << "],\"truth_part_names\":[";
  for (std::size_t t = 0; t < score.truthPartNames.size(); ++t) {
    if (t) out << ',';
    appendJsonString(out, score.truthPartNames[t]);
  }
  out << "],\"shapes\":[";
  for (std::size_t i = 0; i < score.shapes.size(); ++i) {
    const ShapeScore& s = score.shapes[i];
    out << (i ? "," : "") << "{\"name\":";
    appendJsonString(out, s.name);
    out << ',';
    field("accuracy", s.accuracy);
    field("accuracy_per_shape", s.accuracyPerShape);
    field("rand_index_error", s.randIndexError);
    field("cut_discrepancy", s.cutDiscrepancy);
    field("hamming_rm", s.hammingRm);
    field("hamming_rf", s.hammingRf);
    field("hamming", s.hamming);
    field("gce", s.gce);
    field("lce", s.lce);
    humanFields(s.human);
    out << "\"faces\":" << s.faceCount << ',';
    field("scored_area", s.scoredArea);
    out << "\"error\":";
    if (s.error.empty())
      out << "null";
    else
      appendJsonString(out, s.error);
    out << '}';
  }
  out << "]}";
  return out.str();
}

}  // namespace coseg
