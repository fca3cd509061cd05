// SPDX-License-Identifier: GPL-3.0-or-later
#pragma once
// Where tests find the real benchmark data and its human segmentations
// (unpacked by the ctest fixture `unpack_psb` into the build folder) and a
// shared temporary folder.
#include <gtest/gtest.h>

#include <filesystem>
#include <string>

namespace coseg::testing {

/// The unpacked folder of a PSB category, or "" when the shared data is not
/// available (a user's checkout has no ../shared): callers GTEST_SKIP then.
inline std::string psbCategoryDir(const std::string& category) {
  namespace fs = std::filesystem;
  fs::path dir = fs::path(COSEG_PSB_DIR) / category;
  if (fs::exists(dir / ".done")) return dir.string();
  return "";
}

#define COSEG_REQUIRE_PSB(var, category)                                                      \
  const std::string var = ::coseg::testing::psbCategoryDir(category);                         \
  if (var.empty())                                                                            \
    GTEST_SKIP() << "needs the shared benchmark data (../shared/data, unpacked by the "       \
                    "unpack_psb fixture); absent here";

/// The unpacked human segmentations of the benchmark (`<id>/<id>_<n>.seg`),
/// or "" when they are not available: callers GTEST_SKIP then.
inline std::string psbHumanDir() {
  namespace fs = std::filesystem;
  const fs::path dir(COSEG_PSB_HUMAN_DIR);
  return fs::exists(dir / ".done") ? dir.string() : "";
}

#define COSEG_REQUIRE_PSB_HUMAN(var)                                                          \
  const std::string var = ::coseg::testing::psbHumanDir();                                    \
  if (var.empty())                                                                            \
    GTEST_SKIP() << "needs the human segmentations (../shared/data/psb-human-segs.tar.zst, "  \
                    "unpacked by the unpack_psb fixture); absent here";

/// A fresh temporary folder for one test.
inline std::filesystem::path tempDir(const std::string& name) {
  namespace fs = std::filesystem;
  fs::path dir = fs::path(COSEG_BINARY_DIR) / "test-tmp" / name;
  fs::remove_all(dir);
  fs::create_directories(dir);
  return dir;
}

}  // namespace coseg::testing
