// SPDX-License-Identifier: GPL-3.0-or-later
// Co-segments meshes through the installed library and checks that every
// label equals the one `coseg run` wrote for the same shapes and seed.
//   consumer RUN_DIR K SEED MESH...
#include <coseg/errors.hpp>
#include <coseg/labels.hpp>
#include <coseg/mesh.hpp>
#include <coseg/pipeline.hpp>
#include <coseg/version.hpp>
#include <filesystem>
#include <iostream>
#include <string>
#include <vector>

int main(int argc, char** argv) {
  if (argc < 6) {
    std::cerr << "usage: consumer RUN_DIR K SEED MESH MESH...\n";
    return 2;
  }
  const std::filesystem::path runDir = argv[1];
  coseg::RunOptions options;
  options.clusters = std::stoi(argv[2]);
  options.seed = std::stoull(argv[3]);
  std::vector<std::string> files(argv + 4, argv + argc);
  try {
    std::vector<coseg::Mesh> meshes;
    for (const std::string& file : files) meshes.push_back(coseg::loadMesh(file));
    const coseg::CoSegmentation result = coseg::coSegment(meshes, options, {}, {}, files);
    int differ = 0;
    for (size_t i = 0; i < meshes.size(); ++i) {
      const Eigen::VectorXi mine = coseg::toInputFaces(meshes[i], result.labels[i]);
      const std::string seg = (runDir / (std::filesystem::path(files[i]).stem().string() + ".seg")).string();
      const Eigen::VectorXi theirs = coseg::readLabels(seg, coseg::LabelFormat::Psb, meshes[i].inputFaceCount).label;
      for (Eigen::Index f = 0; f < mine.size(); ++f) differ += mine[f] != theirs[f];
      std::cout << "consumer: " << files[i] << ": " << mine.size() << " faces\n";
    }
    if (differ > 0) {
      std::cerr << "consumer: " << differ << " labels differ from coseg run's\n";
      return 1;
    }
    std::cout << "consumer: coseg " << coseg::version() << " (" << coseg::gitCommit() << "): " << meshes.size()
              << " shapes, every label equals coseg run's\n";
  } catch (const coseg::Error& e) {
    std::cerr << "consumer: " << e.what() << "\n";
    return 1;
  }
  return 0;
}
