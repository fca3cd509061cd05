// SPDX-License-Identifier: GPL-3.0-or-later
#include <gtest/gtest.h>

#include <string>

#include "coseg/errors.hpp"
#include "coseg/spread.hpp"

using namespace coseg;

TEST(Spread, OwnersBalanceFacesNotShapeCounts) {
  // One large shape and four small ones: the large one alone on a rank.
  const std::vector<int> owner = shapeOwners({100, 10, 10, 10, 10}, 2);
  EXPECT_EQ(owner, (std::vector<int>{0, 1, 1, 1, 1}));
  EXPECT_EQ(itemOwners(5, 2), (std::vector<int>{0, 1, 0, 1, 0}));
  EXPECT_THROW(shapeOwners({1}, 0), InvalidInput);
}

TEST(Spread, VarintsAndRunsReadBackWhatWasPut) {
  std::string out;
  for (std::uint64_t v : {0ULL, 1ULL, 127ULL, 128ULL, 300ULL, ~0ULL}) bytes::putVarint(out, v);
  Eigen::VectorXi labels(9);
  labels << 3, 3, 3, -1, 0, 0, 7, 7, 100000;
  bytes::putRuns(out, labels);
  bytes::putRuns(out, Eigen::VectorXi());
  bytes::Reader in(out);
  for (std::uint64_t v : {0ULL, 1ULL, 127ULL, 128ULL, 300ULL, ~0ULL}) EXPECT_EQ(in.getVarint(), v);
  EXPECT_EQ(in.getRuns(), labels);
  EXPECT_EQ(in.getRuns().size(), 0);
  EXPECT_THROW(in.getVarint(), InvalidInput);
}

TEST(Spread, RunsOfOneLabelTakeAFewBytes) {
  std::string out;
  bytes::putRuns(out, Eigen::VectorXi::Constant(5000, 2));
  EXPECT_LE(out.size(), 5u);
}

TEST(Spread, ARunPastTheEndIsRefused) {
  std::string out;
  bytes::putVarint(out, 3);  // three values
  bytes::putVarint(out, 2);  // value 1 (zigzag)
  bytes::putVarint(out, 4);  // a run of four
  bytes::Reader in(out);
  EXPECT_THROW(in.getRuns(), InvalidInput);
}
