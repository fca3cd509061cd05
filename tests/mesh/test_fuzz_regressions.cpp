// SPDX-License-Identifier: GPL-3.0-or-later
// Every input that once crashed a fuzz target (tests/fuzz-regressions/<target>/,
// docs/robustness.md), loaded by loadMesh: each must load or throw a
// coseg::Error, never crash, and parseMesh must give the same outcome from
// the file's contents. `make fuzz-ci` also runs them through the fuzz
// targets themselves, under ASan and UBSan.
#include <gtest/gtest.h>

#include <algorithm>
#include <filesystem>
#include <fstream>
#include <sstream>
#include <string>
#include <vector>

#include "coseg/errors.hpp"
#include "coseg/mesh.hpp"

namespace fs = std::filesystem;

namespace {

/// The fuzz targets; each folder's files carry their format's extension.
const std::vector<std::string> kTargets = {"off",       "obj",        "ply_ascii", "ply_binary", "stl_ascii",
                                           "stl_binary", "gltf",      "glb",       "describe"};

std::string readFile(const fs::path& path) {
  std::ifstream in(path, std::ios::binary);
  std::ostringstream ss;
  ss << in.rdbuf();
  return ss.str();
}

/// "loaded N triangles" or "error", for comparing the two entry points.
template <class Load>
std::string outcome(Load load) {
  try {
    return "loaded " + std::to_string(load().triangleCount()) + " triangles";
  } catch (const coseg::Error&) {
    return "error";
  }
}

}  // namespace

class FuzzRegression : public ::testing::TestWithParam<std::string> {};

TEST_P(FuzzRegression, LoadsOrThrowsACosegError) {
  const fs::path dir = fs::path(COSEG_FUZZ_REGRESSIONS) / GetParam();
  if (!fs::is_directory(dir)) GTEST_SKIP() << "no regression inputs for fuzz_" << GetParam();
  std::vector<fs::path> files;
  for (const auto& entry : fs::directory_iterator(dir))
    if (entry.is_regular_file()) files.push_back(entry.path());
  std::sort(files.begin(), files.end());
  ASSERT_FALSE(files.empty()) << dir << " is empty";
  for (const fs::path& file : files) {
    SCOPED_TRACE(file.string());
    std::string fromFile, fromMemory;
    try {
      fromFile = outcome([&] { return coseg::loadMesh(file.string()); });
      fromMemory = outcome([&] { return coseg::parseMesh(readFile(file), file.extension().string(), file.string()); });
    } catch (const std::exception& e) {
      FAIL() << "threw something other than a coseg::Error: " << e.what();
    }
    EXPECT_EQ(fromFile, fromMemory);
  }
}

INSTANTIATE_TEST_SUITE_P(Targets, FuzzRegression, ::testing::ValuesIn(kTargets),
                         [](const ::testing::TestParamInfo<std::string>& info) { return info.param; });
