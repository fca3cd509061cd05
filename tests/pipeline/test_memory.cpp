// SPDX-License-Identifier: GPL-3.0-or-later
// The memory estimate grows with the set and with k; the machine's free
// memory can be read here; a set that does not fit is refused by name.
#include <gtest/gtest.h>

#include <string>

#include "coseg/errors.hpp"
#include "coseg/memory.hpp"
#include "coseg/synthetic.hpp"

namespace {

std::vector<coseg::Mesh> family(int shapes, int faces) {
  coseg::SyntheticOptions so;
  so.kind = coseg::SyntheticKind::Goblet;
  so.shapes = shapes;
  so.minFaces = so.maxFaces = faces;
  std::vector<coseg::Mesh> out;
  for (auto& member : coseg::syntheticFamily(so)) out.push_back(std::move(member.mesh));
  return out;
}

TEST(Memory, TheEstimateGrowsWithTheSetAndWithK) {
  coseg::RunOptions o;
  o.clusters = 3;
  const std::uint64_t four = coseg::estimatePeakBytes(family(4, 2000), o, 2);
  const std::uint64_t eight = coseg::estimatePeakBytes(family(8, 2000), o, 2);
  const std::uint64_t finer = coseg::estimatePeakBytes(family(4, 8000), o, 2);
  EXPECT_GT(eight, four);
  EXPECT_GT(finer, four);
  o.clusters = 12;
  EXPECT_GT(coseg::estimatePeakBytes(family(4, 2000), o, 2), four);
  // The paper's descriptors keep more per face.
  coseg::RunOptions paper;
  coseg::applyPreset(paper, coseg::Preset::Paper);
  paper.clusters = 3;
  EXPECT_GT(coseg::estimatePeakBytes(family(4, 2000), paper, 2), four);
}

TEST(Memory, FreeMemoryIsReadAndTooLittleIsRefusedByName) {
  const auto room = coseg::availableMemoryBytes();
  ASSERT_TRUE(room.has_value()) << "/proc/meminfo should be readable on Linux";
  EXPECT_GT(*room, 0u);
  EXPECT_NO_THROW(coseg::checkMemory(1000, 2000, "a small set", "allowed"));
  EXPECT_NO_THROW(coseg::checkMemory(1000, std::nullopt, "a set on a machine that says nothing", "allowed"));
  try {
    coseg::checkMemory(3ull << 30, 1ull << 30, "co-segmenting 9 shapes", "that --max-memory allows");
    FAIL() << "3 GiB into 1 GiB was not refused";
  } catch (const coseg::InsufficientMemory& e) {
    const std::string what = e.what();
    EXPECT_NE(what.find("co-segmenting 9 shapes"), std::string::npos) << what;
    EXPECT_NE(what.find("3.00 GiB"), std::string::npos) << what;
    EXPECT_NE(what.find("1.00 GiB"), std::string::npos) << what;
    EXPECT_NE(what.find("--max-memory"), std::string::npos) << what;
  }
  EXPECT_EQ(coseg::exitCodeFor(coseg::InsufficientMemory("x")), coseg::ExitCode::OutOfMemory);
}

}  // namespace
