// SPDX-License-Identifier: GPL-3.0-or-later
// glTF 2.0 input: the triangles of the default scene's mesh primitives, each
// placed by its node's transform and its ancestors', as one mesh; checked
// on cubes whose placement is known exactly.
#include <gtest/gtest.h>

#include <Eigen/Geometry>
#include <fstream>

#include "coseg/errors.hpp"
#include "coseg/mesh.hpp"
#include "common/gltf_files.hpp"
#include "common/test_data.hpp"

using namespace coseg;
namespace fs = std::filesystem;

namespace {

// The unit cube [0,1]^3, its 12 triangles counter-clockwise seen from outside.
const std::vector<float> kCubeXyz = {0, 0, 0, 1, 0, 0, 1, 1, 0, 0, 1, 0, 0, 0, 1, 1, 0, 1, 1, 1, 1, 0, 1, 1};
const std::vector<uint32_t> kCubeTriangles = {0, 2, 1, 0, 3, 2, 4, 5, 6, 4, 6, 7, 0, 1, 5, 0, 5, 4,
                                              3, 7, 6, 3, 6, 2, 0, 4, 7, 0, 7, 3, 1, 2, 6, 1, 6, 5};

// Scene 1 (the default) holds the cube scaled by 2 and moved to x = 10, and
// under a node that mirrors x, the cube moved to y = 5; scene 0 holds a third
// cube that must not be read.
const std::string kTwoCubes =
    R"("scene":1,"scenes":[{"nodes":[0]},{"nodes":[1,2]}],)"
    R"("nodes":[{"mesh":0,"translation":[100,0,0]},{"mesh":0,"translation":[10,0,0],"scale":[2,2,2]},)"
    R"({"matrix":[-1,0,0,0, 0,1,0,0, 0,0,1,0, 0,0,0,1],"children":[3]},{"mesh":0,"translation":[0,5,0]}],)"
    R"("meshes":[{"primitives":[{"attributes":{"POSITION":0},"indices":1}]}])";

coseg::testing::GltfFile cubeFile() {
  coseg::testing::GltfFile file;
  file.addPositions(kCubeXyz);
  file.addIndices(kCubeTriangles);
  return file;
}

// Signed volume enclosed by triangles [first, first + count): positive when
// they face outwards.
double signedVolume(const Mesh& m, int first, int count) {
  double v = 0;
  for (int t = first; t < first + count; ++t)
    v += Eigen::Vector3d(m.V.row(m.F(t, 0))).dot(Eigen::Vector3d(m.V.row(m.F(t, 1))).cross(Eigen::Vector3d(m.V.row(m.F(t, 2)))));
  return v / 6;
}

Eigen::AlignedBox3d bounds(const Mesh& m, int first, int count) {
  Eigen::AlignedBox3d box;
  for (int t = first; t < first + count; ++t)
    for (int c = 0; c < 3; ++c) box.extend(Eigen::Vector3d(m.V.row(m.F(t, c))));
  return box;
}

void expectTwoCubes(const Mesh& loaded) {
  Mesh m = loaded;  // in the file's units
  m.V = filePositions(loaded);
  ASSERT_EQ(m.triangleCount(), 24) << "two cubes of the default scene, not the third of scene 0";
  EXPECT_EQ(m.inputFaceCount, 24);
  EXPECT_EQ(m.vertexCount(), 16);
  for (int t = 0; t < 24; ++t) EXPECT_EQ(m.inputFace[t], t);
  // Depth first: the scaled cube, then the mirrored one.
  const Eigen::AlignedBox3d first = bounds(m, 0, 12), second = bounds(m, 12, 12);
  EXPECT_TRUE(first.min().isApprox(Eigen::Vector3d(10, 0, 0))) << first.min().transpose();
  EXPECT_TRUE(first.max().isApprox(Eigen::Vector3d(12, 2, 2))) << first.max().transpose();
  EXPECT_TRUE(second.min().isApprox(Eigen::Vector3d(-1, 5, 0))) << second.min().transpose();
  EXPECT_TRUE(second.max().isApprox(Eigen::Vector3d(0, 6, 1))) << second.max().transpose();
  EXPECT_NEAR(signedVolume(m, 0, 12), 8.0, 1e-9);
  EXPECT_NEAR(signedVolume(m, 12, 12), 1.0, 1e-9) << "a mirrored cube must still face outwards";
}

}  // namespace

TEST(Gltf, DefaultSceneWithNodeTransformsAsOneMesh) {
  const fs::path dir = coseg::testing::tempDir("gltf_scene");
  const auto file = cubeFile();
  file.writeGltf((dir / "cubes.gltf").string(), kTwoCubes);
  file.writeGlb((dir / "cubes.glb").string(), kTwoCubes);
  file.writeGltfWithBin((dir / "external.GLTF").string(), "external.bin", kTwoCubes);
  expectTwoCubes(loadMesh((dir / "cubes.gltf").string()));
  expectTwoCubes(loadMesh((dir / "cubes.glb").string()));
  expectTwoCubes(loadMesh((dir / "external.GLTF").string()));
}

TEST(Gltf, StripsAndFansBecomeTrianglesFacingTheSameWay) {
  const fs::path dir = coseg::testing::tempDir("gltf_modes");
  coseg::testing::GltfFile file;
  // A unit square in z = 0 seen from +z: as a strip (0 1 2 3) and as a fan (0 1 3 2).
  file.addPositions({0, 0, 0, 1, 0, 0, 0, 1, 0, 1, 1, 0});
  file.addIndices({0, 1, 3, 2});
  const std::string scene =
      R"("scenes":[{"nodes":[0]}],"nodes":[{"mesh":0}],"meshes":[{"primitives":[)"
      R"({"attributes":{"POSITION":0},"mode":5},{"attributes":{"POSITION":0},"indices":1,"mode":6},)"
      R"({"attributes":{"POSITION":0},"mode":0}]}])";
  file.writeGlb((dir / "square.glb").string(), scene);
  const Mesh m = loadMesh((dir / "square.glb").string());
  ASSERT_EQ(m.triangleCount(), 4) << "2 from the strip, 2 from the fan, none from the points";
  double area = 0;
  const Eigen::MatrixXd P = filePositions(m);
  for (int t = 0; t < 4; ++t) {
    const Eigen::Vector3d a = P.row(m.F(t, 0)), b = P.row(m.F(t, 1)), c = P.row(m.F(t, 2));
    const Eigen::Vector3d n = (b - a).cross(c - a);
    EXPECT_GT(n.z(), 0) << "triangle " << t << " faces -z";
    area += n.norm() / 2;
  }
  EXPECT_NEAR(area, 2.0, 1e-12) << "each primitive covers the unit square once";
}

TEST(Gltf, BadFilesGiveOneLineErrorsNamingTheFile) {
  const fs::path dir = coseg::testing::tempDir("gltf_errors");
  const auto file = cubeFile();
  auto expectError = [](const fs::path& path, const std::string& what) {
    try {
      loadMesh(path.string());
      ADD_FAILURE() << path << " loaded";
    } catch (const IoError& e) {
      const std::string message = e.what();
      EXPECT_EQ(message.rfind(path.string() + ": ", 0), 0u) << message;
      EXPECT_NE(message.find(what), std::string::npos) << message;
      EXPECT_EQ(message.find('\n'), std::string::npos) << message;
    }
  };
  expectError(dir / "missing.glb", "no such file");
  file.writeGltfWithBin((dir / "nobin.gltf").string(), "nobin.bin", kTwoCubes, false);
  expectError(dir / "nobin.gltf", "not a readable glTF 2.0 file");
  std::ofstream(dir / "text.glb") << "this is not a glb";
  expectError(dir / "text.glb", "not a readable glTF 2.0 file");
  std::ofstream(dir / "broken.gltf") << "{\"asset\":{\"version\":\"2.0\"},\"scenes\":[";
  expectError(dir / "broken.gltf", "not a readable glTF 2.0 file");
  // 40 vertices claimed from a buffer of 8.
  std::string tooMany = file.json(kTwoCubes, "");
  tooMany.replace(tooMany.find("\"count\":8"), 9, "\"count\":40");
  file.writeGlbJson((dir / "overrun.glb").string(), tooMany);
  expectError(dir / "overrun.glb", "mesh 0 primitive 0 POSITION: accessor 0 reaches past its buffer");
  file.writeGlb((dir / "draco.glb").string(), kTwoCubes + R"(,"extensionsRequired":["KHR_draco_mesh_compression"])");
  expectError(dir / "draco.glb", "compressed (KHR_draco_mesh_compression)");
  file.writeGlb((dir / "points.glb").string(),
                R"("scenes":[{"nodes":[0]}],"nodes":[{"mesh":0}],"meshes":[{"primitives":[{"attributes":{"POSITION":0},"mode":0}]}])");
  expectError(dir / "points.glb", "has no triangle");
  coseg::testing::GltfFile badIndex;
  badIndex.addPositions(kCubeXyz);
  badIndex.addIndices({0, 1, 99});
  badIndex.writeGlb((dir / "badindex.glb").string(),
                    R"("scenes":[{"nodes":[0]}],"nodes":[{"mesh":0}],"meshes":[{"primitives":[{"attributes":{"POSITION":0},"indices":1}]}])");
  expectError(dir / "badindex.glb", "index 2 refers to vertex 99, but there are 8");
}
