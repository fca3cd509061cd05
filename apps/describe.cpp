// SPDX-License-Identifier: GPL-3.0-or-later
// `coseg describe`: writes the per-face descriptors of a mesh as text.
#include <iostream>

#include "commands.hpp"
#include "coseg/describe_io.hpp"
#include "coseg/descriptors.hpp"
#include "coseg/dual_graph.hpp"

namespace coseg::cli {

CLI::App* addDescribeCommand(CLI::App& app, DescribeArgs& a) {
  auto* describe = app.add_subcommand("describe", "write the per-face descriptors of a mesh");
  describe->add_option("mesh", a.mesh, "mesh file")->required();
  describe->add_option("-o,--out", a.out, "output file")->required();
  describe->footer("Example:\n  coseg describe mesh.off -o mesh.desc");
  return describe;
}

int runDescribe(const DescribeArgs& a, const Globals& globals) {
  DescriptorOptions options;  // the defaults: no flag sets them
  const Mesh mesh = loadMesh(a.mesh);
  warnOfDefects({mesh});
  const DualGraph graph = buildDualGraph(mesh);
  const FaceDescriptors d = computeDescriptors(mesh, graph, options);
  writeDescriptors(a.out, d, descriptorOptionsText(options));
  if (!globals.chatter.quiet)
    std::cout << "coseg describe: " << d.columns() << " descriptor columns for " << mesh.triangleCount()
              << " triangles written to " << a.out << "\n";
  return 0;
}

}  // namespace coseg::cli
