// SPDX-License-Identifier: GPL-3.0-or-later
// model.coseg (model.hpp): a solved set's model labels new shapes of the
// family as the set was labeled, flags shapes of another family, survives
// its file exactly, and refuses bad files with a clear error.
#include <gtest/gtest.h>

#include <tbb/global_control.h>
#include <unistd.h>

#include <filesystem>
#include <fstream>
#include <iterator>

#include "coseg/dataset.hpp"
#include "coseg/errors.hpp"
#include "coseg/eval.hpp"
#include "coseg/model.hpp"
#include "coseg/pipeline.hpp"
#include "coseg/synthetic.hpp"

using namespace coseg;
namespace fs = std::filesystem;

namespace {

struct Family {
  std::vector<Mesh> meshes;
  std::vector<Eigen::VectorXi> truth;
  int parts = 0;
};

Family family(SyntheticKind kind, int shapes, std::uint64_t seed) {
  SyntheticOptions so;
  so.kind = kind;
  so.shapes = shapes;
  so.maxFaces = 5000;
  so.seed = seed;
  Family f;
  for (const auto& m : syntheticFamily(so)) {
    f.meshes.push_back(m.mesh);
    f.truth.push_back(m.labels);
    f.parts = static_cast<int>(m.partNames.size());
  }
  return f;
}

/// A solved table family and its model, made once.
struct Solved {
  Family set;
  RunOptions options;
  CoSegmentation result;
  CosegModel model;
};

const Solved& solvedTables() {
  static const Solved solved = [] {
    Solved s;
    s.set = family(SyntheticKind::Table, 6, 11);
    s.options.clusters = s.set.parts;
    s.options.restarts = 1;
    s.result = coSegment(s.set.meshes, s.options, {}, {}, {}, nullptr, &s.model);
    return s;
  }();
  return solved;
}

/// The mean accuracy of `labels` (per triangle) under a fixed mapping.
double accuracyUnder(const Family& f, const std::vector<AppliedShape>& applied, const std::vector<int>& mapping) {
  double sum = 0;
  for (size_t i = 0; i < f.meshes.size(); ++i)
    sum += accuracy(inputFaceAreas(f.meshes[i]), f.truth[i], toInputFaces(f.meshes[i], applied[i].result.labels), mapping);
  return sum / static_cast<double>(f.meshes.size());
}

std::string modelText() { return modelJson(solvedTables().model).dump(1); }

/// The message of the IoError that parsing `text` throws ("" if none).
std::string refusal(const std::string& text) {
  try {
    parseModel(text, "bad.coseg");
  } catch (const IoError& e) {
    return e.what();
  }
  return "";
}

}  // namespace

TEST(Model, NewShapesOfTheFamilyGetTheSetsParts) {
  const Solved& s = solvedTables();
  const SetScore solved = scoreTriangleLabels(s.set.meshes, s.set.truth, s.result.labels);
  ASSERT_GE(solved.accuracy, 0.85) << "the run itself must be good for this test to mean anything";
  const Family fresh = family(SyntheticKind::Table, 4, 99);
  const std::vector<AppliedShape> applied = applyModel(s.model, fresh.meshes);
  ASSERT_EQ(applied.size(), fresh.meshes.size());
  for (size_t i = 0; i < applied.size(); ++i) {
    ASSERT_EQ(applied[i].result.labels.size(), fresh.meshes[i].triangleCount());
    ASSERT_EQ(applied[i].result.confidence.size(), fresh.meshes[i].triangleCount());
    EXPECT_GE(applied[i].result.confidence.minCoeff(), 0.0);
    EXPECT_LE(applied[i].result.confidence.maxCoeff(), 1.0);
    EXPECT_TRUE(applied[i].fits) << "shape " << i << ": fit " << applied[i].result.fit;
  }
  // Scored with the set's own mapping: the same labels mean the same parts.
  const double acc = accuracyUnder(fresh, applied, solved.mapping);
  std::cout << "set " << solved.accuracy << ", new shapes under the set's mapping " << acc << "\n";
  EXPECT_GE(acc, solved.accuracy - 0.05);
}

TEST(Model, TheSetsOwnShapesKeepTheirLabels) {
  const Solved& s = solvedTables();
  const std::vector<AppliedShape> applied = applyModel(s.model, s.set.meshes);
  double same = 0, total = 0;
  for (size_t i = 0; i < applied.size(); ++i) {
    const Eigen::VectorXd area = triangleAreas(s.set.meshes[i]);
    for (Eigen::Index t = 0; t < area.size(); ++t) {
      total += area[t];
      if (applied[i].result.labels[t] == s.result.labels[i][t]) same += area[t];
    }
    EXPECT_GE(applied[i].result.fit, 0.5 * s.model.set.shapeFits.front());
  }
  EXPECT_GE(same / total, 0.95);
}

TEST(Model, AShapeOfAnotherFamilyIsReportedAsNotFitting) {
  const Family animals = family(SyntheticKind::Animal, 3, 5);
  const std::vector<AppliedShape> applied = applyModel(solvedTables().model, animals.meshes);
  for (const AppliedShape& a : applied) {
    EXPECT_FALSE(a.fits) << "fit " << a.result.fit << ", the set's lowest " << solvedTables().model.set.shapeFits.front();
    EXPECT_LT(a.result.fit, 0.5 * solvedTables().model.set.shapeFits.front());
  }
}

TEST(Model, TheFileGivesBackTheSameModelAndLabels) {
  const Solved& s = solvedTables();
  const std::string text = modelText();
  const CosegModel back = parseModel(text, "model.coseg");
  EXPECT_EQ(modelJson(back).dump(1), text);
  const Family fresh = family(SyntheticKind::Table, 2, 7);
  const auto a = applyModel(s.model, fresh.meshes);
  const auto b = applyModel(back, fresh.meshes);
  for (size_t i = 0; i < a.size(); ++i) {
    EXPECT_EQ(a[i].result.labels, b[i].result.labels);
    EXPECT_EQ(a[i].result.confidence, b[i].result.confidence);
  }
  const fs::path dir = fs::temp_directory_path() / ("coseg-model-" + std::to_string(::getpid()));
  fs::create_directories(dir);
  writeModel((dir / "model.coseg").string(), s.model);
  EXPECT_EQ(modelJson(readModel((dir / "model.coseg").string())).dump(1), text);
  fs::remove_all(dir);
}

TEST(Model, LabelsAreTheSameAtOneAndTwoThreads) {
  const Family fresh = family(SyntheticKind::Table, 3, 8);
  std::vector<AppliedShape> one, two;
  {
    tbb::global_control limit(tbb::global_control::max_allowed_parallelism, 1);
    one = applyModel(solvedTables().model, fresh.meshes);
  }
  {
    tbb::global_control limit(tbb::global_control::max_allowed_parallelism, 2);
    two = applyModel(solvedTables().model, fresh.meshes);
  }
  for (size_t i = 0; i < one.size(); ++i) {
    EXPECT_EQ(one[i].result.labels, two[i].result.labels);
    EXPECT_EQ(one[i].result.fit, two[i].result.fit);
  }
}

TEST(Model, OptionsSurviveTheirJson) {
  for (Preset preset : {Preset::Default, Preset::Paper}) {
    RunOptions o;
    o.clusters = 4;
    o.seed = 12345678901234ull;
    applyPreset(o, preset);
    const nlohmann::json j = runOptionsJson(o);
    EXPECT_EQ(runOptionsJson(runOptionsFromJson(j)), j);
    EXPECT_EQ(descriptorOptionsText(runOptionsFromJson(j).descriptors), descriptorOptionsText(neededDescriptors(o)));
  }
  nlohmann::json j = runOptionsJson(RunOptions{});
  j["refine"].erase("smoothness");
  try {
    runOptionsFromJson(j);
    ADD_FAILURE() << "a missing key was accepted";
  } catch (const InvalidInput& e) {
    EXPECT_NE(std::string(e.what()).find("options.refine.smoothness"), std::string::npos) << e.what();
  }
}

TEST(Model, BadFilesAreRefusedNamingTheFileAndTheFault) {
  const std::string text = modelText();
  const nlohmann::json good = nlohmann::json::parse(text);
  EXPECT_EQ(refusal(text), "");

  const std::string cut = refusal(text.substr(0, text.size() / 2));
  EXPECT_NE(cut.find("bad.coseg: not a coseg model, or cut short"), std::string::npos) << cut;

  nlohmann::json j = good;
  j["version"] = kModelVersion + 1;
  EXPECT_NE(refusal(j.dump()).find("model version " + std::to_string(kModelVersion + 1)), std::string::npos);

  j = good;
  j["format"] = "something-else";
  EXPECT_NE(refusal(j.dump()).find("not a coseg model"), std::string::npos);

  j = good;  // descriptors this coseg computes otherwise
  j["descriptor_key"] = "v2" + j["descriptor_key"].get<std::string>().substr(2);
  EXPECT_NE(refusal(j.dump()).find("descriptors this coseg computes differently"), std::string::npos);

  j = good;  // other descriptor options than the key says
  j["options"]["descriptors"]["sdf"]["rays"] = 7;
  EXPECT_NE(refusal(j.dump()).find("descriptors this coseg computes differently"), std::string::npos);

  j = good;
  j["models"][0]["features"]["covariances"][0][0][0] = -1.0;
  EXPECT_NE(refusal(j.dump()).find("models[0].features"), std::string::npos) << refusal(j.dump());

  j = good;
  j["models"][0]["features"]["means"][0].push_back(0.5);
  EXPECT_NE(refusal(j.dump()).find("models[0].features.means"), std::string::npos) << refusal(j.dump());

  j = good;
  j["scaling"]["kept"] = {0, 0};
  EXPECT_NE(refusal(j.dump()).find("scaling.kept"), std::string::npos) << refusal(j.dump());

  j = good;
  j["names"] = {"only one"};
  EXPECT_NE(refusal(j.dump()).find("names"), std::string::npos) << refusal(j.dump());

  j = good;
  j["options"]["iterations"] = 1000000;
  EXPECT_NE(refusal(j.dump()).find("bad.coseg"), std::string::npos) << refusal(j.dump());

  j = good;
  j.erase("shape_fits");
  EXPECT_NE(refusal(j.dump()).find("shape_fits is missing"), std::string::npos) << refusal(j.dump());

  EXPECT_THROW(readModel("/nonexistent/model.coseg"), IoError);
}

TEST(Model, TheFuzzRegressionInputsAreRefusedOrRead) {
  const fs::path dir = fs::path(COSEG_SOURCE_DIR) / "tests" / "fuzz-regressions" / "model";
  ASSERT_TRUE(fs::is_directory(dir)) << dir;
  int files = 0;
  for (const auto& entry : fs::directory_iterator(dir)) {
    std::ifstream in(entry.path(), std::ios::binary);
    const std::string text((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());
    try {
      parseModel(text, entry.path().string());
    } catch (const IoError& e) {
      EXPECT_NE(std::string(e.what()).find(entry.path().filename().string()), std::string::npos) << e.what();
    }
    ++files;
  }
  EXPECT_GT(files, 0);
}
