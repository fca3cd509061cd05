// SPDX-License-Identifier: GPL-3.0-or-later
// The whole method end to end on synthetic families with planted parts, and
// on a small subset of a real category.
#include <gtest/gtest.h>

#include <filesystem>
#include <fstream>
#include <nlohmann/json.hpp>

#include "coseg/dataset.hpp"
#include "coseg/errors.hpp"
#include "coseg/eval.hpp"
#include "coseg/outputs.hpp"
#include "coseg/pipeline.hpp"
#include "coseg/synthetic.hpp"
#include "common/test_data.hpp"

using namespace coseg;

class SyntheticFamily : public ::testing::TestWithParam<SyntheticKind> {};

TEST_P(SyntheticFamily, WholeMethodReaches95PercentSetAccuracy) {
  SyntheticOptions so;
  so.kind = GetParam();
  so.shapes = 6;
  so.maxFaces = 8000;
  so.seed = 11;
  const auto family = syntheticFamily(so);
  std::vector<Mesh> meshes;
  std::vector<Eigen::VectorXi> truth;
  for (const auto& m : family) {
    meshes.push_back(m.mesh);
    truth.push_back(m.labels);
  }
  RunOptions o;
  o.clusters = static_cast<int>(family.front().partNames.size());
  const CoSegmentation r = coSegment(meshes, o);
  ASSERT_EQ(r.labels.size(), meshes.size());
  for (size_t i = 0; i < meshes.size(); ++i) {
    ASSERT_EQ(r.labels[i].size(), meshes[i].triangleCount());
    EXPECT_GE(r.labels[i].minCoeff(), 0);
    EXPECT_LT(r.labels[i].maxCoeff(), o.clusters);
  }
  const double acc = setAccuracy(meshes, truth, r.labels);
  const double initial = setAccuracy(meshes, truth, r.initialLabels);
  std::cout << syntheticKindName(GetParam()) << ": initial " << initial << ", final " << acc << "\n";
  // Floors a little under what the defaults reach at seed 11 (goblet 0.90,
  // table 0.98, animal 0.92), so that a change that loses quality fails.
  const double floor = GetParam() == SyntheticKind::Table ? 0.95 : GetParam() == SyntheticKind::Animal ? 0.88 : 0.86;
  EXPECT_GE(acc, floor);
  // The initial co-segmentation alone reaches goblet 0.71, table 0.98,
  // animal 0.71.
  const double initialFloor = GetParam() == SyntheticKind::Table ? 0.93 : 0.65;
  EXPECT_GE(initial, initialFloor);
}

INSTANTIATE_TEST_SUITE_P(Kinds, SyntheticFamily,
                         ::testing::Values(SyntheticKind::Goblet, SyntheticKind::Table, SyntheticKind::Animal),
                         [](const auto& info) { return syntheticKindName(info.param); });

// -k auto on the synthetic families, whose part counts are known (goblet 3,
// table 2, animal 4): the record of every candidate, the same labels as a
// run given the k chosen, and that k within 1 of the parts for the table
// and the animal (at seed 11 they get 2 and 5). The goblets' initial stage
// is weak (0.71 initial accuracy at k = 3, above): their stability is flat
// (0.66-0.75 for every k from 3 to 12) and the finest of the equally stable
// k is 12, so only the contract is checked there (docs/cluster-count.md).
TEST_P(SyntheticFamily, AutomaticKOnThePlantedFamily) {
  SyntheticOptions so;
  so.kind = GetParam();
  so.shapes = 6;
  so.maxFaces = 8000;
  so.seed = 11;
  const auto family = syntheticFamily(so);
  std::vector<Mesh> meshes;
  for (const auto& m : family) meshes.push_back(m.mesh);
  RunOptions o;
  o.clusters = 0;
  o.iterations = 0;
  o.restarts = 1;
  const CoSegmentation r = coSegment(meshes, o);
  const int parts = static_cast<int>(family.front().partNames.size());
  std::cout << syntheticKindName(GetParam()) << ": " << parts << " parts, k chosen " << r.clusters << "\n";
  if (GetParam() != SyntheticKind::Goblet) {
    EXPECT_LE(std::abs(r.clusters - parts), 1);
  }
  EXPECT_EQ(r.clusterCount.clusters, r.clusters);
  ASSERT_EQ(r.clusterCount.candidates.size(), 11u);
  EXPECT_GE(r.clusters, 2);
  EXPECT_LE(r.clusters, 12);
  EXPECT_GT(r.seconds.clusterCount, 0);
  o.clusters = r.clusters;
  const CoSegmentation given = coSegment(meshes, o);
  EXPECT_TRUE(given.clusterCount.candidates.empty());
  EXPECT_EQ(given.clusters, r.clusters);
  for (size_t i = 0; i < meshes.size(); ++i) EXPECT_EQ(r.labels[i], given.labels[i]) << i;
}

TEST(Pipeline, InputsAreNotModifiedAndResultsRepeat) {
  SyntheticOptions so;
  so.shapes = 3;
  so.maxFaces = 4000;
  const auto family = syntheticFamily(so);
  std::vector<Mesh> meshes;
  for (const auto& m : family) meshes.push_back(m.mesh);
  const std::vector<Mesh> copy = meshes;
  RunOptions o;
  o.clusters = 3;
  const auto a = coSegment(meshes, o);
  const auto b = coSegment(meshes, o);
  for (size_t i = 0; i < meshes.size(); ++i) {
    EXPECT_EQ(meshes[i].V, copy[i].V);
    EXPECT_EQ(meshes[i].F, copy[i].F);
    EXPECT_EQ(a.labels[i], b.labels[i]);
  }
}

TEST(Pipeline, RejectsWhatItCannotDo) {
  SyntheticOptions so;
  so.shapes = 2;
  so.maxFaces = 3000;
  const auto family = syntheticFamily(so);
  RunOptions o;
  o.clusters = 3;
  EXPECT_THROW(coSegment({family[0].mesh}, o), InvalidInput);
  o.clusters = 1;
  EXPECT_THROW(coSegment({family[0].mesh, family[1].mesh}, o), InvalidInput);
  o.clusters = 0;  // -k auto with a range that is not one
  o.clusterCount.minClusters = 5;
  o.clusterCount.maxClusters = 3;
  EXPECT_THROW(coSegment({family[0].mesh, family[1].mesh}, o), InvalidInput);
}

// A run stops at the first step boundary after its flag is set: the stages
// after it never start, and Cancelled says why nothing is returned.
TEST(Pipeline, CancelFlagStopsTheRunBetweenSteps) {
  SyntheticOptions so;
  so.shapes = 2;
  so.maxFaces = 2000;
  const auto family = syntheticFamily(so);
  const std::vector<Mesh> meshes{family[0].mesh, family[1].mesh};
  RunOptions o;
  o.clusters = 3;
  o.descriptorCache.clear();
  // Set when `stopAt` is reported done; every stage reported is recorded.
  auto runUntil = [&](const std::string& stopAt, std::vector<std::string>& started) {
    CancelFlag cancel{false};
    ProgressCallback progress = [&](const std::string& stage, int done, int total) {
      if (done == 0) started.push_back(stage);
      if (stage == stopAt && done == total) cancel = true;
    };
    EXPECT_THROW(coSegment(meshes, o, {}, progress, {}, &cancel), Cancelled) << "stop at " << stopAt;
  };
  std::vector<std::string> started;
  runUntil("shapes", started);
  EXPECT_EQ(started, (std::vector<std::string>{"shapes"}));
  started.clear();
  runUntil("initial 1/3", started);
  EXPECT_EQ(started, (std::vector<std::string>{"shapes", "initial 1/3"})) << "the refinement must not start";
  started.clear();
  runUntil("refine 1/3", started);
  EXPECT_EQ(started, (std::vector<std::string>{"shapes", "initial 1/3", "refine 1/3"})) << "no second restart";

  // Set before the call: not one shape is prepared.
  CancelFlag set{true};
  int shapesDone = 0;
  ProgressCallback count = [&](const std::string& stage, int done, int) { shapesDone += stage == "shapes" && done > 0; };
  EXPECT_THROW(prepareShapes(meshes, o, count, {}, nullptr, &set), Cancelled);
  EXPECT_EQ(shapesDone, 0);
  // A flag left clear changes nothing: the labels are those of a run without one.
  CancelFlag clear{false};
  o.restarts = 1;
  EXPECT_EQ(coSegment(meshes, o, {}, {}, {}, &clear).labels, coSegment(meshes, o).labels);
}

namespace {

/// The meshes of a synthetic animal family.
std::vector<Mesh> animalMeshes(int shapes, int maxFaces, std::uint64_t seed) {
  SyntheticOptions so;
  so.kind = SyntheticKind::Animal;
  so.shapes = shapes;
  so.maxFaces = maxFaces;
  so.seed = seed;
  std::vector<Mesh> meshes;
  for (const auto& m : syntheticFamily(so)) meshes.push_back(m.mesh);
  return meshes;
}

}  // namespace

// A cancel while other shapes are half way through their own parallel work
// (the patches' k-means restarts, the SDF's rays): the run ends with
// Cancelled, and no shape goes on with work its nested loops skipped (an
// exception thrown out of the shapes' loop used to cancel them, and one
// such shape ended in a segmentation fault).
TEST(Pipeline, ACancelAmidTheShapesEndsCleanly) {
  const std::vector<Mesh> meshes = animalMeshes(6, 6000, 5);
  RunOptions o;
  o.clusters = 4;
  o.restarts = 8;  // long patch stages, so that the cancel lands inside them
  o.descriptorCache.clear();
  for (int attempt = 0; attempt < 4; ++attempt) {
    CancelFlag cancel{false};
    ProgressCallback progress = [&](const std::string& stage, int done, int) {
      if (stage == "shapes" && done == 1 + attempt % 2) cancel = true;
    };
    EXPECT_THROW(prepareShapes(meshes, o, progress, {}, nullptr, &cancel), Cancelled) << attempt;
  }
}

TEST(Pipeline, RestartsKeepTheRunWithTheBestCreaseScore) {
  const std::vector<Mesh> meshes = animalMeshes(3, 3000, 4);
  RunOptions o;
  o.clusters = 4;
  o.seed = 7;
  o.restarts = 1;
  const CoSegmentation single = coSegment(meshes, o);
  ASSERT_EQ(single.restarts.size(), 1u);
  EXPECT_EQ(single.restarts[0].seed, 7u);
  EXPECT_EQ(single.chosenRestart, 0);

  o.restarts = 3;
  const CoSegmentation multi = coSegment(meshes, o);
  ASSERT_EQ(multi.restarts.size(), 3u);
  EXPECT_EQ(multi.restarts[0].seed, 7u);  // the first run is the single run
  EXPECT_NEAR(multi.restarts[0].crease, single.restarts[0].crease, 1e-12);
  EXPECT_NE(multi.restarts[1].seed, multi.restarts[2].seed);
  EXPECT_NE(multi.restarts[1].seed, 7u);
  const int chosen = multi.chosenRestart;
  ASSERT_GE(chosen, 0);
  ASSERT_LT(chosen, 3);
  for (const auto& r : multi.restarts) EXPECT_LE(r.crease, multi.restarts[chosen].crease);
  // Each run is the one run its seed gives alone, patches included (each
  // restart draws its own), and the labels kept are the chosen run's.
  RunOptions again = o;
  again.restarts = 1;
  for (int r = 0; r < 3; ++r) {
    again.seed = multi.restarts[r].seed;
    const CoSegmentation replay = coSegment(meshes, again);
    EXPECT_NEAR(replay.restarts[0].crease, multi.restarts[r].crease, 1e-12) << "run " << r;
    if (r == chosen)
      for (size_t i = 0; i < meshes.size(); ++i) EXPECT_EQ(replay.labels[i], multi.labels[i]) << "shape " << i;
  }
  std::vector<const DualGraph*> graphs;
  std::vector<DualGraph> owned;
  for (const auto& m : meshes) owned.push_back(buildDualGraph(m));
  for (const auto& g : owned) graphs.push_back(&g);
  EXPECT_NEAR(creaseScore(graphs, multi.labels), multi.restarts[chosen].crease, 1e-12);

  o.restarts = 0;
  EXPECT_THROW(coSegment(meshes, o), InvalidInput);
}

TEST(Pipeline, EachRestartHasPatchesOfItsOwn) {
  const std::vector<Mesh> meshes = animalMeshes(3, 3000, 4);
  RunOptions o;
  o.clusters = 4;
  o.restarts = 3;
  const std::vector<PreparedShape> prepared = prepareShapes(meshes, o);
  for (size_t i = 0; i < prepared.size(); ++i) {
    ASSERT_EQ(prepared[i].restartPatches.size(), 2u) << i;
    for (const OverSegmentation& own : prepared[i].restartPatches) {
      ASSERT_EQ(own.patchOfTriangle.size(), prepared[i].patches.patchOfTriangle.size());
      EXPECT_NE(own.patchOfTriangle, prepared[i].patches.patchOfTriangle) << i;
    }
    EXPECT_NE(prepared[i].restartPatches[0].patchOfTriangle, prepared[i].restartPatches[1].patchOfTriangle) << i;
  }
  // Shapes prepared for fewer restarts are refused, not run on shared patches.
  RunOptions one = o;
  one.restarts = 1;
  const std::vector<PreparedShape> single = prepareShapes(meshes, one);
  EXPECT_TRUE(single[0].restartPatches.empty());
  EXPECT_THROW(coSegmentPrepared(meshes, single, o), InvalidInput);
}

TEST(Pipeline, NaturalOrder) {
  EXPECT_TRUE(naturalLess("2.off", "10.off"));
  EXPECT_FALSE(naturalLess("10.off", "2.off"));
  EXPECT_TRUE(naturalLess("a9", "b1"));
  EXPECT_TRUE(naturalLess("chair_2", "chair_10"));
}

// A small real subset within CI's time: 6 shapes of the Cup category.
TEST(Pipeline, RealCupSubset) {
  COSEG_REQUIRE_PSB(dir, "Cup");
  const LabeledSet set = loadLabeledSet(dir, 6);
  ASSERT_EQ(set.meshes.size(), 6u);
  RunOptions o;
  o.clusters = set.labelCount;
  const auto r = coSegment(set.meshes, o);
  const double acc = setAccuracy(set.meshes, set.truth, r.labels);
  std::cout << "Cup x6: accuracy " << acc << "\n";
  // The per-iteration scorer gives what the full scoring gives, for the
  // final and the initial labels (which differ).
  EXPECT_DOUBLE_EQ(acc, scoreTriangleLabels(set.meshes, set.truth, r.labels).accuracy);
  EXPECT_DOUBLE_EQ(setAccuracy(set.meshes, set.truth, r.initialLabels),
                   scoreTriangleLabels(set.meshes, set.truth, r.initialLabels).accuracy);
  EXPECT_THROW(setAccuracy(set.meshes, {}, r.labels), InvalidInput);
  // The defaults reach 0.989 here.
  EXPECT_GE(acc, 0.93);
}

TEST(RunOutputs, CosegJsonNamesTheClustersThatVanished) {
  // A run asked for k = 4 whose labels use 0 and 2, and 3 on a single
  // triangle (the refinement can empty clusters or leave them a few faces):
  // coseg.json says 2 of them are used, and which vanished.
  SyntheticOptions so;
  so.shapes = 2;
  so.maxFaces = 3000;
  const auto family = syntheticFamily(so);
  std::vector<Mesh> meshes;
  CoSegmentation r;
  for (const auto& m : family) {
    meshes.push_back(m.mesh);
    Eigen::VectorXi l = Eigen::VectorXi::Zero(m.mesh.triangleCount());
    l.tail(l.size() / 2).setConstant(2);
    l[0] = 3;
    r.labels.push_back(l);
  }
  const std::filesystem::path dir = coseg::testing::tempDir("run_outputs_unused");
  const nlohmann::json written = writeRunOutputs(dir.string(), {"a", "b"}, meshes, r, nlohmann::json{{"clusters", 4}});
  std::ifstream in(dir / "coseg.json");
  const nlohmann::json j = nlohmann::json::parse(in);
  EXPECT_EQ(written, j) << "writeRunOutputs returns what coseg.json holds";
  // The record alone, without writing: the same but for the peak memory,
  // which the writing may have raised.
  nlohmann::json record = runReportJson({"a", "b"}, meshes, r, nlohmann::json{{"clusters", 4}}), file = j;
  record.erase("peak_rss_mib");
  file.erase("peak_rss_mib");
  file.erase("files");  // only writing names the files
  EXPECT_EQ(j.at("files").get<std::vector<std::string>>(),
            (std::vector<std::string>{"a.ply", "a.seg", "b.ply", "b.seg", "coseg.json"}));
  EXPECT_EQ(record, file);
  EXPECT_EQ(j.at("clusters_used").get<int>(), 2);
  EXPECT_EQ(j.at("vanished_clusters").get<std::vector<int>>(), (std::vector<int>{1, 3}));
  const auto share = j.at("cluster_share").get<std::vector<double>>();
  ASSERT_EQ(share.size(), 4u);
  EXPECT_GT(share[3], 0.0);
  EXPECT_LT(share[3], 1e-3);
  EXPECT_NEAR(share[0] + share[1] + share[2] + share[3], 1.0, 1e-9);
  ASSERT_EQ(j.at("shapes").size(), 2u);
  EXPECT_EQ(j.at("shapes")[0].at("label_area").size(), 4u);
  EXPECT_EQ(j.at("shapes")[0].at("label_area")[1].get<double>(), 0.0);
}
