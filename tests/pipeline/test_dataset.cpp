// SPDX-License-Identifier: GPL-3.0-or-later
// Labeled sets in the layouts `coseg bench` reads: PSB beside the meshes
// (<id>.off + <id>_labels.txt) and COSEG's (shapes/<id>.off + gt/<id>.seg,
// 1-based).
#include <gtest/gtest.h>

#include <fstream>

#include "coseg/dataset.hpp"
#include "coseg/errors.hpp"
#include "coseg/labels.hpp"
#include "coseg/synthetic.hpp"
#include "common/test_data.hpp"

using namespace coseg;
namespace fs = std::filesystem;

namespace {
std::vector<LabeledMesh> smallFamily() {
  SyntheticOptions so;
  so.shapes = 3;
  so.maxFaces = 3000;
  return syntheticFamily(so);
}
}  // namespace

TEST(Dataset, ReadsTheLabeledLayoutInNaturalOrder) {
  const fs::path dir = coseg::testing::tempDir("dataset_labeled");
  const auto family = smallFamily();
  writeFamily(family, dir.string());
  const LabeledSet set = loadLabeledSet(dir.string());
  ASSERT_EQ(set.meshes.size(), 3u);
  EXPECT_EQ(set.labelCount, static_cast<int>(family[0].partNames.size()));
  for (size_t i = 0; i < 3; ++i) {
    EXPECT_EQ(set.names[i], family[i].name);
    EXPECT_EQ(set.truth[i], family[i].labels);
  }
  EXPECT_EQ(loadLabeledSet(dir.string(), 2).meshes.size(), 2u);
}

TEST(Dataset, ReadsTheCosegLayout) {
  const fs::path dir = coseg::testing::tempDir("dataset_coseg");
  const auto family = smallFamily();
  fs::create_directories(dir / "shapes");
  fs::create_directories(dir / "gt");
  for (size_t i = 0; i < family.size(); ++i) {
    const std::string id = std::to_string(i == 0 ? 10 : i);  // 1, 2, 10: natural order
    saveMesh(family[i].mesh, (dir / "shapes" / (id + ".off")).string(), MeshFormat::Off);
    std::ofstream gt(dir / "gt" / (id + ".seg"));
    for (Eigen::Index f = 0; f < family[i].labels.size(); ++f) gt << family[i].labels[f] + 1 << "\n";
  }
  const LabeledSet set = loadLabeledSet(dir.string());
  ASSERT_EQ(set.names, (std::vector<std::string>{"1", "2", "10"}));
  EXPECT_EQ(set.truth[0], family[1].labels);
  EXPECT_EQ(set.truth[2], family[0].labels);
  EXPECT_EQ(set.labelCount, static_cast<int>(family[0].partNames.size()));
}

TEST(Dataset, MissingGroundTruthNamesTheShape) {
  const fs::path dir = coseg::testing::tempDir("dataset_missing");
  const auto family = smallFamily();
  writeFamily(family, dir.string());
  fs::remove(dir / (family[1].name + "_labels.txt"));
  try {
    loadLabeledSet(dir.string());
    FAIL() << "expected an IoError";
  } catch (const IoError& e) {
    EXPECT_NE(std::string(e.what()).find(family[1].name), std::string::npos) << e.what();
  }
}

namespace {
fs::path writeScheme(const std::string& name, const std::string& text) {
  const fs::path p = coseg::testing::tempDir("dataset_scheme") / name;
  std::ofstream(p, std::ios::binary) << text;
  return p;
}

// The IoError message of readLabelScheme on `text`, "" if it reads.
std::string schemeError(const std::string& text) {
  try {
    readLabelScheme(writeScheme("bad.csv", text).string());
  } catch (const IoError& e) {
    return e.what();
  }
  return "";
}
}  // namespace

TEST(Dataset, ReadsALabelingScheme) {
  const auto scheme = readLabelScheme(
      writeScheme("ok.csv", "category,part,merged_into\r\nHand,finger1,finger\nHand,finger2,finger\n\nCup,handle,body\n")
          .string());
  ASSERT_EQ(scheme.size(), 2u);
  EXPECT_EQ(scheme.at("Hand"), (PartMerge{{"finger1", "finger"}, {"finger2", "finger"}}));
  EXPECT_EQ(scheme.at("Cup"), (PartMerge{{"handle", "body"}}));
}

TEST(Dataset, BadLabelingSchemeNamesFileAndLine) {
  EXPECT_NE(schemeError("category,part\n").find("bad.csv: line 1"), std::string::npos);
  EXPECT_NE(schemeError("cat,part,into\n").find("header"), std::string::npos);
  EXPECT_NE(schemeError("category,part,merged_into\nHand,finger1\n").find("line 2"), std::string::npos);
  EXPECT_NE(schemeError("category,part,merged_into\nHand,a,b,c\n").find("line 2"), std::string::npos);
  EXPECT_NE(schemeError("category,part,merged_into\nHand,a,a\n").find("into itself"), std::string::npos);
  EXPECT_NE(schemeError("category,part,merged_into\nHand,a,b\nHand,a,c\n").find("line 3: Hand part 'a' is merged twice"),
            std::string::npos);
  EXPECT_NE(schemeError("category,part,merged_into\nHand,a,b\nHand,b,c\n").find("itself merged away"), std::string::npos);
  EXPECT_NE(schemeError("").find("empty"), std::string::npos);
  EXPECT_EQ(schemeError("category,part,merged_into\nHand,a,b\nCup,b,c\n"), "");  // chains only within a category
  EXPECT_THROW(readLabelScheme("/nonexistent/scheme.csv"), IoError);
}

TEST(Dataset, MergingPartsRelabelsTheTruth) {
  const fs::path dir = coseg::testing::tempDir("dataset_merge");
  const auto family = smallFamily();
  writeFamily(family, dir.string());
  LabeledSet set = loadLabeledSet(dir.string());
  const LabeledSet original = set;
  const std::vector<std::string>& names = original.partNames;
  ASSERT_GE(names.size(), 3u);
  // Part 0 into part 2, part 1 into a new name, plus one part no shape has.
  const PartMerge merge{{names[0], names[2]}, {names[1], "joined"}, {"absent", names[2]}};
  EXPECT_EQ(mergeParts(set, merge), (std::vector<std::string>{"absent"}));
  EXPECT_EQ(set.labelCount, original.labelCount - 1);
  ASSERT_EQ(set.partNames.size(), names.size() - 1);
  EXPECT_EQ(set.partNames[0], names[2]);
  EXPECT_EQ(set.partNames[1], "joined");
  for (size_t s = 0; s < set.truth.size(); ++s)
    for (Eigen::Index f = 0; f < set.truth[s].size(); ++f) {
      const std::string before = names[original.truth[s][f]];
      const std::string after = set.partNames[set.truth[s][f]];
      const std::string expected = before == names[0] ? names[2] : before == names[1] ? "joined" : before;
      ASSERT_EQ(after, expected) << "shape " << s << " face " << f;
    }
  // An empty merge changes nothing.
  LabeledSet same = original;
  EXPECT_TRUE(mergeParts(same, {}).empty());
  EXPECT_EQ(same.truth, original.truth);
}

TEST(Dataset, MergingNeedsPartNames) {
  LabeledSet set;
  set.truth = {Eigen::VectorXi::Zero(3)};
  set.labelCount = 1;
  EXPECT_THROW(mergeParts(set, {{"a", "b"}}), InvalidInput);
}
