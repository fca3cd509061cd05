// SPDX-License-Identifier: GPL-3.0-or-later
// The guided co-segmentation end to end (coSegmentGuided, `coseg run
// --labeled`, the bench protocol) on planted families: it follows the
// labels where the unsupervised run cannot, keeps the labeled faces, says
// where the labels lack a part, refuses bad label files and never reads
// the truth of the other shapes.
#include <gtest/gtest.h>
#include <tbb/global_control.h>
#include <unistd.h>

#include <cmath>
#include <filesystem>
#include <nlohmann/json.hpp>

#include "common/cli_run.hpp"
#include "coseg/bench.hpp"
#include "coseg/guided.hpp"
#include "coseg/pipeline.hpp"
#include "coseg/synthetic.hpp"

namespace fs = std::filesystem;
using coseg::Guide;
using coseg::LabeledMesh;
using coseg::Mesh;

namespace {

struct Family {
  std::vector<Mesh> meshes;
  std::vector<Eigen::VectorXi> truth;  // per input face, in the family's own part ids
  std::vector<std::string> names, partNames;
};

Family family(coseg::SyntheticKind kind, int shapes, uint64_t seed, bool rotate = true) {
  coseg::SyntheticOptions o;
  o.kind = kind;
  o.shapes = shapes;
  o.minFaces = 2000;
  o.maxFaces = 3000;
  o.seed = seed;
  o.randomRotation = rotate;
  Family f;
  for (LabeledMesh& m : coseg::syntheticFamily(o)) {
    f.meshes.push_back(std::move(m.mesh));
    f.truth.push_back(m.labels);
    f.names.push_back(m.name);
    f.partNames = m.partNames;
  }
  return f;
}

/// The truth relabeled by `relabel` (old part -> new part), with new names.
Family relabeled(Family f, const std::vector<int>& relabel, const std::vector<std::string>& names) {
  for (Eigen::VectorXi& t : f.truth)
    for (Eigen::Index i = 0; i < t.size(); ++i) t[i] = relabel[static_cast<size_t>(t[i])];
  f.partNames = names;
  return f;
}

/// The guide of shapes `labeled` given their whole truth.
Guide guideOf(const Family& f, const std::vector<int>& labeled) {
  Guide g;
  g.labels.resize(f.meshes.size());
  g.files.resize(f.meshes.size());
  g.partNames = f.partNames;
  for (int i : labeled) g.labels[static_cast<size_t>(i)] = f.truth[static_cast<size_t>(i)];
  return g;
}

coseg::RunOptions runOptions(int k = 0) {
  coseg::RunOptions o;
  o.clusters = k;
  return o;
}

/// Mean share of the faces of the shapes not in `skip` whose label is the truth's.
double accuracyOnOthers(const Family& f, const std::vector<Eigen::VectorXi>& triangleLabels, std::vector<int> skip) {
  double sum = 0;
  int n = 0;
  for (size_t i = 0; i < f.meshes.size(); ++i) {
    if (std::find(skip.begin(), skip.end(), static_cast<int>(i)) != skip.end()) continue;
    const Eigen::VectorXi l = coseg::toInputFaces(f.meshes[i], triangleLabels[i]);
    sum += static_cast<double>((l.array() == f.truth[i].array()).count()) / static_cast<double>(l.size());
    ++n;
  }
  return sum / n;
}

/// The best one-to-one mapping's accuracy of an unsupervised labeling against the truth (k parts).
double bestMappingAccuracy(const Family& f, const std::vector<Eigen::VectorXi>& triangleLabels, int k) {
  std::vector<int> perm(static_cast<size_t>(k));
  for (int c = 0; c < k; ++c) perm[static_cast<size_t>(c)] = c;
  double best = 0;
  do {
    std::vector<Eigen::VectorXi> mapped = triangleLabels;
    for (Eigen::VectorXi& l : mapped)
      for (Eigen::Index t = 0; t < l.size(); ++t) l[t] = perm[static_cast<size_t>(l[t])];
    best = std::max(best, accuracyOnOthers(f, mapped, {}));
  } while (std::next_permutation(perm.begin(), perm.end()));
  return best;
}

TEST(GuidedRun, TwoUnlikePartsUnderOneLabelFollowTheLabels) {
  // Animals (torso, leg, head, tail) labeled as body = torso + tail, leg,
  // head: the thick torso and the thin tail under one label.
  const Family f = relabeled(family(coseg::SyntheticKind::Animal, 8, 3), {0, 1, 2, 0}, {"body", "leg", "head"});
  const coseg::CoSegmentation guided = coseg::coSegmentGuided(f.meshes, guideOf(f, {0}), runOptions());
  const double ours = accuracyOnOthers(f, guided.labels, {0});
  const coseg::CoSegmentation unsupervised = coseg::coSegment(f.meshes, runOptions(3));
  const double theirs = bestMappingAccuracy(f, unsupervised.labels, 3);
  EXPECT_GE(ours, 0.9);
  EXPECT_LT(theirs, ours - 0.1) << "the unsupervised run found the labels' parts by itself";
}

/// The centroid of the faces of `part`.
Eigen::RowVector3d partCentroid(const Mesh& m, const Eigen::VectorXi& truth, int part) {
  Eigen::RowVector3d sum = Eigen::RowVector3d::Zero();
  int n = 0;
  for (Eigen::Index t = 0; t < m.F.rows(); ++t)
    if (truth[t] == part) sum += (m.V.row(m.F(t, 0)) + m.V.row(m.F(t, 1)) + m.V.row(m.F(t, 2))) / 3, ++n;
  return sum / std::max(n, 1);
}

TEST(GuidedRun, OneUniformPartSplitByPositionFollowsTheLabels) {
  // Animals with their four alike legs split by where they stand: the two
  // nearer the head are front legs, the others hind legs.
  Family f = family(coseg::SyntheticKind::Animal, 8, 5);
  for (size_t i = 0; i < f.meshes.size(); ++i) {
    const Mesh& m = f.meshes[i];
    const Eigen::RowVector3d head = partCentroid(m, f.truth[i], 2), tail = partCentroid(m, f.truth[i], 3);
    const Eigen::RowVector3d axis = (head - tail).normalized(), mid = (head + tail) / 2;
    for (Eigen::Index t = 0; t < m.F.rows(); ++t) {
      const Eigen::RowVector3d c = (m.V.row(m.F(t, 0)) + m.V.row(m.F(t, 1)) + m.V.row(m.F(t, 2))) / 3;
      if (f.truth[i][t] == 1 && (c - mid).dot(axis) > 0) f.truth[i][t] = 4;
    }
  }
  f = relabeled(f, {0, 1, 2, 3, 4}, {"torso", "hind leg", "head", "tail", "front leg"});
  const coseg::CoSegmentation guided = coseg::coSegmentGuided(f.meshes, guideOf(f, {0}), runOptions());
  const double ours = accuracyOnOthers(f, guided.labels, {0});
  const coseg::CoSegmentation unsupervised = coseg::coSegment(f.meshes, runOptions(5));
  const double theirs = bestMappingAccuracy(f, unsupervised.labels, 5);
  EXPECT_GE(ours, 0.85);
  EXPECT_LT(theirs, ours - 0.05) << "the unsupervised run found the labels' parts by itself";
}

TEST(GuidedRun, LabeledFacesKeepTheirLabelsAndRunsAreDeterministic) {
  const Family f = family(coseg::SyntheticKind::Table, 6, 7);
  // Strokes on two shapes, and shape 2's strokes with the parts swapped: its
  // labeled faces keep even those labels.
  Guide g = guideOf(f, {});
  for (int i : {0, 2}) g.labels[static_cast<size_t>(i)] = coseg::strokeLabels(f.meshes[i], f.truth[i], 0.05);
  for (Eigen::Index t = 0; t < g.labels[2].size(); ++t)
    if (g.labels[2][t] >= 0) g.labels[2][t] = 1 - g.labels[2][t];
  const coseg::CoSegmentation r = coseg::coSegmentGuided(f.meshes, g, runOptions(2));
  for (int i : {0, 2}) {
    const Eigen::VectorXi l = coseg::toInputFaces(f.meshes[i], r.labels[i]);
    for (Eigen::Index t = 0; t < l.size(); ++t)
      if (g.labels[i][t] >= 0) ASSERT_EQ(l[t], g.labels[i][t]) << "shape " << i << ", face " << t;
  }
  EXPECT_EQ(r.clusters, 2);
  EXPECT_EQ(r.labeledShapes, (std::vector<int>{0, 2}));
  ASSERT_EQ(r.confidence.size(), f.meshes.size());
  tbb::global_control one(tbb::global_control::max_allowed_parallelism, 1);
  const coseg::CoSegmentation serial = coseg::coSegmentGuided(f.meshes, g, runOptions(2));
  for (size_t i = 0; i < f.meshes.size(); ++i) EXPECT_TRUE(serial.labels[i] == r.labels[i]) << "shape " << i;
}

TEST(GuidedRun, TheStartKeptIsTheOneWhoseLabelsCarryBackBetter) {
  const Family f = family(coseg::SyntheticKind::Animal, 6, 11);
  const Guide g = guideOf(f, {0});
  const coseg::CoSegmentation both = coseg::coSegmentGuided(f.meshes, g, runOptions());
  coseg::RunOptions clustersOnly = runOptions();
  clustersOnly.guided.transferSamples = 0;
  const coseg::CoSegmentation alone = coseg::coSegmentGuided(f.meshes, g, clustersOnly);
  EXPECT_EQ(alone.guidedStart, "clusters");
  EXPECT_TRUE(std::isnan(alone.carryBackTransfer));
  ASSERT_TRUE(std::isfinite(both.carryBackClusters) && std::isfinite(both.carryBackTransfer));
  EXPECT_GE(both.carryBackClusters, 0.0);
  EXPECT_LE(both.carryBackTransfer, 1.0);
  // The clusters' run is the same with or without the second start.
  EXPECT_DOUBLE_EQ(both.carryBackClusters, alone.carryBackClusters);
  const bool transfer = both.carryBackTransfer >= both.carryBackClusters + runOptions().guided.transferMargin;
  EXPECT_EQ(both.guidedStart, transfer ? "transfer" : "clusters");
  if (!transfer)
    for (size_t i = 0; i < f.meshes.size(); ++i) EXPECT_TRUE(both.labels[i] == alone.labels[i]) << "shape " << i;
  coseg::RunOptions bad = runOptions();
  bad.guided.transferSamples = 1;
  EXPECT_THROW(coseg::coSegmentGuided(f.meshes, g, bad), coseg::InvalidInput);
}

TEST(GuidedRun, KThatDisagreesWithTheLabelsIsRefused) {
  const Family f = family(coseg::SyntheticKind::Table, 3, 7);
  try {
    coseg::coSegmentGuided(f.meshes, guideOf(f, {0}), runOptions(3));
    FAIL() << "no error";
  } catch (const coseg::InvalidInput& e) {
    EXPECT_NE(std::string(e.what()).find("-k 3 disagrees with the 2 parts"), std::string::npos) << e.what();
  }
}

/// `mesh` without the faces of part `part` (and the vertices only they use).
std::pair<Mesh, Eigen::VectorXi> withoutPart(const Mesh& mesh, const Eigen::VectorXi& truth, int part) {
  std::vector<int> keep;
  for (Eigen::Index t = 0; t < mesh.F.rows(); ++t)
    if (truth[t] != part) keep.push_back(static_cast<int>(t));
  Eigen::MatrixXi F(static_cast<Eigen::Index>(keep.size()), 3);
  Eigen::VectorXi labels(static_cast<Eigen::Index>(keep.size()));
  std::vector<int> index(static_cast<size_t>(mesh.V.rows()), -1);
  std::vector<Eigen::RowVector3d> V;
  for (size_t j = 0; j < keep.size(); ++j) {
    for (int c = 0; c < 3; ++c) {
      int& v = index[static_cast<size_t>(mesh.F(keep[j], c))];
      if (v < 0) v = static_cast<int>(V.size()), V.push_back(mesh.V.row(mesh.F(keep[j], c)));
      F(static_cast<Eigen::Index>(j), c) = v;
    }
    labels[static_cast<Eigen::Index>(j)] = truth[keep[j]];
  }
  Eigen::MatrixXd Vm(static_cast<Eigen::Index>(V.size()), 3);
  for (size_t v = 0; v < V.size(); ++v) Vm.row(static_cast<Eigen::Index>(v)) = V[v];
  return {coseg::makeMesh(Vm, F, mesh.source), labels};
}

TEST(GuidedRun, APartTheLabeledShapesLackIsSaid) {
  // Animals; shapes 0-3 have lost their tails. Shape 0 is labeled (torso,
  // leg, head): the tails of shapes 4-7 are like no labeled part.
  Family f = family(coseg::SyntheticKind::Animal, 8, 11);
  for (int i = 0; i < 4; ++i) std::tie(f.meshes[i], f.truth[i]) = withoutPart(f.meshes[i], f.truth[i], 3);
  f.partNames = {"torso", "leg", "head"};
  const coseg::CoSegmentation r = coseg::coSegmentGuided(f.meshes, guideOf(f, {0}), runOptions());
  // Only shapes with a tail are warned of (here one of the four: the
  // others' tails share a start cluster with labeled legs).
  int warnedWithTail = 0;
  for (int i : r.warned) {
    EXPECT_GE(i, 4) << "shape " << i << " has no tail";
    warnedWithTail += i >= 4;
  }
  EXPECT_GE(warnedWithTail, 1);
  // On them, the tails' faces have far lower confidence than the rest.
  double tail = 0, tailArea = 0, rest = 0, restArea = 0;
  for (int i : r.warned) {
    const Eigen::VectorXd area = coseg::triangleAreas(f.meshes[i]);
    for (Eigen::Index t = 0; t < area.size(); ++t)
      (f.truth[i][t] == 3 ? tail : rest) += area[t] * r.confidence[i][t],
          (f.truth[i][t] == 3 ? tailArea : restArea) += area[t];
  }
  EXPECT_LT(tail / std::max(tailArea, 1e-300), 0.5 * rest / std::max(restArea, 1e-300));
}

TEST(GuidedBench, TheRunNeverSeesTheOtherShapesTruth) {
  const Family f = family(coseg::SyntheticKind::Table, 4, 13);
  coseg::LabeledSet set;
  set.names = f.names;
  set.meshes = f.meshes;
  set.meshFiles.assign(f.meshes.size(), "");
  set.truth = f.truth;
  set.partNames = f.partNames;
  set.labelCount = 2;
  const fs::path folder = fs::temp_directory_path() / ("coseg-guided-bench-" + std::to_string(::getpid()));
  const auto once = coseg::guidedBenchRun(set, {1}, coseg::GuidedProtocol::One, runOptions(), folder.string());
  for (size_t i = 0; i < set.truth.size(); ++i)
    if (i != 1) set.truth[i].setZero();  // every other shape's truth changed
  const auto again = coseg::guidedBenchRun(set, {1}, coseg::GuidedProtocol::One, runOptions(), folder.string());
  for (size_t i = 0; i < once.size(); ++i) EXPECT_TRUE(once[i] == again[i]) << "shape " << i;
  EXPECT_FALSE(fs::exists(folder));
}

TEST(GuidedCli, BadLabelFilesAreRefusedWithOneLineAndNothingWritten) {
  const fs::path dir = fs::temp_directory_path() / ("coseg-guided-cli-" + std::to_string(::getpid()));
  fs::remove_all(dir);
  fs::create_directories(dir / "labels");
  const Family f = family(coseg::SyntheticKind::Table, 3, 17);
  std::vector<LabeledMesh> members;
  for (size_t i = 0; i < f.meshes.size(); ++i) members.push_back({f.names[i], f.meshes[i], f.truth[i], f.partNames});
  coseg::writeFamily(members, (dir / "shapes").string());
  const std::string out = (dir / "out").string();
  const std::string shapes = (dir / "shapes").string(), labels = (dir / "labels").string();
  const std::string name = f.names[0];
  struct Case {
    std::string file, text, args, says;
  };
  const std::vector<Case> cases = {
      {name + ".seg", "0\n1\n", "", "labels, the mesh has"},
      {name + "_labels.txt", "top\n1 99999\n", "", "out of range"},
      {"nobody_labels.txt", "top\n1\n", "", "matches no input shape"},
      {name + "_labels.txt", "top\n1\nleg\n2\n", "-k 3", "-k 3 disagrees with the 2 parts"},
      {name + "_labels.txt", "", "", "empty label file"},
      {"", "", " --labeled " + (dir / "nowhere").string(), "no such label file or folder"},
      {name + "_labels.txt", "top\n1\nleg\n2\n", "-k auto", "with --labeled, -k is one number or absent"},
  };
  for (const Case& c : cases) {
    fs::remove_all(dir / "labels");
    fs::create_directories(dir / "labels");
    if (!c.file.empty()) coseg::testing::writeText(dir / "labels" / c.file, c.text);
    const std::string given = c.args.find("--labeled") != std::string::npos ? c.args : c.args + " --labeled " + labels;
    const coseg::testing::CliResult r = coseg::testing::runCoseg("run " + shapes + " -q --no-cache -o " + out + " " + given, dir);
    EXPECT_NE(r.status, 0) << c.says;
    EXPECT_NE(r.err.find(c.says), std::string::npos) << r.err;
    EXPECT_EQ(coseg::testing::lineCount(r.err), 1) << r.err;
    EXPECT_FALSE(fs::exists(out)) << c.says;
  }
  // A good file: the outputs, the confidences and the part names.
  fs::remove_all(dir / "labels");
  fs::create_directories(dir / "labels");
  coseg::writeFamily({members[0]}, labels);
  fs::remove(dir / "labels" / (name + ".off"));
  const coseg::testing::CliResult r = coseg::testing::runCoseg("run " + shapes + " -q --no-cache -o " + out + " --labeled " + labels, dir);
  ASSERT_EQ(r.status, 0) << r.err;
  for (const std::string& n : f.names) {
    EXPECT_TRUE(fs::exists(fs::path(out) / (n + ".seg"))) << n;
    EXPECT_TRUE(fs::exists(fs::path(out) / (n + ".conf"))) << n;
  }
  const nlohmann::json j = nlohmann::json::parse(coseg::testing::slurp(fs::path(out) / "coseg.json"));
  EXPECT_EQ(j.at("part_names"), nlohmann::json(f.partNames));
  EXPECT_EQ(j.at("guided").at("shapes").size(), 3u);
  const std::string start = j.at("guided").at("start");
  EXPECT_TRUE(start == "clusters" || start == "transfer") << start;
  EXPECT_TRUE(j.at("guided").at("carry_back").at("clusters").is_number());
  // Its model labels new shapes with the labels' parts.
  const std::string applied = (dir / "applied").string();
  const coseg::testing::CliResult a = coseg::testing::runCoseg(
      "apply -q --no-cache --model " + out + "/model.coseg " + shapes + " -o " + applied, dir);
  ASSERT_EQ(a.status, 0) << a.err;
  const nlohmann::json model = nlohmann::json::parse(coseg::testing::slurp(fs::path(applied) / "coseg.json"));
  EXPECT_EQ(model.at("part_names"), nlohmann::json(f.partNames));
  EXPECT_EQ(coseg::testing::slurp(fs::path(applied) / (name + ".seg")).size(),
            coseg::testing::slurp(fs::path(out) / (name + ".seg")).size());
  fs::remove_all(dir);
}

}  // namespace
